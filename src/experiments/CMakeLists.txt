tangled_library(experiments
  SOURCES closed_loop.cc report.cc table3.cc
  DEPS tangled::core tangled::knot tangled::io tangled::sim tangled::inference tangled::learning
       tangled::manipulation)
