tangled_library(manipulation
  SOURCES actions.cc
  DEPS tangled::core tangled::knot)
