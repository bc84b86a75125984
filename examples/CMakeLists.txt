# Every examples/NAME.cpp becomes the program agglo-NAME (underscores become dashes).
file(GLOB agglo_examples CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
foreach(source IN LISTS agglo_examples)
  get_filename_component(name "${source}" NAME_WE)
  string(REPLACE "_" "-" program "agglo-${name}")
  add_executable(${program} "${source}")
  target_link_libraries(${program} PRIVATE agglo_dev fmt::fmt Threads::Threads)
endforeach()
