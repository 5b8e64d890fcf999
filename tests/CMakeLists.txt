find_package(Catch2 2.13 REQUIRED)
include(Catch)

# Catch2 v2 (Debian 12) is header-only: compile its runner once and share it.
add_library(bagnold_catch_main STATIC catch_main.cpp)
target_link_libraries(bagnold_catch_main PUBLIC Catch2::Catch2)

# One executable per test file keeps rebuilds small and failures local.
function(bagnold_unit_test name)
  add_executable(test_${name} unit/test_${name}.cpp)
  target_link_libraries(test_${name} PRIVATE bagnold::common bagnold_catch_main bagnold_warnings)
  catch_discover_tests(test_${name} TEST_PREFIX "${name}: " PROPERTIES LABELS unit)
endfunction()

foreach(name
    box cell_grid random packing contact_laws material head_on_collision
    stress contacts block_average case_file results_io snapshot checkpoint results_folder)
  bagnold_unit_test(${name})
endforeach()

# Command-line tests run the real `bagnold` executable.
bagnold_unit_test(cli)
target_compile_definitions(test_cli PRIVATE BAGNOLD_EXECUTABLE="$<TARGET_FILE:bagnold>"
                                            BAGNOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_cli bagnold)
