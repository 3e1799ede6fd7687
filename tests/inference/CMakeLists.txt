tangled_test(score DEPS tangled::inference)
tangled_test(moves DEPS tangled::inference)
tangled_test(infer DEPS tangled::inference tangled::io tangled::learning nlohmann_json::nlohmann_json)
tangled_test(sim_eval DEPS tangled::inference tangled::learning TIMEOUT 3600)
