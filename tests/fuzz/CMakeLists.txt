# libFuzzer targets (clang): bagnold -DBAGNOLD_FUZZ=ON with CXX=clang++; tools/fuzz.sh runs them.
foreach(target case_file checkpoint)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE bagnold::common)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
