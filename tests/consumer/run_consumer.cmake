# Builds and runs a small consumer project against agglo, either installed (MODE=find_package) or as a subdirectory
# (MODE=add_subdirectory). Fails on any error.
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")

function(run)
  execute_process(COMMAND ${ARGV} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "command failed (${rc}): ${ARGV}\n${out}\n${err}")
  endif()
endfunction()

if(MODE STREQUAL "find_package")
  run(${CMAKE_COMMAND} -S "${AGGLO_SOURCE_DIR}" -B "${WORK_DIR}/agglo-build" -DCMAKE_INSTALL_PREFIX=${WORK_DIR}/prefix
      -DAGGLO_BUILD_TESTS=OFF -DAGGLO_BUILD_EXAMPLES=OFF -DAGGLO_BUILD_BENCHMARKS=OFF -DAGGLO_INSTALL=ON)
  run(${CMAKE_COMMAND} --install "${WORK_DIR}/agglo-build")
  run(${CMAKE_COMMAND} -S "${AGGLO_SOURCE_DIR}/tests/consumer/find_package" -B "${WORK_DIR}/build"
      -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
else()
  run(${CMAKE_COMMAND} -S "${AGGLO_SOURCE_DIR}/tests/consumer/add_subdirectory" -B "${WORK_DIR}/build"
      -DAGGLO_SOURCE_DIR=${AGGLO_SOURCE_DIR})
endif()
run(${CMAKE_COMMAND} --build "${WORK_DIR}/build")
run("${WORK_DIR}/build/consumer")
