# The event-driven hard-particle engine (library bagnold_hard).
add_library(bagnold_hard
  collision_operators.cpp
)
add_library(bagnold::hard ALIAS bagnold_hard)
target_link_libraries(bagnold_hard PUBLIC bagnold::common PRIVATE bagnold_warnings)
