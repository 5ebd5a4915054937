# Fusion tests (components/fusion).

# ---- fusion algorithms (cornfusion_fusion) -------------------------------------------------------
find_package(PCL 1.13 REQUIRED COMPONENTS common filters)
cornfusion_gtest(test_fusion_voxel SOURCES test_fusion_voxel.cpp DEPS cornfusion_fusion pcl_common pcl_filters)
# The NDT tests read the real Velodyne pair from ../shared/data/small_gicp (skipped when absent).
cornfusion_gtest(test_fusion_ndt SOURCES test_fusion_ndt.cpp DEPS cornfusion_fusion TIMEOUT 300)
target_compile_definitions(test_fusion_ndt PRIVATE
  CORNFUSION_SMALL_GICP_DIR="${PROJECT_SOURCE_DIR}/../shared/data/small_gicp")
# The gyro bias estimator is tested on the simulator's own IMU model and trajectory (cornfusion_sim_sensors).
cornfusion_gtest(test_fusion_imu SOURCES test_fusion_imu.cpp DEPS cornfusion_fusion cornfusion_sim_sensors)
cornfusion_gtest(test_fusion_weights SOURCES test_fusion_weights.cpp DEPS cornfusion_fusion)
# FrameFusion (the MotionFusion stage's per-frame logic) on a constructed scene with a known motion.
cornfusion_gtest(test_fusion_motion SOURCES test_fusion_motion.cpp DEPS cornfusion_fusion)
cornfusion_gtest(test_fusion_object_noise SOURCES test_fusion_object_noise.cpp DEPS cornfusion_fusion)
# ---- end fusion algorithms -----------------------------------------------------------------------

# ---- fusion component (cornfusion_fusion_component) ----------------------------------------------
# Loads libcornfusion_fusion_component.so from lib/components by class name.
cornfusion_gtest(test_fusion_component SOURCES test_fusion_component.cpp
  DEPS cornfusion_runtime cornfusion_common cornfusion_msgs TIMEOUT 60)
add_dependencies(test_fusion_component cornfusion_fusion_component)
# ---- end fusion component ------------------------------------------------------------------------
