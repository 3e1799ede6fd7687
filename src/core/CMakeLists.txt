tangled_library(core
  SOURCES atomic_file.cc error.cc polyline.cc progress.cc version.cc
  DEPS Eigen3::Eigen)
target_compile_definitions(tangled_core PRIVATE TANGLED_VERSION="${PROJECT_VERSION}")
