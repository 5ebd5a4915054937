# components/stalks: FILL-DBSCAN stalk clustering (DESIGN §5 step 12, docs/algorithms/stalks.md).

# ---- stalk algorithms (cornfusion_stalks) --------------------------------------------------------
# Pure algorithm library: DBSCAN on our kd-tree (2D, 3D), FILL-DBSCAN, point cloud file readers,
# stalk tracking across frames, row-line fit.
# Eigen only. dbscan.cpp must not fuse a*a + b into FMAs: the eps test must round exactly as
# scikit-learn's, so ties at eps agree (kdtree.hpp).
cornfusion_library(cornfusion_stalks
  SOURCES src/error.cpp src/dbscan.cpp src/fill_dbscan.cpp src/cloud_file.cpp src/tracking.cpp src/row_fit.cpp
  DEPS Eigen3::Eigen)
set_source_files_properties(src/dbscan.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# ---- end stalk algorithms ------------------------------------------------------------------------

# ---- corn stalks (corn-stalks) -------------------------------------------------------------------
# `corn stalks FILE ...`: `corn` runs corn-stalks from its own directory for `corn stalks ...`.
add_executable(corn-stalks tools/corn_stalks.cpp)
target_link_libraries(corn-stalks PRIVATE cornfusion_stalks cornfusion_warnings)
install(TARGETS corn-stalks RUNTIME DESTINATION bin)
# ---- end corn stalks -----------------------------------------------------------------------------

# ---- stalks component ----
# cornfusion::stalks::StalkClustering (component.cpp): /fusion/object_points + /tf_static -> /stalks/objects
# (FILL-DBSCAN or the plain 3D DBSCAN baseline of the stalk instances, leaves passed through) and
# /stalks/clusters (StalkArray). cornfusion::stalks::StalkTracking (tracking_component.cpp): /stalks/clusters +
# odometry (/fusion/motion, or the truth pose, or none) -> /stalks/tracks (StalkTracks), /stalks/rows
# (RowLines). TransformTree from cornfusion_projection.
cornfusion_component(cornfusion_stalks_component SOURCES component.cpp tracking_component.cpp
  DEPS cornfusion_stalks cornfusion_projection cornfusion_common)
# ---- end stalks component ----
