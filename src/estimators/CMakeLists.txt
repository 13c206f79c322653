# Pure estimation functions: two-view initialization, PnP + RANSAC, Ceres cost
# functions and bundle adjustment. No threads, no database.
add_library(slamdb_estimators
  bundle_adjustment.cc
  pnp.cc
  two_view.cc
)
target_include_directories(slamdb_estimators PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_estimators PUBLIC slamdb_scene Ceres::ceres opencv_core opencv_calib3d)

foreach(t bundle_adjustment_test pnp_test two_view_test)
  slamdb_add_test(${t} SOURCES ${t}.cc LIBS slamdb_estimators)
endforeach()

# Not a test: times OptimizePoseMotionOnly against its former Ceres
# implementation (kept in the bench) and prints the differences.
add_executable(pose_optimization_bench pose_optimization_bench.cc)
target_link_libraries(pose_optimization_bench PRIVATE slamdb_estimators)
