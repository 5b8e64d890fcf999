# The time-stepped soft-particle engine (library bagnold_soft).
add_library(bagnold_soft
  neighbour_list.cpp
  soft_engine.cpp
  pair_collision.cpp
  soft_run.cpp
  soft_checkpoint.cpp
  soft_bench.cpp
)
add_library(bagnold::soft ALIAS bagnold_soft)
target_link_libraries(bagnold_soft PUBLIC bagnold::common PRIVATE bagnold_warnings)
