tangled_test(loss DEPS tangled::learning)
