tangled_test(perception DEPS tangled::perception)
