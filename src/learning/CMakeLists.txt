find_package(dlib REQUIRED)
tangled_library(learning
  SOURCES loss.cc structural_svm.cc
  DEPS tangled::core
  PRIVATE_DEPS dlib::dlib)
