# components/projection: LiDAR -> camera projection with FOV matching and contour screening with Euclidean
# clustering (DESIGN §5 step 7, paper 2.1 / 2.3 eqs. 1-3, docs/algorithms/sync_projection.md).

# ---- projection and screening (cornfusion_projection) --------------------------------------------
# Pure algorithm library on Eigen / OpenCV types: camera model with distortion, projection, point in
# polygon, kd-tree, Euclidean clustering, screening, static transform tree. No PCL, no DDS, no runtime.
cornfusion_library(cornfusion_projection
  SOURCES src/camera_model.cpp src/projection.cpp src/polygon.cpp src/kdtree.cpp src/euclidean_cluster.cpp
    src/screening.cpp src/transform_tree.cpp
  DEPS cornfusion_common Eigen3::Eigen opencv_core)
# ---- end projection and screening ----------------------------------------------------------------

# ---- projection component (cornfusion_projection_component) --------------------------------------
# cornfusion::projection::ContourScreening: /fusion/sync/* + /tf_static -> /fusion/object_points.
cornfusion_component(cornfusion_projection_component SOURCES component.cpp
  DEPS cornfusion_projection cornfusion_sync cornfusion_common)
# ---- end projection component --------------------------------------------------------------------
