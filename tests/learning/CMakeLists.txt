tangled_test(loss DEPS tangled::learning)
tangled_test(structural_svm DEPS tangled::learning)
