add_executable(bagnold
  main.cpp
  command_collide.cpp
  command_run.cpp
  command_study.cpp
  command_advise.cpp
)
target_link_libraries(bagnold PRIVATE bagnold::common bagnold::hard bagnold::soft bagnold::studies Boost::program_options bagnold_warnings)
# The study command finds the plotting script in the source tree it was built from (or installed).
target_compile_definitions(bagnold PRIVATE BAGNOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
