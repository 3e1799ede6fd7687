# libFuzzer targets for the parsers of untrusted input (see docs/FUZZING.md). Built only
# with TANGLED_FUZZ=ON and clang: `make fuzz FUZZ_SECONDS=N`.
add_custom_target(tangled_fuzzers)
foreach(name pcd ply camera_json)
  add_executable(${name}_fuzzer ${name}_fuzzer.cc)
  target_link_libraries(${name}_fuzzer PRIVATE tangled::io)
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  add_dependencies(tangled_fuzzers ${name}_fuzzer)
endforeach()
