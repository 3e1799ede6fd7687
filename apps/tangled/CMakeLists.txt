add_executable(tangled
  main.cc)
target_link_libraries(tangled PRIVATE tangled::core CLI11::CLI11 nlohmann_json::nlohmann_json)
tangled_warnings(tangled)
