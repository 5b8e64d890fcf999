# Tests of the study runner and the regime map.
bagnold_unit_test(study_classification LIBRARIES bagnold::studies)
bagnold_unit_test(study_spec LIBRARIES bagnold::studies)
bagnold_unit_test(study_runner LIBRARIES bagnold::studies)
bagnold_unit_test(study_advise LIBRARIES bagnold::studies)
