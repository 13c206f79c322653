# Place recognition: the ORB vocabulary tree, BoW vectors and the keyframe
# database (inverted file) that relocalization, loop detection and map
# merging query.
# The shipped vocabulary is built in (.incbin): the generated source names
# the file and its hash, and a changed file re-runs the configure step.
set(SLAMDB_VOCABULARY ${PROJECT_SOURCE_DIR}/data/orb_vocabulary.bin)
set(SLAMDB_VOCABULARY_NAME data/orb_vocabulary.bin)
file(SHA256 ${SLAMDB_VOCABULARY} SLAMDB_VOCABULARY_SHA256)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SLAMDB_VOCABULARY})
configure_file(shipped_vocabulary.cc.in
               ${CMAKE_CURRENT_BINARY_DIR}/shipped_vocabulary.cc @ONLY)

add_library(slamdb_place
  candidate_groups.cc
  keyframe_database.cc
  node_matching.cc
  vocabulary.cc
  ${CMAKE_CURRENT_BINARY_DIR}/shipped_vocabulary.cc
)
target_include_directories(slamdb_place PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_place PUBLIC slamdb_scene slamdb_features
  PRIVATE slamdb_util)

slamdb_add_test(place_test
  SOURCES keyframe_database_test.cc vocabulary_test.cc
  LIBS slamdb_place slamdb_util)

# Retrieval and query cost on real sequences; see place_bench.cc.
add_executable(place_bench place_bench.cc)
target_link_libraries(place_bench PRIVATE slamdb_place slamdb_io slamdb_util)

slamdb_add_test(place_real_test
  LABELS unit real_data
  SOURCES place_real_test.cc
  LIBS slamdb_place slamdb_io)
