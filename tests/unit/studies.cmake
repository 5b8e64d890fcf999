# Tests of the study runner and the regime map.
bagnold_unit_test(study_classification LIBRARIES bagnold::studies)
bagnold_unit_test(study_spec LIBRARIES bagnold::studies)
bagnold_unit_test(study_runner LIBRARIES bagnold::studies)
bagnold_unit_test(study_advise LIBRARIES bagnold::studies)
bagnold_unit_test(study_time_left LIBRARIES bagnold::studies)
# The runner's and advice's end-to-end tests run the real executable and the plotting script.
foreach(t study_runner study_advise)
  target_compile_definitions(test_${t} PRIVATE BAGNOLD_EXECUTABLE="$<TARGET_FILE:bagnold>"
                                               BAGNOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_${t} bagnold)
endforeach()

# The physics of the map: the quick study end to end and the dilute limit (label validation).
bagnold_validation_test(regime_map_validation LIBRARIES bagnold::studies)
target_compile_definitions(test_regime_map_validation PRIVATE BAGNOLD_EXECUTABLE="$<TARGET_FILE:bagnold>"
                                                              BAGNOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_regime_map_validation bagnold)

# With MPI: the same study under mpirun -np 2 (CI builds with -DBAGNOLD_WITH_MPI=ON).
if(BAGNOLD_WITH_MPI)
  bagnold_unit_test(study_mpi)
  target_compile_definitions(test_study_mpi PRIVATE BAGNOLD_EXECUTABLE="$<TARGET_FILE:bagnold>"
                                                    MPIEXEC_EXECUTABLE="${MPIEXEC_EXECUTABLE}"
                                                    MPIEXEC_NUMPROC_FLAG="${MPIEXEC_NUMPROC_FLAG}")
  add_dependencies(test_study_mpi bagnold)
endif()
