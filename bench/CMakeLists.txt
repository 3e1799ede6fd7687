tangled_bench(io DEPS tangled::io)
target_include_directories(io_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/io)
tangled_bench(knot DEPS tangled::knot)
