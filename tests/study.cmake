# agglo-study run as a user would: a tiny study (r = 1.5 mm, weak bonds, fast wall, stopped after the breakage;
# about a second), the same study in two shards and their merge, and the refusals of bad input.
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
    FILES results.csv report.md figure7_force_displacement.png figure9_strength.png)
  set_tests_properties("example: study-merge" PROPERTIES DEPENDS "example: study-shard-0;example: study-shard-1")
  agglo_example_test(study-merge-incomplete agglo-study ARGS --quiet --merge ${study_out}/study-shard-0
    --out ${study_out}/study-merge-incomplete EXPECT_FAIL ERROR_TEXT missing)
  set_tests_properties("example: study-merge-incomplete" PROPERTIES DEPENDS "example: study-shard-0")
  agglo_example_test(study-bad-count agglo-study ARGS --count 0 EXPECT_FAIL ERROR_TEXT count)
  agglo_example_test(study-bad-shard agglo-study ARGS --shard 2 --shards 2 EXPECT_FAIL ERROR_TEXT shard)
  agglo_example_test(study-bad-speed agglo-study ARGS --wall-speed -1 EXPECT_FAIL ERROR_TEXT wall_speed)
  agglo_example_test(study-merge-nothing agglo-study ARGS --merge EXPECT_FAIL ERROR_TEXT "--merge needs")
  agglo_example_test(study-merge-missing agglo-study ARGS --merge /nonexistent EXPECT_FAIL ERROR_TEXT nonexistent)
  agglo_example_test(study-unknown-flag agglo-study ARGS --frobnicate EXPECT_FAIL ERROR_TEXT "unknown option")
endif()
