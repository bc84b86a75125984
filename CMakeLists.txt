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

if(AGGLO_BUILD_TESTS OR AGGLO_BUILD_EXAMPLES OR AGGLO_BUILD_BENCHMARKS)
  # Warnings and tuning for our own programs only; the interface target carries none of them.
  add_library(agglo_dev INTERFACE)
  target_link_libraries(agglo_dev INTERFACE agglo::agglo)
  target_compile_options(agglo_dev INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
  if(AGGLO_NATIVE)
    target_compile_options(agglo_dev INTERFACE -march=native)
  endif()
  find_package(fmt REQUIRED)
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
  install(EXPORT aggloTargets NAMESPACE agglo:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/agglo)
  configure_package_config_file(cmake/aggloConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/aggloConfig.cmake"
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/agglo)
  write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/aggloConfigVersion.cmake"
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/aggloConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/aggloConfigVersion.cmake"
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/agglo)
endif()
