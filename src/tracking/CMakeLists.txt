# The forward tracker: initialization, frame/local-map tracking, keyframe
# decision, relocalization. Sibling of mapping and recovery: it talks to them
# only through scene/map_proposal.h types.
add_library(slamdb_tracking
  frame_tracking.cc
  initializer.cc
  keyframe_decision.cc
  local_map.cc
  relocalizer.cc
  tracked_frame.cc
  tracker.cc
)
target_include_directories(slamdb_tracking PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_tracking PUBLIC slamdb_estimators slamdb_place slamdb_scene slamdb_features)

slamdb_add_test(tracking_test
  SOURCES
    frame_tracking_test.cc
    initializer_test.cc
    keyframe_decision_test.cc
    relocalizer_test.cc
    tracker_test.cc
  LIBS slamdb_tracking)

# Relocalization time at growing map sizes; see relocalizer_bench.cc.
add_executable(relocalizer_bench relocalizer_bench.cc)
target_link_libraries(relocalizer_bench PRIVATE slamdb_tracking)
