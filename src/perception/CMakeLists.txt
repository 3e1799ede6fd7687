tangled_library(perception
  SOURCES perception.cc segmentation.cc table_plane.cc
  DEPS tangled::core tangled::io Eigen3::Eigen)
