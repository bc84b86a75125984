# Every examples/NAME.cpp becomes the program agglo-NAME (underscores become dashes).
file(GLOB agglo_examples CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
foreach(source IN LISTS agglo_examples)
  get_filename_component(name "${source}" NAME_WE)
  string(REPLACE "_" "-" program "agglo-${name}")
  add_executable(${program} "${source}")
  target_link_libraries(${program} PRIVATE agglo_dev fmt::fmt Threads::Threads)
endforeach()

# agglo-study runs one study across the ranks of mpirun when MPI is there (AGGLO_WITH_MPI); without it, the same
# program runs on one machine, and shards plus --merge spread a study over a batch system.
if(AGGLO_STUDY_MPI)
  target_link_libraries(agglo-study PRIVATE MPI::MPI_CXX)
  target_compile_definitions(agglo-study PRIVATE AGGLO_STUDY_MPI=1)
endif()
