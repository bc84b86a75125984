# agglo-study run as a user would: a tiny study (r = 1.5 mm, weak bonds, fast wall, stopped after the breakage;
# about a second), the same study in two shards and their merge, and the refusals of bad input; built with MPI, the
# same under mpiexec with 2 ranks.
# Included from tests/CMakeLists.txt after agglo_example_test is defined.
if(AGGLO_BUILD_EXAMPLES)
  set(study_tiny --quiet --count 4 --agglomerate-radius 1.5e-3 --tensile-strength 5e6 --shear-strength 5e6
      --wall-speed 0.5 --stop-after-break --max-deformation 0.3 --dt-fraction 0.3 --output-interval 1e-5 --workers 2)
  set(study_out ${CMAKE_CURRENT_BINARY_DIR}/example_out)
  set(study_files results.csv report.md study.json figure4_radii.png figure5_coordination.png
      figure7_force_displacement.png figure9_strength.png figure10_damage.png figure11_fragments.png)
  agglo_example_test(study-tiny agglo-study ARGS ${study_tiny} --out ${study_out}/study-tiny
    FILES ${study_files} agglomerates/agglomerate_000000.json agglomerates/agglomerate_000003.curve.csv
    JSON study.json KEYS count master_seed agglomerate_radius_m wall_speed_m_per_s)
  agglo_example_test(study-shard-0 agglo-study ARGS ${study_tiny} --shard 0 --shards 2 --out ${study_out}/study-shard-0
    FILES results.csv agglomerates/agglomerate_000000.json agglomerates/agglomerate_000002.json)
  agglo_example_test(study-shard-1 agglo-study ARGS ${study_tiny} --shard 1 --shards 2 --out ${study_out}/study-shard-1
    FILES results.csv agglomerates/agglomerate_000001.json agglomerates/agglomerate_000003.json)
  agglo_example_test(study-merge agglo-study
    ARGS --quiet --merge ${study_out}/study-shard-0 ${study_out}/study-shard-1 --out ${study_out}/study-merge
    FILES study.json results.csv report.md figure7_force_displacement.png figure9_strength.png
          agglomerates/agglomerate_000000.json agglomerates/agglomerate_000000.curve.csv)
  set_tests_properties("example: study-merge" PROPERTIES DEPENDS "example: study-shard-0;example: study-shard-1")
  add_test(NAME "example: study-merge-same"
    COMMAND ${CMAKE_COMMAND} -DA=${study_out}/study-tiny/results.csv -DB=${study_out}/study-merge/results.csv
            -P ${CMAKE_CURRENT_SOURCE_DIR}/examples/compare_results.cmake)
  set_tests_properties("example: study-merge-same" PROPERTIES DEPENDS "example: study-tiny;example: study-merge")
  agglo_example_test(study-merge-incomplete agglo-study ARGS --quiet --merge ${study_out}/study-shard-0
    --out ${study_out}/study-merge-incomplete EXPECT_FAIL ERROR_TEXT missing)
  set_tests_properties("example: study-merge-incomplete" PROPERTIES DEPENDS "example: study-shard-0")
  agglo_example_test(study-compare agglo-study
    ARGS --quiet --compare ${study_out}/study-tiny ${study_out}/study-merge --out ${study_out}/study-compare
    FILES comparison.md)
  set_tests_properties("example: study-compare" PROPERTIES DEPENDS "example: study-tiny;example: study-merge")
  # Chosen agglomerates (--indices), as a reference paired with the whole study.
  agglo_example_test(study-indices agglo-study ARGS ${study_tiny} --indices 1,3 --out ${study_out}/study-indices
    FILES results.csv agglomerates/agglomerate_000001.json agglomerates/agglomerate_000003.json)
  agglo_example_test(study-compare-chosen agglo-study
    ARGS --compare ${study_out}/study-indices ${study_out}/study-tiny --out ${study_out}/study-compare-chosen
    OUTPUT_TEXT "deformation at the force's collapse" FILES comparison.md)
  set_tests_properties("example: study-compare-chosen" PROPERTIES DEPENDS "example: study-tiny;example: study-indices")
  # A preset leaves an option given as --name=VALUE as given, and derives its chatter step from the final wall speed.
  agglo_example_test(study-fast-given agglo-study
    ARGS --fast --count 1 --agglomerate-radius 1.5e-3 --tensile-strength 5e6 --shear-strength 5e6 --wall-speed=0.5
         --rolling-chatter-step=3 --workers 1 --out ${study_out}/study-fast-given
    OUTPUT_TEXT "--fast: --rolling-chatter-step as given (not the preset's 2.5)" FILES results.csv)
  agglo_example_test(study-bad-indices agglo-study ARGS --indices 5-2 EXPECT_FAIL
    ERROR_TEXT "--indices: \"5-2\": the range 5-2 is empty")
  agglo_example_test(study-indices-of-no-shard agglo-study ARGS --count 4 --indices 1 --shard 0 --shards 2 EXPECT_FAIL
    ERROR_TEXT "no agglomerate of shard")
  agglo_example_test(study-compare-one agglo-study ARGS --compare ${study_out}/study-tiny EXPECT_FAIL
    ERROR_TEXT "two folders")
  agglo_example_test(study-bad-count agglo-study ARGS --count 0 EXPECT_FAIL ERROR_TEXT "--count = 0 is invalid; valid range: [1, inf)")
  # Refused before the plan is built: a trillion agglomerates need about a petabyte for their records alone.
  agglo_example_test(study-count-beyond-memory agglo-study ARGS --count 1000000000000 EXPECT_FAIL
    ERROR_TEXT "--count 1000000000000 needs about")
  agglo_example_test(study-agglomerate-beyond-memory agglo-study ARGS --agglomerate-radius 0.35 --workers 1 EXPECT_FAIL
    ERROR_TEXT "--agglomerate-radius 0.35 (about 1.54e+09 particles) needs about")
  agglo_example_test(study-absurd-dt agglo-study ARGS --count 1 --agglomerate-radius 1.5e-3 --dt-fraction 1e-300
    --workers 1 --out ${study_out}/study-absurd-dt EXPECT_FAIL ERROR_TEXT "--dt-fraction: 1e-300 gives a step of")
  agglo_example_test(study-bad-checkpoint-interval agglo-study ARGS --checkpoint-interval -5 EXPECT_FAIL
    ERROR_TEXT "--checkpoint-interval = -5 is invalid; valid range: [0, inf)")
  agglo_example_test(study-bad-shard agglo-study ARGS --shard 2 --shards 2 EXPECT_FAIL
    ERROR_TEXT "--shard = 2 is invalid; valid range: [0, --shards) with --shards = 2")
  agglo_example_test(study-bad-speed agglo-study ARGS --wall-speed -1 EXPECT_FAIL
    ERROR_TEXT "--wall-speed = -1 is invalid; valid range: (0, inf)")
  agglo_example_test(study-two-presets agglo-study ARGS --fast --faithful EXPECT_FAIL
    ERROR_TEXT "--quick, --fast and --faithful: choose one preset")
  agglo_example_test(study-merge-nothing agglo-study ARGS --merge EXPECT_FAIL ERROR_TEXT "--merge needs at least one folder")
  agglo_example_test(study-merge-missing agglo-study ARGS --merge /nonexistent EXPECT_FAIL
    ERROR_TEXT "/nonexistent/study.json does not exist: not an agglo-study output folder")
  agglo_example_test(study-unknown-flag agglo-study ARGS --frobnicate EXPECT_FAIL
    ERROR_TEXT "unknown option '--frobnicate' (see agglo-study --help)")
