tangled_library(inference
  SOURCES infer.cc overlay_svg.cc particle_filter.cc score.cc
  DEPS tangled::perception tangled::knot tangled::core
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
