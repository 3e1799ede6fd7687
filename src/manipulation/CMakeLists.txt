find_package(dlib REQUIRED)
tangled_library(manipulation
  SOURCES actions.cc
  DEPS tangled::core tangled::knot nlohmann_json::nlohmann_json
  PRIVATE_DEPS dlib::dlib)
