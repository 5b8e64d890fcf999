add_executable(bagnold
  main.cpp
  command_collide.cpp
  command_run.cpp
  command_study.cpp
  command_bench.cpp
  command_advise.cpp
)
target_link_libraries(bagnold PRIVATE bagnold::common bagnold::hard bagnold::soft bagnold::studies Boost::program_options bagnold_warnings)
# The study command finds the plotting script in the source tree it was built from (or installed).
target_compile_definitions(bagnold PRIVATE BAGNOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Studies over several processes (mpirun -np K bagnold study ...) when built with MPI.
if(BAGNOLD_WITH_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_sources(bagnold PRIVATE study_mpi.cpp)
  target_link_libraries(bagnold PRIVATE MPI::MPI_CXX)
else()
  target_sources(bagnold PRIVATE study_no_mpi.cpp)
endif()
