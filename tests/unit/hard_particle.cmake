# Tests of the hard-particle engine: bagnold_unit_test(<name> LIBRARIES bagnold::hard)
