# The event-driven hard-particle engine (library bagnold_hard).
add_library(bagnold_hard
  collision_operators.cpp
  cell_lattice.cpp
  engine_config.cpp
  engine.cpp
  hard_checkpoint.cpp
  bench.cpp
  hard_run.cpp
)
add_library(bagnold::hard ALIAS bagnold_hard)
target_link_libraries(bagnold_hard PUBLIC bagnold::common PRIVATE bagnold_warnings)

# Stand-alone throughput driver (bench.hpp): bagnold_hard_bench [N] [nu] [e] [shear] [coll/particle] [D].
add_executable(bagnold_hard_bench bench_main.cpp)
target_link_libraries(bagnold_hard_bench PRIVATE bagnold::hard bagnold_warnings)

# The calendar alone, HeapCalendar against the boost::heap calendar: bagnold_calendar_bench [N] [events].
add_executable(bagnold_calendar_bench calendar_bench.cpp)
target_link_libraries(bagnold_calendar_bench PRIVATE bagnold::hard bagnold_warnings)

# What a random read of memory costs by footprint, the yardstick of the engine's scaling beyond the
# caches: bagnold_memory_probe [MiB ...].
add_executable(bagnold_memory_probe memory_probe.cpp)
target_link_libraries(bagnold_memory_probe PRIVATE bagnold::common bagnold_warnings)