endif()

if(AGGLO_BUILD_EXAMPLES AND AGGLO_STUDY_MPI AND MPIEXEC_EXECUTABLE)
  # 2 ranks on any machine, as root too (CI), on shared memory alone: a container may lack the network interfaces
  # and the cross-memory attach that Open MPI tries by default. Variables, not flags, so that another MPI ignores them.
  set(study_mpi_environment OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
      OMPI_MCA_rmaps_base_oversubscribe=1 OMPI_MCA_pml=ob1 OMPI_MCA_btl=self,vader
      OMPI_MCA_btl_vader_single_copy_mechanism=none)
  # The tiny study with its progress lines (not --quiet), and the default workers: the node's cores among the ranks.
  set(study_tiny_mpi ${study_tiny})
  list(REMOVE_ITEM study_tiny_mpi --quiet)
  list(APPEND study_tiny_mpi --workers 0)
  function(agglo_mpi_study_test name)
    cmake_parse_arguments(X "RESUME;EXPECT_FAIL" "EXPECT;REFERENCE;BLOCK;ERROR_TEXT" "ARGS" ${ARGN})
    string(REPLACE ";" "|" run "${MPIEXEC_EXECUTABLE};${MPIEXEC_NUMPROC_FLAG};2;${MPIEXEC_PREFLAGS};$<TARGET_FILE:agglo-study>;${MPIEXEC_POSTFLAGS}")
    string(REPLACE ";" "|" args "${X_ARGS}")
    add_test(NAME "example: ${name}"
      COMMAND ${CMAKE_COMMAND} "-DRUN=${run}" "-DARGS=${args}" -DOUT=${study_out}/${name} "-DEXPECT=${X_EXPECT}"
              -DREFERENCE=${X_REFERENCE} -DRESUME=${X_RESUME} -DBLOCK=${X_BLOCK} -DEXPECT_FAIL=${X_EXPECT_FAIL}
              "-DERROR_TEXT=${X_ERROR_TEXT}" -P ${CMAKE_CURRENT_SOURCE_DIR}/examples/run_mpi_study.cmake)
    # A hang (a rank waiting for one that is gone) fails the test instead of the whole run.
    set_tests_properties("example: ${name}" PROPERTIES TIMEOUT 120 ENVIRONMENT "${study_mpi_environment}")
  endfunction()
  # The serial study's results, then a run killed after two agglomerates were left and resumed, then a finished one.
  agglo_mpi_study_test(study-mpi ARGS ${study_tiny_mpi} --out ${study_out}/study-mpi EXPECT "on 2 MPI ranks"
    REFERENCE ${study_out}/study-tiny/results.csv RESUME)
  set_tests_properties("example: study-mpi" PROPERTIES DEPENDS "example: study-tiny")
  # --shard composes with the ranks: the ranks share the shard.
  agglo_mpi_study_test(study-mpi-shard ARGS ${study_tiny_mpi} --shard 1 --shards 2 --out ${study_out}/study-mpi-shard
    EXPECT "shard 1 of 2" REFERENCE ${study_out}/study-shard-1/results.csv)
  set_tests_properties("example: study-mpi-shard" PROPERTIES DEPENDS "example: study-shard-1")
  # --merge runs on rank 0 alone.
  agglo_mpi_study_test(study-mpi-merge
    ARGS --merge ${study_out}/study-shard-0 ${study_out}/study-shard-1 --out ${study_out}/study-mpi-merge
    EXPECT "merged 2 folders: 4 of 4" REFERENCE ${study_out}/study-tiny/results.csv)
  set_tests_properties("example: study-mpi-merge" PROPERTIES
    DEPENDS "example: study-tiny;example: study-shard-0;example: study-shard-1")
  # Errors end every rank: bad input (every rank alike), a folder rank 0 cannot use, a record a rank cannot write.
  agglo_mpi_study_test(study-mpi-bad-speed ARGS --wall-speed -1 EXPECT_FAIL
    ERROR_TEXT "--wall-speed = -1 is invalid; valid range: (0, inf)")
  agglo_mpi_study_test(study-mpi-unknown-flag ARGS --frobnicate EXPECT_FAIL ERROR_TEXT "unknown option")
  agglo_mpi_study_test(study-mpi-bad-out ARGS ${study_tiny_mpi} --out /dev/null EXPECT_FAIL ERROR_TEXT /dev/null)
  agglo_mpi_study_test(study-mpi-write-fails ARGS ${study_tiny_mpi} --out ${study_out}/study-mpi-write-fails
    BLOCK agglomerates/agglomerate_000001.curve.csv EXPECT_FAIL ERROR_TEXT "stopping all ranks")
endif()
