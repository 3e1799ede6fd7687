tangled_test(knot_table DEPS tangled::knot)
