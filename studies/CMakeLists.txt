# The study runner and the regime map (library bagnold_studies): matched hard/soft cases over a
# sweep, run in parallel, tabled, classified.
find_package(Threads REQUIRED)
add_library(bagnold_studies
  study_spec.cpp
  matched_cases.cpp
  classification.cpp
  regime_tables.cpp
  study_runner.cpp
  advise.cpp
  tangential_calibration.cpp
)
add_library(bagnold::studies ALIAS bagnold_studies)
target_link_libraries(bagnold_studies PUBLIC bagnold::common bagnold::soft bagnold::hard Threads::Threads
                      PRIVATE bagnold_warnings)
