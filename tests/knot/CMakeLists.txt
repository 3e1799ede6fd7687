tangled_test(knot_table DEPS tangled::knot)
tangled_test(knot_moves DEPS tangled::knot)
tangled_test(knot_codes DEPS tangled::knot)
tangled_test(knot_rope DEPS tangled::knot)
