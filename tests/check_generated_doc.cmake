# Fails when a committed document differs from the one the build generated (GENERATED, COMMITTED: paths).
file(READ "${GENERATED}" generated)
file(READ "${COMMITTED}" committed)
if(NOT generated STREQUAL committed)
  message(FATAL_ERROR "${COMMITTED} is out of date: the tests check other inputs than it lists. Copy ${GENERATED} "
                      "over it and commit it.")
endif()
