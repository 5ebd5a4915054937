# Projection and screening tests (components/projection).

# ---- projection and screening (cornfusion_projection) --------------------------------------------
# The camera models against OpenCV's projectPoints / fisheye::projectPoints (calib3d, test only).
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d)
cornfusion_gtest(test_projection SOURCES test_projection.cpp DEPS cornfusion_projection opencv_calib3d)
# Our Euclidean clustering against PCL's EuclideanClusterExtraction (PCL only in this test's .cpp).
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search segmentation)
cornfusion_gtest(test_projection_pcl SOURCES test_projection_pcl.cpp DEPS cornfusion_projection ${PCL_LIBRARIES})
target_include_directories(test_projection_pcl SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
# On a real simulated frame (the simulator's rig, sweep, depth and ground-truth instances).
cornfusion_gtest(test_projection_sim SOURCES test_projection_sim.cpp
  DEPS cornfusion_projection cornfusion_sim opencv_imgproc TIMEOUT 300)
# ---- end projection and screening ----------------------------------------------------------------

# ---- projection component (cornfusion_projection_component) --------------------------------------
# Loads libcornfusion_projection_component.so (and the sync component) from lib/components by class name.
cornfusion_gtest(test_projection_component SOURCES test_projection_component.cpp
  DEPS cornfusion_runtime cornfusion_common cornfusion_msgs TIMEOUT 60)
add_dependencies(test_projection_component cornfusion_projection_component cornfusion_sync_component)
# ---- end projection component --------------------------------------------------------------------
