tangled_library(learning
  SOURCES loss.cc
  DEPS tangled::core)
