tangled_test(cli DEPS tangled::core)
add_dependencies(cli_test tangled)
