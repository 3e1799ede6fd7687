tangled_test(experiments DEPS tangled::experiments)
tangled_test(experiments_cli DEPS tangled::manipulation tangled::inference)
add_dependencies(experiments_cli_test tangled)
