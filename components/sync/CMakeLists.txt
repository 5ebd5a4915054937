# components/sync: sensor synchronisation (DESIGN §5 step 2, docs/algorithms/sync_projection.md).

# ---- synchronisation logic (cornfusion_sync) -----------------------------------------------------
# Pure library on stamps (no messages, no runtime): Synchronizer (LiDAR reference, nearest camera frame,
# IMU slice) and StampJoiner (parts of one frame by exact stamp). Used by the sync and projection components.
cornfusion_library(cornfusion_sync SOURCES src/sync_params.cpp)
# ---- end synchronisation logic -------------------------------------------------------------------

# ---- sync component (cornfusion_sync_component) --------------------------------------------------
# cornfusion::sync::FusionSync: /lidar/points + depth + camera info + instances + /imu/data -> /fusion/sync/*.
cornfusion_component(cornfusion_sync_component SOURCES component.cpp
  DEPS cornfusion_sync cornfusion_common)
# ---- end sync component --------------------------------------------------------------------------
