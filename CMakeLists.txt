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

# A checking build (CI runs the unit tests in one): AddressSanitizer, UndefinedBehaviorSanitizer
# (every report fatal) and libstdc++'s assertions, for every target in the tree.
option(BAGNOLD_SANITIZE "Build with AddressSanitizer, UBSan and -D_GLIBCXX_ASSERTIONS" OFF)
if(BAGNOLD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
                      -D_GLIBCXX_ASSERTIONS)
  add_link_options(-fsanitize=address,undefined)
endif()

# Fuzzing (tests/fuzz, tools/fuzz.sh): libFuzzer needs clang; the library is instrumented for
# coverage and checked by ASan and UBSan.
option(BAGNOLD_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)
if(BAGNOLD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "BAGNOLD_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(common)
add_subdirectory(engines)
add_subdirectory(studies)
add_subdirectory(tools)

if(BAGNOLD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BAGNOLD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Installation: the libraries, their headers (under include/bagnold, as the source tree lays them
# out), the bagnold command, the plotting script and a package config for find_package(bagnold).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set_target_properties(bagnold_common PROPERTIES EXPORT_NAME common)
set_target_properties(bagnold_soft PROPERTIES EXPORT_NAME soft)
set_target_properties(bagnold_hard PROPERTIES EXPORT_NAME hard)
set_target_properties(bagnold_studies PROPERTIES EXPORT_NAME studies)
install(TARGETS bagnold_common bagnold_soft bagnold_hard bagnold_studies bagnold_warnings
        EXPORT bagnoldTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS bagnold RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(dir common engines studies)
  install(DIRECTORY ${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/bagnold/${dir} FILES_MATCHING PATTERN "*.hpp")
endforeach()
install(FILES tools/plot_regime_map.py DESTINATION ${CMAKE_INSTALL_DATADIR}/bagnold)
set(bagnold_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/bagnold)
install(EXPORT bagnoldTargets NAMESPACE bagnold:: DESTINATION ${bagnold_cmake_dir})
configure_package_config_file(cmake/bagnoldConfig.cmake.in ${PROJECT_BINARY_DIR}/bagnoldConfig.cmake
                              INSTALL_DESTINATION ${bagnold_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/bagnoldConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/bagnoldConfig.cmake ${PROJECT_BINARY_DIR}/bagnoldConfigVersion.cmake
        DESTINATION ${bagnold_cmake_dir})
