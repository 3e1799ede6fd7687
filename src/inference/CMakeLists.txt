# infer.cc needs the knot module (tangled::knot); until its CMakeLists.txt is in the
# tree, the library holds the ordering, features and particle filter only.
if(EXISTS ${PROJECT_SOURCE_DIR}/src/knot/CMakeLists.txt)
  tangled_library(inference
    SOURCES infer.cc particle_filter.cc score.cc
    DEPS tangled::perception tangled::knot tangled::core
    PRIVATE_DEPS nlohmann_json::nlohmann_json)
else()
  tangled_library(inference
    SOURCES particle_filter.cc score.cc
    DEPS tangled::perception tangled::core
    PRIVATE_DEPS nlohmann_json::nlohmann_json)
endif()
