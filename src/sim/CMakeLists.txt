# MuJoCo 2.2.2's CMake config needs libqhull-dev (and OpenGL) to be found.
find_package(mujoco REQUIRED)

tangled_library(sim
  SOURCES
    camera.cc
    curve_util.cc
    knot_library.cc
    layout_metrics.cc
    lay_on_table.cc
    manipulation.cc
    rope_physics.cc
    rope_type.cc
    scene.cc
  DEPS tangled::core tangled::io tangled::knot nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE_DEPS mujoco::mujoco)
