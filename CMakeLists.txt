cmake_minimum_required(VERSION 3.21)
project(bagnold VERSION 0.1.0 DESCRIPTION "Hard- and soft-particle granular shear flow" LANGUAGES CXX)

# Release unless the user chose otherwise: the validation tests and benchmarks assume an optimised build.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

option(BAGNOLD_WARNINGS_AS_ERRORS "Treat compiler warnings as errors (CI turns this on)" OFF)
option(BAGNOLD_WITH_MPI "Spread studies over MPI ranks (Open MPI from Debian: libopenmpi-dev openmpi-bin)" OFF)
option(BAGNOLD_BUILD_TESTS "Build the Catch2 test suite" ${PROJECT_IS_TOP_LEVEL})

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(fmt 8 REQUIRED)

# Warning flags travel with every bagnold target through this interface target.
add_library(bagnold_warnings INTERFACE)
target_compile_options(bagnold_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${BAGNOLD_WARNINGS_AS_ERRORS}>:-Werror>)

add_subdirectory(common)
add_subdirectory(engines)
add_subdirectory(studies)
add_subdirectory(tools)

if(BAGNOLD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
