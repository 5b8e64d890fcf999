# Tests of the soft-particle engine: bagnold_unit_test(<name> LIBRARIES bagnold::soft)
