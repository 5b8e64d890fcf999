find_package(Catch2 2.13 REQUIRED)
include(Catch)

# Catch2 v2 (Debian 12) is header-only: compile its runner once and share it.
add_library(bagnold_catch_main STATIC catch_main.cpp)
target_link_libraries(bagnold_catch_main PUBLIC Catch2::Catch2)

# One executable per test file keeps rebuilds small and failures local.
# bagnold_unit_test(name [LIBRARIES lib...]): tests/unit/test_<name>.cpp against the shared layer and
# the given engine libraries.
function(bagnold_unit_test name)
  cmake_parse_arguments(ARG "" "" "LIBRARIES" ${ARGN})
  add_executable(test_${name} unit/test_${name}.cpp)
  target_link_libraries(test_${name} PRIVATE bagnold::common ${ARG_LIBRARIES} bagnold_catch_main bagnold_warnings)
  # A name with ';' would be split by ctest into fragments that match nothing; --warn NoTests makes
  # such a fragment fail instead of passing with no test run.
  # TIMEOUT: a hang fails its test instead of running into the CI's limit (the slowest unit test takes
  # about 40 s in the sanitizer build).
  catch_discover_tests(test_${name} TEST_PREFIX "${name}: " EXTRA_ARGS --warn NoTests PROPERTIES LABELS unit
                       TIMEOUT 900)
endfunction()

foreach(name
    box cell_grid random packing contact_laws material step_stability
    stress contacts block_average case_file results_io snapshot checkpoint results_folder)
  bagnold_unit_test(${name})
endforeach()

# Physics validations (VALIDATION.md) in CI-sized versions: tests/validation/test_<name>.cpp.
function(bagnold_validation_test name)
  cmake_parse_arguments(ARG "" "" "LIBRARIES" ${ARGN})
  add_executable(test_${name} validation/test_${name}.cpp)
  target_link_libraries(test_${name} PRIVATE bagnold::common ${ARG_LIBRARIES} bagnold_catch_main bagnold_warnings)
  catch_discover_tests(test_${name} TEST_PREFIX "${name}: " EXTRA_ARGS --warn NoTests PROPERTIES LABELS validation
                       TIMEOUT 1800)
endfunction()

# Each engine lists its own tests.
include(unit/hard_particle.cmake)
include(unit/soft_particle.cmake)
include(unit/studies.cmake)

# Command-line tests run the real `bagnold` executable.
bagnold_unit_test(cli)
target_compile_definitions(test_cli PRIVATE BAGNOLD_EXECUTABLE="$<TARGET_FILE:bagnold>"
                                            BAGNOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_cli bagnold)

# Kills and stop signals against the real executable.
bagnold_unit_test(faults)
target_compile_definitions(test_faults PRIVATE BAGNOLD_EXECUTABLE="$<TARGET_FILE:bagnold>")
add_dependencies(test_faults bagnold)

# The bad-input catalogue (tests/bad_inputs/) through the real executable.
bagnold_unit_test(bad_inputs)
target_compile_definitions(test_bad_inputs PRIVATE BAGNOLD_EXECUTABLE="$<TARGET_FILE:bagnold>"
                                                   BAGNOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_bad_inputs bagnold)

# Install and consume: a project outside the tree finds the installed bagnold and runs a collision.
add_test(NAME "install: a consumer project finds the installed bagnold and runs a collision"
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-work -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties("install: a consumer project finds the installed bagnold and runs a collision"
                     PROPERTIES LABELS install TIMEOUT 600)

# The calendar benchmark on a short stream: it runs, and the two calendars pop the same sequence.
add_test(NAME "calendar bench: HeapCalendar and BoostHeapCalendar pop the same sequence"
         COMMAND bagnold_calendar_bench 1000 20000)
set_tests_properties("calendar bench: HeapCalendar and BoostHeapCalendar pop the same sequence" PROPERTIES LABELS unit)

# The memory probe (docs/hard-engine.md, seventh round): one row of numbers for a footprint, and a
# footprint out of range refused with a non-zero exit.
add_test(NAME "memory probe: one CSV row of timings per footprint" COMMAND bagnold_memory_probe 1)
set_tests_properties("memory probe: one CSV row of timings per footprint" PROPERTIES LABELS unit
                     PASS_REGULAR_EXPRESSION "footprint_mib,latency_ns,[a-z0-9_,]+\n1,[0-9.]+,[0-9.]+,[0-9.]+,[0-9.]+,[0-9.]+,[0-9.]+,[0-9.]+\n")
add_test(NAME "memory probe: a footprint out of range is refused" COMMAND bagnold_memory_probe 0)
set_tests_properties("memory probe: a footprint out of range is refused" PROPERTIES LABELS unit WILL_FAIL TRUE)
