find_package(Catch2 2.13 REQUIRED)
include(Catch)

# Catch2 v2 (Debian 12) is header-only: compile its main once and share it.
add_library(bagnold_catch_main STATIC catch_main.cpp)
target_link_libraries(bagnold_catch_main PUBLIC Catch2::Catch2)

add_executable(bagnold_unit_tests
  unit/test_box.cpp
  unit/test_cell_grid.cpp
  unit/test_random.cpp
  unit/test_packing.cpp
  unit/test_contact_laws.cpp
  unit/test_material.cpp
  unit/test_head_on_collision.cpp
  unit/test_stress.cpp
  unit/test_contacts.cpp
  unit/test_block_average.cpp
  unit/test_case_file.cpp
  unit/test_results_io.cpp
  unit/test_snapshot.cpp
  unit/test_checkpoint.cpp
  unit/test_cli.cpp
)
target_link_libraries(bagnold_unit_tests PRIVATE bagnold::common bagnold_catch_main bagnold_warnings)
catch_discover_tests(bagnold_unit_tests TEST_PREFIX "unit: ")
