tangled_library(experiments
  SOURCES action_trials.cc closed_loop.cc report.cc table3.cc
  DEPS tangled::core tangled::knot tangled::io tangled::sim tangled::inference tangled::learning
       tangled::manipulation)
