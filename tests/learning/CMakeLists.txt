tangled_test(loss DEPS tangled::learning)
tangled_test(structural_svm DEPS tangled::learning)
tangled_test(ground_truth DEPS tangled::learning tangled::sim)
tangled_test(learning_cli DEPS tangled::learning nlohmann_json::nlohmann_json)
