cmake_minimum_required(VERSION 3.20)

file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/include/agglo/version.hpp" _agglo_version_lines REGEX "#define AGGLO_VERSION_(MAJOR|MINOR|PATCH) ")
foreach(_line IN LISTS _agglo_version_lines)
  string(REGEX MATCH "AGGLO_VERSION_([A-Z]+) ([0-9]+)" _ "${_line}")
  set(_agglo_${CMAKE_MATCH_1} "${CMAKE_MATCH_2}")
endforeach()

project(agglo VERSION ${_agglo_MAJOR}.${_agglo_MINOR}.${_agglo_PATCH}
        DESCRIPTION "Random agglomerate microstructures and their breakage by DEM (header-only C++20)"
        LANGUAGES CXX)

if(NOT DEFINED PROJECT_IS_TOP_LEVEL)
  string(COMPARE EQUAL "${CMAKE_SOURCE_DIR}" "${PROJECT_SOURCE_DIR}" PROJECT_IS_TOP_LEVEL)
endif()

option(AGGLO_BUILD_TESTS "Build agglo's tests" ${PROJECT_IS_TOP_LEVEL})
option(AGGLO_BUILD_EXAMPLES "Build agglo's example programs" ${PROJECT_IS_TOP_LEVEL})
option(AGGLO_BUILD_BENCHMARKS "Build agglo's benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(AGGLO_INSTALL "Generate agglo's install target" ${PROJECT_IS_TOP_LEVEL})
option(AGGLO_NATIVE "Build our own programs with -march=native" OFF)

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()
if(NOT TARGET nanoflann::nanoflann)
  find_package(nanoflann REQUIRED)
endif()

include(GNUInstallDirs)
add_library(agglo INTERFACE)
add_library(agglo::agglo ALIAS agglo)
target_compile_features(agglo INTERFACE cxx_std_20)
target_include_directories(agglo INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(agglo INTERFACE Eigen3::Eigen nanoflann::nanoflann)

# agglo::io adds the file formats (CSV, JSON, VTK, PNG plots), which need fmt; the core never does.
if(NOT TARGET fmt::fmt)
  find_package(fmt QUIET)
endif()
if(TARGET fmt::fmt)
  add_library(agglo_io INTERFACE)
  add_library(agglo::io ALIAS agglo_io)
  set_target_properties(agglo_io PROPERTIES EXPORT_NAME io)
  target_link_libraries(agglo_io INTERFACE agglo fmt::fmt)
endif()

if(AGGLO_BUILD_TESTS OR AGGLO_BUILD_EXAMPLES OR AGGLO_BUILD_BENCHMARKS)
  # Warnings and tuning for our own programs only; the interface target carries none of them.
  add_library(agglo_dev INTERFACE)
  if(NOT TARGET agglo_io)
    message(FATAL_ERROR "agglo's tests, examples and benchmarks need fmt (Debian: libfmt-dev)")
  endif()
  target_link_libraries(agglo_dev INTERFACE agglo::agglo agglo::io)
  target_compile_options(agglo_dev INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
  if(AGGLO_NATIVE)
    target_compile_options(agglo_dev INTERFACE -march=native)
  endif()
  find_package(Threads REQUIRED)
endif()

if(AGGLO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(AGGLO_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(AGGLO_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

if(AGGLO_INSTALL)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(DIRECTORY include/agglo DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS agglo EXPORT aggloTargets)
  if(TARGET agglo_io)
    install(TARGETS agglo_io EXPORT aggloTargets)
  endif()
  install(EXPORT aggloTargets NAMESPACE agglo:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/agglo)
  if(TARGET agglo_io)
    set(AGGLO_HAS_IO TRUE)
  else()
    set(AGGLO_HAS_IO FALSE)
  endif()
  configure_package_config_file(cmake/aggloConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/aggloConfig.cmake"
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/agglo)
  write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/aggloConfigVersion.cmake"
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/aggloConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/aggloConfigVersion.cmake"
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/agglo)
endif()
