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
# The contact law's lanes vectorise only without errno from sqrt and with floating-point operations
# that may be evaluated unconditionally (values are unchanged: IEEE results, no fast-math; errno and
# the exception flags are never read).
# -ffp-contract=off: no a * b + c is ever fused, so the AVX2 and the baseline copies of the contact law
# (soft_engine.cpp) give the same bits, and both those of a plain loop.
target_compile_options(bagnold_soft PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno -fno-trapping-math -ffp-contract=off>)
