# Every benchmarks/*.cpp is its own program. Each runs a short smoke pass under ctest (--smoke) when tests are built,
# and the full sweep when run by hand (see docs/benchmarks.md).
file(GLOB agglo_benchmarks CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
foreach(source IN LISTS agglo_benchmarks)
  get_filename_component(name "${source}" NAME_WE)
  add_executable(${name} "${source}")
  target_link_libraries(${name} PRIVATE agglo_dev fmt::fmt Threads::Threads)
  if(AGGLO_BUILD_TESTS)
    add_test(NAME "benchmark smoke: ${name}" COMMAND ${name} --smoke --out ${CMAKE_CURRENT_BINARY_DIR}/smoke_${name})
    set_tests_properties("benchmark smoke: ${name}" PROPERTIES TIMEOUT 300)
  endif()
endforeach()
