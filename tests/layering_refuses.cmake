# tests/layering.cmake must refuse an arrow up: a copy of include/ whose core/vec.hpp includes a force driver.
#   cmake -DINCLUDE_DIR=include -DWORK_DIR=DIR -DLAYERING=tests/layering.cmake -P tests/layering_refuses.cmake
file(REMOVE_RECURSE "${WORK_DIR}")
file(COPY "${INCLUDE_DIR}/agglo" DESTINATION "${WORK_DIR}/include")
file(APPEND "${WORK_DIR}/include/agglo/core/vec.hpp" "\n#include \"agglo/forces/bond_forces.hpp\"\n")
execute_process(COMMAND ${CMAKE_COMMAND} -DINCLUDE_DIR=${WORK_DIR}/include -P ${LAYERING}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0)
  message(FATAL_ERROR "the layering check accepted core/vec.hpp including forces/bond_forces.hpp:\n${out}")
endif()
string(FIND "${err}" "core/vec.hpp (floor 0) includes forces/bond_forces.hpp above it (floor 6)" at)
if(at EQUAL -1)
  message(FATAL_ERROR "the layering check failed without naming the arrow:\n${err}")
endif()
