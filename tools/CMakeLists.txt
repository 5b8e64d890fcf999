add_executable(bagnold
  main.cpp
)
target_link_libraries(bagnold PRIVATE bagnold::common Boost::program_options bagnold_warnings)
