tangled_library(io
  SOURCES depth_image.cc lzf.cc mapped_file.cc pcd.cc ply.cc point_cloud.cc record_codec.cc
  DEPS tangled::core
  PRIVATE_DEPS PNG::PNG nlohmann_json::nlohmann_json)
