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
  catch_discover_tests(test_${name} TEST_PREFIX "${name}: " PROPERTIES TIMEOUT 300)
endforeach()

# Packaging: a consumer project finds an installed agglo, another pulls it in with add_subdirectory.
add_test(NAME "packaging: find_package"
  COMMAND ${CMAKE_COMMAND} -DAGGLO_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_find
          -DMODE=find_package -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
add_test(NAME "packaging: add_subdirectory"
  COMMAND ${CMAKE_COMMAND} -DAGGLO_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_subdir
          -DMODE=add_subdirectory -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties("packaging: find_package" "packaging: add_subdirectory" PROPERTIES TIMEOUT 600)
