add_executable(tangled
  main.cc
  cmd_knot.cc
  cmd_cloud.cc
  cmd_sim.cc
  cmd_infer.cc
  cmd_learning.cc
  cmd_experiments.cc)
target_link_libraries(tangled PRIVATE tangled::core tangled::knot tangled::io tangled::sim tangled::inference tangled::learning tangled::manipulation tangled::experiments CLI11::CLI11 nlohmann_json::nlohmann_json)
tangled_warnings(tangled)
