tangled_test(io_conformance DEPS tangled::io nlohmann_json::nlohmann_json)
