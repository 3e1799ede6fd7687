add_subdirectory(core)
add_subdirectory(perception)
add_subdirectory(inference)
add_subdirectory(learning)
