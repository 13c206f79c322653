# Pure estimation functions: two-view initialization, PnP + RANSAC, Ceres cost
# functions and bundle adjustment. No threads, no database.
add_library(slamdb_estimators
  bundle_adjustment.cc
  ceres_solver.cc
  intrinsics_refinement.cc
  p3p.cc
  pnp.cc
  pose_graph.cc
  projection.cc
  sim3.cc
  two_view.cc
)
target_include_directories(slamdb_estimators PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_estimators PUBLIC slamdb_scene Ceres::ceres)

# The former Ceres pose optimizer: the reference of the agreement test and the
# baseline of the bench, not part of the product.
add_library(slamdb_pose_optimization_ceres STATIC pose_optimization_ceres.cc)
target_link_libraries(slamdb_pose_optimization_ceres PUBLIC slamdb_estimators)

slamdb_add_test(bundle_adjustment_test SOURCES bundle_adjustment_test.cc
  LIBS slamdb_estimators slamdb_pose_optimization_ceres)
# p3p_test compares with OpenCV's solver, which PnP RANSAC used before.
slamdb_add_test(p3p_test SOURCES p3p_test.cc LIBS slamdb_estimators opencv_core opencv_calib3d)
foreach(t intrinsics_refinement_test pnp_test pose_graph_test sim3_test two_view_test)
  slamdb_add_test(${t} SOURCES ${t}.cc LIBS slamdb_estimators)
endforeach()

# Not a test: times OptimizePoseMotionOnly against its former Ceres
# implementation and prints the differences.
add_executable(pose_optimization_bench pose_optimization_bench.cc)
target_link_libraries(pose_optimization_bench PRIVATE slamdb_pose_optimization_ceres)
