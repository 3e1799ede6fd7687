tangled_test(atomic_file DEPS tangled::core)
tangled_test(progress DEPS tangled::core)
tangled_test(polyline DEPS tangled::core)
