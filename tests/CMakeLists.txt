find_package(Catch2 2.13 REQUIRED)
include(Catch)

add_library(agglo_catch_main STATIC catch_main.cpp)
target_link_libraries(agglo_catch_main PUBLIC Catch2::Catch2)
target_compile_features(agglo_catch_main PUBLIC cxx_std_20)

# Every tests/unit/*.cpp is its own test program, so that files can be added without editing this list and the
# suite builds in parallel.
file(GLOB agglo_unit_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp")
foreach(source IN LISTS agglo_unit_tests)
  get_filename_component(name "${source}" NAME_WE)
  add_executable(test_${name} "${source}")
  target_link_libraries(test_${name} PRIVATE agglo_dev agglo_catch_main fmt::fmt Threads::Threads)
  # Floating-point traps and assertions: the suite runs with NDEBUG undefined.
  target_compile_options(test_${name} PRIVATE -UNDEBUG)
  # "-w NoTests": a ctest entry whose filter matches no test case fails instead of passing with nothing run (a ';'
  # or a bracket in a test's name used to split or mangle its entry that way).
  catch_discover_tests(test_${name} TEST_PREFIX "${name}: " EXTRA_ARGS -w NoTests PROPERTIES TIMEOUT 300)
endforeach()

# Packaging: a consumer project finds an installed agglo, another pulls it in with add_subdirectory.
add_test(NAME "packaging: find_package"
  COMMAND ${CMAKE_COMMAND} -DAGGLO_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_find
          -DMODE=find_package -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
add_test(NAME "packaging: add_subdirectory"
  COMMAND ${CMAKE_COMMAND} -DAGGLO_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_subdir
          -DMODE=add_subdirectory -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties("packaging: find_package" "packaging: add_subdirectory" PROPERTIES TIMEOUT 600)

# The example programs, run as a new user would.
if(AGGLO_BUILD_EXAMPLES)
  function(agglo_example_test name program)
    cmake_parse_arguments(X "EXPECT_FAIL" "JSON;ERROR_TEXT;OUTPUT_TEXT" "ARGS;FILES;KEYS" ${ARGN})
    set(out "${CMAKE_CURRENT_BINARY_DIR}/example_out/${name}")
    # Lists travel to the script joined by "|", since a ";" would split the command line.
    string(REPLACE ";" "|" args "${X_ARGS}")
    string(REPLACE ";" "|" files "${X_FILES}")
    string(REPLACE ";" "|" keys "${X_KEYS}")
    add_test(NAME "example: ${name}"
      COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:${program}> "-DARGS=${args}" -DOUT=${out} "-DFILES=${files}"
              -DJSON=${X_JSON} "-DKEYS=${keys}" -DEXPECT_FAIL=${X_EXPECT_FAIL} "-DERROR_TEXT=${X_ERROR_TEXT}"
              "-DOUTPUT_TEXT=${X_OUTPUT_TEXT}" -P ${CMAKE_CURRENT_SOURCE_DIR}/examples/run_example.cmake)
    set_tests_properties("example: ${name}" PROPERTIES TIMEOUT 600)
    # Every refusal a test checks becomes a row of docs/checked-inputs.md, written with paths relative to the tree.
    if(X_EXPECT_FAIL)
      string(REPLACE ";" " " shown "${X_ARGS}")
      string(REPLACE "|" "\\|" error_text "${X_ERROR_TEXT}")
      set(row "| `${program}` | `${shown}` | ${error_text} |")
      string(REPLACE "${CMAKE_CURRENT_SOURCE_DIR}/" "tests/" row "${row}")
      string(REPLACE "${CMAKE_CURRENT_BINARY_DIR}/" "" row "${row}")
      string(REPLACE ";" "," row "${row}")
      set_property(GLOBAL APPEND PROPERTY agglo_checked_inputs "${row}")
    endif()
  endfunction()

  agglo_example_test(generate-default agglo-generate ARGS --quiet --out ${CMAKE_CURRENT_BINARY_DIR}/example_out/generate-default
    FILES particles.csv bonds.csv agglomerate.vtk summary.json JSON summary.json
    KEYS n_particles n_large n_small packing_density max_overlap_rel fba_iterations n_bonds coordination_mean
         coordination_sd threshold_l bond_volume_ratio connected runtime_s)
  agglo_example_test(generate-from-packing agglo-generate
    ARGS --quiet --packing ${CMAKE_CURRENT_BINARY_DIR}/example_out/generate-default/particles.csv
         --out ${CMAKE_CURRENT_BINARY_DIR}/example_out/generate-from-packing
    FILES particles.csv bonds.csv summary.json JSON summary.json KEYS n_bonds connected bond_volume_ratio)
  set_tests_properties("example: generate-from-packing" PROPERTIES DEPENDS "example: generate-default")
  agglo_example_test(generate-bad-mixing-ratio agglo-generate ARGS --mixing-ratio 1.5 EXPECT_FAIL
    ERROR_TEXT "--mixing-ratio = 1.5 is invalid; valid range: [0, 1]")
  agglo_example_test(generate-bad-radii agglo-generate ARGS --large-radius 1e-4 EXPECT_FAIL ERROR_TEXT "--large-radius = 1e-04 is invalid; valid range: (--small-radius, inf)")
  agglo_example_test(generate-bad-density agglo-generate ARGS --packing-density 0.8 EXPECT_FAIL
    ERROR_TEXT "--packing-density = 0.8 is invalid; valid range: (0, 0.74)")
  agglo_example_test(generate-bad-kb agglo-generate ARGS --bond-radius-factor 0 EXPECT_FAIL
    ERROR_TEXT "--bond-radius-factor = 0 is invalid; valid range: (0, 1]")
  agglo_example_test(generate-bad-binder agglo-generate ARGS --binder-ratio -1 EXPECT_FAIL
    ERROR_TEXT "--binder-ratio = -1 is invalid; valid range: (0, inf)")
  agglo_example_test(generate-unknown-flag agglo-generate ARGS --frobnicate EXPECT_FAIL
    ERROR_TEXT "unknown option '--frobnicate' (see agglo-generate --help)")
  agglo_example_test(generate-missing-file agglo-generate ARGS --packing /nonexistent.csv EXPECT_FAIL ERROR_TEXT "cannot open /nonexistent.csv")
  # A packing that did not converge is not written as if it had, unless asked for.
  agglo_example_test(generate-unconverged agglo-generate ARGS --max-iterations 0 EXPECT_FAIL
    ERROR_TEXT "the packing did not converge: after 0 iterations (--max-iterations 0) pairs overlap by up to")
  # Past the true overlaps but before the outer radii meet (seed 1: iterations 50 to 69), the run has not converged.
  agglo_example_test(generate-outer-not-met agglo-generate ARGS --max-iterations 55 EXPECT_FAIL
    ERROR_TEXT "the outer radii, at")
  agglo_example_test(generate-allow-unconverged agglo-generate
    ARGS --quiet --max-iterations 0 --allow-unconverged --out ${CMAKE_CURRENT_BINARY_DIR}/example_out/generate-allow-unconverged
    FILES particles.csv bonds.csv JSON summary.json KEYS fba_converged max_overlap_rel)
  # --packing reports the overlap of the file it read, and refuses the options of a generation.
  agglo_example_test(generate-packing-overlap agglo-generate
    ARGS --packing ${CMAKE_CURRENT_SOURCE_DIR}/examples/data/small-overlap/particles.csv
         --out ${CMAKE_CURRENT_BINARY_DIR}/example_out/generate-packing-overlap
    OUTPUT_TEXT "max overlap 1.00e-02" FILES bonds.csv)
  # The force-biased scheme is a choice; the contracting scheme's parameters are checked by their flags.
  agglo_example_test(generate-fixed-radius agglo-generate
    ARGS --quiet --packing-scheme fixed-radius --out ${CMAKE_CURRENT_BINARY_DIR}/example_out/generate-fixed-radius
    FILES particles.csv bonds.csv JSON summary.json KEYS packing_scheme packing_outer_scale fba_converged)
  agglo_example_test(generate-bad-scheme agglo-generate ARGS --packing-scheme shrinking EXPECT_FAIL
    ERROR_TEXT "--packing-scheme: 'shrinking' is not one of contracting, fixed-radius")
  agglo_example_test(generate-bad-contraction-rate agglo-generate ARGS --contraction-rate 0.5 EXPECT_FAIL
    ERROR_TEXT "--contraction-rate = 0.5 is invalid; valid range: [1, 1e+09]")
  agglo_example_test(generate-bad-nominal-density agglo-generate ARGS --initial-nominal-density 0.3 EXPECT_FAIL
    ERROR_TEXT "--initial-nominal-density = 0.3 is invalid")
  # Sizes are refused before anything is allocated: beyond the 32-bit particle indices, and beyond this machine's
  # memory (2e9 particles need about 2 TB).
  agglo_example_test(generate-beyond-indices agglo-generate ARGS --agglomerate-radius 1 EXPECT_FAIL
    ERROR_TEXT "--agglomerate-radius = 1 is invalid; valid range: (--large-radius, 0.474]: it asks for about 2.016e+10 particles")
  agglo_example_test(generate-beyond-memory agglo-generate ARGS --agglomerate-radius 0.46 EXPECT_FAIL
    ERROR_TEXT "--agglomerate-radius 0.46 (about 1.96e+09 particles) needs about")
  agglo_example_test(generate-packing-with-seed agglo-generate
    ARGS --packing ${CMAKE_CURRENT_SOURCE_DIR}/examples/data/small-overlap/particles.csv --seed 4 EXPECT_FAIL
    ERROR_TEXT "--seed does not apply with --packing")
endif()

if(AGGLO_BUILD_EXAMPLES)
  set(compress_out ${CMAKE_CURRENT_BINARY_DIR}/example_out/compress-short)
  agglo_example_test(compress-short agglo-compress
    ARGS --quiet --mixing-ratio 1 --max-deformation 0.004 --wall-speed 0.2 --snapshot-interval 1e-4 --out ${compress_out}
    FILES force_displacement.csv breaks.csv breakage.json force_displacement.png snapshots.vtk.series snapshot_00000.vtk
          checkpoint.bin
    JSON breakage.json
    KEYS breakage_detected n_particles n_bonds steps dt_s runtime_s energy_balance_error)
  # Started again into its folder, the run resumes its checkpoint (finished, it has nothing left to do): the options
  # are compared by value, so --wall-speed=0.2 is --wall-speed 0.2. Other options are refused, naming the difference.
  agglo_example_test(compress-resume agglo-compress
    ARGS --mixing-ratio 1 --max-deformation 0.004 --snapshot-interval 1e-4 --wall-speed=0.20 --out ${compress_out}
    OUTPUT_TEXT "resumed from ${compress_out}/checkpoint.bin")
  agglo_example_test(compress-resume-other-options agglo-compress
    ARGS --mixing-ratio 1 --max-deformation 0.004 --snapshot-interval 1e-4 --wall-speed 0.3 --out ${compress_out}
    EXPECT_FAIL ERROR_TEXT
    "checkpoint.bin holds a run with other options (--wall-speed 0.2 there, 0.3 here): give the same options to resume it")
  set_tests_properties("example: compress-resume" "example: compress-resume-other-options" PROPERTIES
    DEPENDS "example: compress-short")
  # The README's first look, as written there: a small agglomerate that breaks within seconds.
  set(first_look ${CMAKE_CURRENT_BINARY_DIR}/example_out/first-look-generate)
  agglo_example_test(first-look-generate agglo-generate
    ARGS --mixing-ratio 1 --agglomerate-radius 2.5e-3 --out ${first_look} OUTPUT_TEXT "70 particles")
  agglo_example_test(first-look-compress agglo-compress
    ARGS --in ${first_look} --stop-after-break --out ${first_look}/compression
    OUTPUT_TEXT "primary breakage at")
  set_tests_properties("example: first-look-compress" PROPERTIES DEPENDS "example: first-look-generate")
  agglo_example_test(compress-from-files agglo-compress
    ARGS --quiet --in ${CMAKE_CURRENT_BINARY_DIR}/example_out/generate-default --max-deformation 0.001 --wall-speed 0.2
         --snapshot-interval 0 --out ${CMAKE_CURRENT_BINARY_DIR}/example_out/compress-from-files
    FILES force_displacement.csv breakage.json JSON breakage.json KEYS n_particles n_bonds energy_balance_error)
  set_tests_properties("example: compress-from-files" PROPERTIES DEPENDS "example: generate-default")
  # --threads auto on the default agglomerate: two slabs where there are two processors (the same bits as one
  # thread, tests/unit/compression.cpp), one thread on one.
  agglo_example_test(compress-threads-auto agglo-compress
    ARGS --threads auto --in ${CMAKE_CURRENT_BINARY_DIR}/example_out/generate-default --max-deformation 0.0001
         --wall-speed 0.2 --snapshot-interval 0 --checkpoint-interval 0
         --out ${CMAKE_CURRENT_BINARY_DIR}/example_out/compress-threads-auto
    OUTPUT_TEXT "1246 particles, 4385 bonds")
  set_tests_properties("example: compress-threads-auto" PROPERTIES DEPENDS "example: generate-default")
  agglo_example_test(compress-bad-threads agglo-compress ARGS --threads 2.5 EXPECT_FAIL
    ERROR_TEXT "--threads: '2.5' is neither auto nor a whole number in [1, 1024]")
  agglo_example_test(compress-stiffness-step agglo-compress
    ARGS --quiet --mixing-ratio 1 --max-deformation 0.004 --wall-speed 0.2 --time-step stiffness --dt-fraction 0.8
         --snapshot-interval 0 --out ${CMAKE_CURRENT_BINARY_DIR}/example_out/compress-stiffness-step
    FILES breakage.json JSON breakage.json KEYS time_step_rule mean_dt_s rayleigh_time_s energy_balance_error)
  # A scene of the program's own on the compression's physics (experiments/bonded_dem.hpp): the first look's
  # agglomerate thrown at the wall fast enough to break it, obliquely, and the inputs it refuses.
  agglo_example_test(impact-breaks agglo-impact
    ARGS --mixing-ratio 1 --agglomerate-radius 2.5e-3 --speed 30 --angle 20 --out ${CMAKE_CURRENT_BINARY_DIR}/example_out/impact-breaks
    OUTPUT_TEXT "breakage by the paper's criterion: yes" FILES wall_force.csv impact.json
    JSON impact.json KEYS broken_bonds largest_fragment_volume_fraction normal_restitution energy_balance_error)
  agglo_example_test(impact-bad-speed agglo-impact ARGS --speed -1 EXPECT_FAIL
    ERROR_TEXT "--speed = -1 is invalid; valid range: (0, 1000]")
  agglo_example_test(impact-bad-angle agglo-impact ARGS --angle 90 EXPECT_FAIL
    ERROR_TEXT "--angle = 90 is invalid; valid range: [0, 90)")
  agglo_example_test(impact-in-with-seed agglo-impact ARGS --in ${first_look} --seed 3 EXPECT_FAIL
    ERROR_TEXT "--seed does not apply with --in")
  agglo_example_test(impact-unknown-flag agglo-impact ARGS --frobnicate EXPECT_FAIL
    ERROR_TEXT "unknown option '--frobnicate' (see agglo-impact --help)")
  agglo_example_test(compress-bad-time-step agglo-compress ARGS --time-step adaptive EXPECT_FAIL
    ERROR_TEXT "--time-step: 'adaptive' is not one of rayleigh, stiffness")
  agglo_example_test(compress-bad-speed agglo-compress ARGS --wall-speed -1 EXPECT_FAIL
    ERROR_TEXT "--wall-speed = -1 is invalid; valid range: (0, inf)")
  agglo_example_test(compress-bad-deformation agglo-compress ARGS --max-deformation 2 EXPECT_FAIL
    ERROR_TEXT "--max-deformation = 2 is invalid; valid range: (0, 1)")
  agglo_example_test(compress-bad-local-damping agglo-compress ARGS --local-damping 1 EXPECT_FAIL
    ERROR_TEXT "--local-damping = 1 is invalid; valid range: [0, 1)")
  agglo_example_test(compress-bad-chatter-step agglo-compress ARGS --rolling none --rolling-chatter-step 5 EXPECT_FAIL
    ERROR_TEXT "--rolling-chatter-step = 5 is invalid; valid range: 0 with --rolling none")
  agglo_example_test(compress-bad-dt agglo-compress ARGS --dt-fraction 0 EXPECT_FAIL
    ERROR_TEXT "--dt-fraction = 0 is invalid; valid range: (0, 1]")
  # The rolling cap and the chattering law exclude each other; the chatter and the 2020 switch belong to their laws.
  agglo_example_test(compress-bad-collapse-wall-speed agglo-compress ARGS --collapse-wall-speed -1 EXPECT_FAIL
    ERROR_TEXT "--collapse-wall-speed = -1 is invalid; valid range: [0, inf)")
  agglo_example_test(study-bad-collapse-force-fraction agglo-study ARGS --collapse-force-fraction 1 EXPECT_FAIL
    ERROR_TEXT "--collapse-force-fraction = 1 is invalid; valid range: (0, 1)")
  agglo_example_test(compress-chatter-and-cap agglo-compress ARGS --rolling-chatter --rolling-chatter-step 0.2 EXPECT_FAIL
    ERROR_TEXT "--rolling-chatter-step = 0.2 is invalid; valid range: 0 with --rolling-chatter")
  agglo_example_test(compress-chatter-without-constant agglo-compress ARGS --rolling none --rolling-chatter EXPECT_FAIL
    ERROR_TEXT "--rolling-chatter: the chatter belongs to --rolling constant")
  agglo_example_test(compress-compressive-break-alone agglo-compress ARGS --compressive-break EXPECT_FAIL
    ERROR_TEXT "--compressive-break (binder): applies to the musen-2020 bond failure criterion only")
  agglo_example_test(compress-musen-2020 agglo-compress
    ARGS --quiet --mixing-ratio 1 --max-deformation 0.004 --wall-speed 0.2 --bond-failure musen-2020 --compressive-break
         --rolling-chatter --snapshot-interval 0 --out ${CMAKE_CURRENT_BINARY_DIR}/example_out/compress-musen-2020
    FILES breakage.json JSON breakage.json KEYS bond_failure compressive_break rolling_chatter energy_balance_error)
  agglo_example_test(compress-bad-restitution agglo-compress ARGS --restitution 1.5 EXPECT_FAIL
    ERROR_TEXT "--restitution = 1.5 is invalid; valid range: (0, 1]")
  agglo_example_test(compress-bad-poisson agglo-compress ARGS --binder-poisson 0.6 EXPECT_FAIL ERROR_TEXT "--binder-poisson (binder) = 0.6")
  agglo_example_test(compress-bad-choice agglo-compress ARGS --rolling sideways EXPECT_FAIL
    ERROR_TEXT "--rolling: 'sideways' is not one of constant, spring-dashpot, none")
  agglo_example_test(compress-unknown-flag agglo-compress ARGS --frobnicate EXPECT_FAIL
    ERROR_TEXT "unknown option '--frobnicate' (see agglo-compress --help)")
  agglo_example_test(compress-missing-input agglo-compress ARGS --in /nonexistent EXPECT_FAIL ERROR_TEXT "cannot open /nonexistent/particles.csv")
  agglo_example_test(compress-in-duplicate-bond agglo-compress
    ARGS --in ${CMAKE_CURRENT_SOURCE_DIR}/examples/data/duplicate-bond EXPECT_FAIL
    ERROR_TEXT "bonds.csv:4: bond 0-1 is listed twice (first at")
  agglo_example_test(compress-in-overlapping agglo-compress
    ARGS --in ${CMAKE_CURRENT_SOURCE_DIR}/examples/data/overlapping EXPECT_FAIL
    ERROR_TEXT "particles.csv:2 and ${CMAKE_CURRENT_SOURCE_DIR}/examples/data/overlapping/particles.csv:3: particles 0 and 1 overlap by")
  agglo_example_test(compress-in-fractional-index agglo-compress
    ARGS --in ${CMAKE_CURRENT_SOURCE_DIR}/examples/data/fractional-index EXPECT_FAIL
    ERROR_TEXT "bonds.csv:3: column 'i': particle index 0.5 is not an integer")
  agglo_example_test(compress-in-long-bond agglo-compress
    ARGS --in ${CMAKE_CURRENT_SOURCE_DIR}/examples/data/long-bond EXPECT_FAIL
    ERROR_TEXT "bonds.csv:3: bond 1-2 spans a surface gap of 0.007 m, more than 5 times the larger radius")
  agglo_example_test(compress-in-with-mixing-ratio agglo-compress
    ARGS --in ${CMAKE_CURRENT_SOURCE_DIR}/examples/data/small-overlap --mixing-ratio 7 EXPECT_FAIL
    ERROR_TEXT "--mixing-ratio does not apply with --in")
  agglo_example_test(compress-bad-snapshot-interval agglo-compress ARGS --snapshot-interval -1 EXPECT_FAIL
    ERROR_TEXT "--snapshot-interval = -1 is invalid; valid range: [0, inf)")
  agglo_example_test(compress-bad-checkpoint-interval agglo-compress ARGS --checkpoint-interval -5 EXPECT_FAIL
    ERROR_TEXT "--checkpoint-interval = -5 is invalid; valid range: [0, inf)")
  agglo_example_test(compress-absurd-dt agglo-compress ARGS --dt-fraction 1e-300 EXPECT_FAIL
    ERROR_TEXT "steps to --max-deformation, more than the 1e+11 a run may take")
  agglo_example_test(compress-bad-binder-modulus agglo-compress ARGS --binder-youngs-modulus -4e8 EXPECT_FAIL
    ERROR_TEXT "--binder-youngs-modulus (binder) = -4e+08 is invalid")
  agglo_example_test(compress-bad-debris agglo-compress ARGS --debris-particles 0 EXPECT_FAIL
    ERROR_TEXT "--debris-particles = 0 is invalid")

  agglo_example_test(verify-bonds agglo-verify ARGS --quiet --only bonds --out ${CMAKE_CURRENT_BINARY_DIR}/example_out/verify-bonds
    FILES verification.json)
  agglo_example_test(verify-unknown-flag agglo-verify ARGS --frobnicate EXPECT_FAIL
    ERROR_TEXT "unknown option '--frobnicate' (see agglo-verify --help)")
  agglo_example_test(verify-unknown-group agglo-verify ARGS --only foo EXPECT_FAIL
    ERROR_TEXT "--only: 'foo' is not one of chung_ooi, bonds, integrator, stability, stress, work_precision, compression")
endif()

# The floors of include/agglo: no header includes one above it or beside it (docs/design.md, "Floors").
add_test(NAME "layering: no include goes up or sideways"
  COMMAND ${CMAKE_COMMAND} -DINCLUDE_DIR=${PROJECT_SOURCE_DIR}/include -P ${CMAKE_CURRENT_SOURCE_DIR}/layering.cmake)
add_test(NAME "umbrella: agglo.hpp includes every library header that needs only Eigen and nanoflann"
  COMMAND ${CMAKE_COMMAND} -DINCLUDE_DIR=${PROJECT_SOURCE_DIR}/include -P ${CMAKE_CURRENT_SOURCE_DIR}/umbrella.cmake)
add_test(NAME "layering: an include that goes up is refused, naming it"
  COMMAND ${CMAKE_COMMAND} -DINCLUDE_DIR=${PROJECT_SOURCE_DIR}/include -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/layering
          -DLAYERING=${CMAKE_CURRENT_SOURCE_DIR}/layering.cmake -P ${CMAKE_CURRENT_SOURCE_DIR}/layering_refuses.cmake)

# Misuse must fail to compile with a readable message (tests/compile_fail/*.cpp name the message they expect).
get_target_property(eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
get_target_property(nanoflann_includes nanoflann::nanoflann INTERFACE_INCLUDE_DIRECTORIES)
set(compile_fail_includes "")
foreach(dir ${PROJECT_SOURCE_DIR}/include ${eigen_includes} ${nanoflann_includes})
  string(APPEND compile_fail_includes " -I${dir}")
endforeach()
file(GLOB agglo_compile_fail CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/compile_fail/*.cpp")
foreach(source IN LISTS agglo_compile_fail)
  get_filename_component(name "${source}" NAME_WE)
  add_test(NAME "compile fail: ${name}"
    COMMAND ${CMAKE_COMMAND} -DCOMPILER=${CMAKE_CXX_COMPILER} -DSOURCE=${source} "-DINCLUDES=${compile_fail_includes}"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/compile_fail/run_compile_fail.cmake)
endforeach()
include(${CMAKE_CURRENT_SOURCE_DIR}/study.cmake)

# docs/checked-inputs.md is the table of the refusals above, so that it cannot drift from what is tested.
get_property(agglo_checked_inputs GLOBAL PROPERTY agglo_checked_inputs)
if(agglo_checked_inputs)
  file(READ ${CMAKE_CURRENT_SOURCE_DIR}/checked_inputs_header.md checked_inputs_text)
  string(REPLACE ";" "\n" rows "${agglo_checked_inputs}")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/checked-inputs.md "${checked_inputs_text}${rows}\n")
  add_test(NAME "docs: checked-inputs.md is the table of the refusals the tests check"
    COMMAND ${CMAKE_COMMAND} -DGENERATED=${CMAKE_CURRENT_BINARY_DIR}/checked-inputs.md
            -DCOMMITTED=${PROJECT_SOURCE_DIR}/docs/checked-inputs.md -P ${CMAKE_CURRENT_SOURCE_DIR}/check_generated_doc.cmake)
endif()
