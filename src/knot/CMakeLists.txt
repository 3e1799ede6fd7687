# The KnotInfo table (data/knotinfo/knots.csv) is compiled into the library so the
# command line needs no data path at run time.
set(TANGLED_KNOT_TABLE_FILE ${PROJECT_SOURCE_DIR}/data/knotinfo/knots.csv)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${TANGLED_KNOT_TABLE_FILE})
file(READ ${TANGLED_KNOT_TABLE_FILE} TANGLED_KNOT_TABLE_CSV)
configure_file(knot_table_data.cc.in ${CMAKE_CURRENT_BINARY_DIR}/knot_table_data.cc @ONLY)

tangled_library(knot
  SOURCES
    analysis.cc
    embedding.cc
    gauss_code.cc
    invariants.cc
    knot_table.cc
    laurent.cc
    polyline_csv.cc
    reidemeister.cc
    rope.cc
    ${CMAKE_CURRENT_BINARY_DIR}/knot_table_data.cc
  DEPS tangled::core)
