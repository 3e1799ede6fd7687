tangled_test(perception DEPS tangled::perception)
tangled_test(grid DEPS tangled::core Eigen3::Eigen)
target_include_directories(grid_test PRIVATE ${PROJECT_SOURCE_DIR}/src/perception)
