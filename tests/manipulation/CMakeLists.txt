tangled_test(actions DEPS tangled::manipulation tangled::sim)
