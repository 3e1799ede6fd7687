tangled_test(experiments DEPS tangled::experiments)
