// Parameters of the sensor synchronisation (DESIGN §5 step 2; the rules: docs/algorithms/sync_projection.md).
#pragma once

#include <cstdint>

namespace cornfusion::sync {

/// Every knob of FusionSync, flat. Times in seconds of the stamps' clock (sim or wall).
/// describe() declares them for the runtime (types, ranges, descriptions) without including it.
struct SyncParams {
  /// A camera frame pairs with a reference when |(t_cam + camera_offset) - (t_lidar + lidar_offset)| <= this.
  /// Half the LiDAR period (0.05 s at 10 Hz) accepts every 3rd camera frame of a 30 Hz stream that lost two.
  double camera_tolerance_s = 0.05;
  /// Added to each stream's header stamps before comparing them (latency or stamp convention of a driver).
  double lidar_time_offset_s = 0.0;
  double camera_time_offset_s = 0.0;
  double imu_time_offset_s = 0.0;
  /// A reference waits at most this long (the graph's clock, from its arrival) for its camera frame and its
  /// closing IMU sample; then it is published with what there is, flagged kTimeout.
  double timeout_s = 0.2;
  /// Two consecutive IMU samples of a slice further apart than this flag the slice kImuGap (200 Hz: 5 ms).
  double imu_max_gap_s = 0.015;
  /// A stamp this much older than its stream's newest means time jumped back (a restarted recording or
  /// simulator): every buffer is cleared and the stamp accepted. Smaller steps back are dropped as out of order.
  double reset_jump_s = 1.0;
  /// Whether a reference waits for an IMU sample at or after it (false for a rig without IMU: no timeout wait).
  bool wait_for_imu = true;
  /// Bounds of the buffers (oldest entries dropped first, counted).
  int max_pending_references = 4;
  int max_camera_frames = 30;
  int max_imu_samples = 2000;
  /// Camera parts (depth, camera info, instances) of one stamp waiting for the others.
  int max_partial_camera_frames = 30;

  template <typename B>
  static void describe(B& p) {
    p.field("camera_tolerance_s", &SyncParams::camera_tolerance_s,
            "largest absolute difference of camera and reference stamps in a pair [s]").range(0.0, 1.0);
    p.field("lidar_time_offset_s", &SyncParams::lidar_time_offset_s,
            "added to LiDAR stamps before matching [s]").range(-1.0, 1.0);
    p.field("camera_time_offset_s", &SyncParams::camera_time_offset_s,
            "added to camera stamps before matching [s]").range(-1.0, 1.0);
    p.field("imu_time_offset_s", &SyncParams::imu_time_offset_s,
            "added to IMU stamps before slicing [s]").range(-1.0, 1.0);
    p.field("timeout_s", &SyncParams::timeout_s,
            "longest wait of a reference for its camera frame and IMU (graph clock) [s]").greater_than(0.0).max(10.0);
    p.field("imu_max_gap_s", &SyncParams::imu_max_gap_s,
            "IMU samples further apart flag the slice as having a gap [s]").greater_than(0.0).max(1.0);
    p.field("reset_jump_s", &SyncParams::reset_jump_s,
            "a stamp this far behind its stream's newest resets the synchroniser [s]").greater_than(0.0).max(1e6);
    p.field("wait_for_imu", &SyncParams::wait_for_imu, "a reference waits for the IMU sample closing its slice");
    p.field("max_pending_references", &SyncParams::max_pending_references,
            "LiDAR scans waiting for their partners (oldest released first, flagged timeout)").range(1, 100);
    p.field("max_camera_frames", &SyncParams::max_camera_frames, "complete camera frames buffered").range(1, 1000);
    p.field("max_imu_samples", &SyncParams::max_imu_samples, "IMU samples buffered").range(2, 100000);
    p.field("max_partial_camera_frames", &SyncParams::max_partial_camera_frames,
            "camera stamps with some parts missing buffered").range(1, 1000);
  }
};

/// @throws std::invalid_argument naming the first field outside the ranges describe() declares.
void validate(const SyncParams& params);

}  // namespace cornfusion::sync
