tangled_library(core
  SOURCES atomic_file.cc error.cc json.cc polyline.cc progress.cc version.cc
  DEPS Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_definitions(tangled_core PRIVATE TANGLED_VERSION="${PROJECT_VERSION}")
