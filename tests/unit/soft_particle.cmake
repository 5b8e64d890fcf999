# Tests of the soft-particle engine.
bagnold_unit_test(soft_collisions LIBRARIES bagnold::soft)
bagnold_unit_test(soft_engine LIBRARIES bagnold::soft)
bagnold_unit_test(soft_neighbour_list LIBRARIES bagnold::soft)
bagnold_validation_test(soft_validation LIBRARIES bagnold::soft)
bagnold_unit_test(soft_run LIBRARIES bagnold::soft)
