find_package(dlib REQUIRED)
tangled_library(learning
  SOURCES loss.cc structural_svm.cc ground_truth.cc dataset.cc training.cc evaluation.cc
  DEPS tangled::core tangled::inference tangled::io tangled::knot nlohmann_json::nlohmann_json
  PRIVATE_DEPS dlib::dlib)
