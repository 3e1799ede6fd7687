tangled_test(score DEPS tangled::inference)
tangled_test(moves DEPS tangled::inference)
