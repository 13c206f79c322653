# The recovery worker: registers untracked frames from their database rows
# after every (re)initialization and relocalization. Sibling of tracking and
# mapping: it reads the database and map snapshots, and returns what to write.
add_library(slamdb_recovery
  frame_registration.cc
  recovery_worker.cc
)
target_include_directories(slamdb_recovery PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_recovery PUBLIC slamdb_estimators slamdb_db slamdb_scene slamdb_features)

slamdb_add_test(recovery_test
  SOURCES frame_registration_test.cc recovery_worker_test.cc
  LIBS slamdb_recovery)
