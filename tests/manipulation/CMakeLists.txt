tangled_test(actions DEPS tangled::manipulation tangled::sim)
tangled_test(one_move DEPS tangled::manipulation tangled::experiments tangled::sim)
