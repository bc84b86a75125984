# The floors of include/agglo, lowest first (docs/design.md, "Floors"). A header may include the headers of lower
# floors, and those of its own folder on its own floor or below; never a header above it, nor a folder beside it on
# the same floor. So no arrow goes up and none closes a circle. An entry is a folder or one header; a header
# belongs to the longest entry that holds it, and every header must belong to one.
#   cmake -DINCLUDE_DIR=include -P tests/layering.cmake
set(floors
  "core version.hpp"
  "geometry sampling spatial io"
  "packing graph"
  "bonds/bond_set.hpp bonds/volume_calibration.hpp"
  "contact bonds"
  "walls"
  "forces"
  "integrate"
  "fragments stats"
  "microstructure experiments"
  "app/model_io"
  "app/study app/verification"
  "agglo.hpp")

# Sets floor_of and entry_of for a path relative to include/agglo; both empty when no entry holds it.
function(place relative)
  set(best_floor "")
  set(best_entry "")
  set(best_length -1)
  set(index 0)
  foreach(floor IN LISTS floors)
    string(REPLACE " " ";" entries "${floor}")
    foreach(entry IN LISTS entries)
      string(LENGTH "${entry}" length)
      if((relative STREQUAL entry OR relative MATCHES "^${entry}/") AND length GREATER best_length)
        set(best_floor ${index})
        set(best_entry "${entry}")
        set(best_length ${length})
      endif()
    endforeach()
    math(EXPR index "${index} + 1")
  endforeach()
  set(floor_of "${best_floor}" PARENT_SCOPE)
  set(entry_of "${best_entry}" PARENT_SCOPE)
endfunction()

get_filename_component(INCLUDE_DIR "${INCLUDE_DIR}" ABSOLUTE)
file(GLOB_RECURSE headers RELATIVE "${INCLUDE_DIR}/agglo" "${INCLUDE_DIR}/agglo/*.hpp")
list(SORT headers)
set(problems "")
set(arrows 0)
foreach(header IN LISTS headers)
  place("${header}")
  if(floor_of STREQUAL "")
    string(APPEND problems "\n  ${header}: on no floor (place its folder in tests/layering.cmake)")
    continue()
  endif()
  set(floor ${floor_of})
  string(REGEX MATCH "^[^/]+" folder "${header}")
  file(STRINGS "${INCLUDE_DIR}/agglo/${header}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]agglo/")
  foreach(line IN LISTS lines)
    string(REGEX REPLACE ".*[<\"]agglo/([^>\"]+)[>\"].*" "\\1" target "${line}")
    math(EXPR arrows "${arrows} + 1")
    place("${target}")
    string(REGEX MATCH "^[^/]+" target_folder "${target}")
    if(floor_of STREQUAL "")
      string(APPEND problems "\n  ${header} includes ${target}, which does not exist or is on no floor")
    elseif(floor_of GREATER floor)
      string(APPEND problems "\n  ${header} (floor ${floor}) includes ${target} above it (floor ${floor_of})")
    elseif(floor_of EQUAL floor AND NOT target_folder STREQUAL folder)
      string(APPEND problems "\n  ${header} includes ${target} beside it (both on floor ${floor})")
    endif()
  endforeach()
endforeach()
list(LENGTH headers count)
if(problems)
  message(FATAL_ERROR "include/agglo breaks its layering:${problems}")
endif()
message(STATUS "${count} headers, ${arrows} includes of agglo headers, none up or beside")
