# tangled_library(<module> SOURCES ... DEPS ...): the library tangled_<module>, alias
# tangled::<module>, public headers in include/, private ones beside the sources.
function(tangled_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(tangled_${name} ${ARG_SOURCES})
  add_library(tangled::${name} ALIAS tangled_${name})
  target_include_directories(tangled_${name}
    PUBLIC ${PROJECT_SOURCE_DIR}/include
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(tangled_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  tangled_warnings(tangled_${name})
endfunction()

function(tangled_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
    -Wno-deprecated-declarations)
endfunction()

# tangled_test(<name> DEPS ...): builds <name>_test.cc against GoogleTest and registers
# every test in it with CTest. Tests run from the build tree with TANGLED_SHARED_DIR and
# TANGLED_DATA_DIR defined to the shared/ and data/ folders.
function(tangled_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "DEPS;SOURCES" ${ARGN})
  add_executable(${name}_test ${name}_test.cc ${ARG_SOURCES})
  target_link_libraries(${name}_test PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name}_test PRIVATE
    TANGLED_SHARED_DIR="${TANGLED_SHARED_DIR}" TANGLED_DATA_DIR="${TANGLED_DATA_DIR}"
    TANGLED_CLI="$<TARGET_FILE:tangled>")
  target_include_directories(${name}_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  tangled_warnings(${name}_test)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  gtest_discover_tests(${name}_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${ARG_TIMEOUT})
endfunction()

# tangled_bench(<name> DEPS ...): builds <name>_bench.cc against Google Benchmark.
function(tangled_bench name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name}_bench ${name}_bench.cc)
  target_link_libraries(${name}_bench PRIVATE ${ARG_DEPS} benchmark::benchmark benchmark::benchmark_main)
  target_compile_definitions(${name}_bench PRIVATE
    TANGLED_SHARED_DIR="${TANGLED_SHARED_DIR}" TANGLED_DATA_DIR="${TANGLED_DATA_DIR}")
  tangled_warnings(${name}_bench)
endfunction()
