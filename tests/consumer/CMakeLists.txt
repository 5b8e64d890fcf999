# A project that uses an installed bagnold: find_package, the shared layer and the soft engine.
cmake_minimum_required(VERSION 3.21)
project(bagnold_consumer LANGUAGES CXX)
find_package(bagnold 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE bagnold::soft)
