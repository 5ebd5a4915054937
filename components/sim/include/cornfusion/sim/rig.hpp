// The sensor rig of the paper's prototype robot (48 x 45 x 42 cm chassis): a TM16 LiDAR on top of the
// electronics cabinet, a RealSense D435 below it looking forward along the row (slightly pitched down),
// the IMU inside the cabinet. Frames (REP-103/105, DESIGN §3):
//   base_link                   x forward, y left, z up; origin on the ground under the robot centre
//   lidar_link                  x forward, y left, z up (the spin axis)
//   camera_link                 x forward, y left, z up (the realsense-ros body frame)
//   camera_color_optical_frame  z forward, x right, y down
//   imu_link                    x forward, y left, z up
// Transform names read T_A_B: maps coordinates in frame B to frame A (p_A = T_A_B * p_B).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace cornfusion::sim {

/// Frame ids as published on /tf_static and in message headers.
inline constexpr const char* kBaseFrame = "base_link";
inline constexpr const char* kLidarFrame = "lidar_link";
inline constexpr const char* kCameraFrame = "camera_link";
inline constexpr const char* kCameraColorOpticalFrame = "camera_color_optical_frame";
inline constexpr const char* kImuFrame = "imu_link";

/// Mounting of the sensors on base_link. Angles are intrinsic Z-Y-X (yaw, then pitch, then roll) of
/// the sensor body frame relative to base_link, REP-103 signs: positive pitch turns x towards -z
/// (nose down).
struct RigParams {
  // LiDAR on top of the electronics cabinet (chassis 42 cm + bracket; optical centre of the unit).
  Eigen::Vector3d lidar_xyz_base_m{0.10, 0.0, 0.46};
  double lidar_roll_deg = 0.0;
  double lidar_pitch_deg = 0.0;
  double lidar_yaw_deg = 0.0;

  // D435 below the LiDAR, centred laterally ("arranged symmetrically"), at the front of the cabinet.
  Eigen::Vector3d camera_xyz_base_m{0.20, 0.0, 0.38};  ///< camera_link origin (the depth imager)
  double camera_pitch_down_deg = 10.0;                  ///< positive = looking down
  double camera_roll_deg = 0.0;
  double camera_yaw_deg = 0.0;
  /// camera_link -> colour imager, in camera_link axes (realsense-ros publishes ~1.5 cm to the left).
  Eigen::Vector3d color_offset_camera_m{0.0, 0.015, 0.0};

  // IMU in the electronics cabinet.
  Eigen::Vector3d imu_xyz_base_m{0.0, 0.0, 0.30};
  double imu_roll_deg = 0.0;
  double imu_pitch_deg = 0.0;
  double imu_yaw_deg = 0.0;
};

/// The rig's transforms, all derived from one RigParams.
struct Extrinsics {
  Eigen::Isometry3d T_base_lidar = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();          ///< camera_link
  Eigen::Isometry3d T_camera_camera_optical = Eigen::Isometry3d::Identity();  ///< camera_link -> colour optical
  Eigen::Isometry3d T_base_camera_optical = Eigen::Isometry3d::Identity();  ///< base -> colour optical
  Eigen::Isometry3d T_base_imu = Eigen::Isometry3d::Identity();
  /// LiDAR points into the colour optical frame: the paper's [R_LtoC, T_LtoC] (eq. 1).
  Eigen::Isometry3d T_camera_optical_lidar = Eigen::Isometry3d::Identity();
};

/// Rotation of a body frame with intrinsic Z-Y-X angles in radians: Rz(yaw) * Ry(pitch) * Rx(roll).
Eigen::Matrix3d rotation_from_rpy(double roll_rad, double pitch_rad, double yaw_rad);

/// The fixed rotation camera_link (x fwd, y left, z up) -> optical (z fwd, x right, y down).
Eigen::Matrix3d R_camera_optical();

/// The transforms of `params`.
/// @throws std::invalid_argument naming the field when a value is not finite or an angle's magnitude
///         is 90 deg or more (pitch) / 180 deg or more (roll, yaw).
Extrinsics make_extrinsics(const RigParams& params);

/// A sensor's pose in the world: T_world_base * T_base_sensor.
inline Eigen::Isometry3d sensor_pose_world(const Eigen::Isometry3d& T_world_base,
                                           const Eigen::Isometry3d& T_base_sensor) {
  return T_world_base * T_base_sensor;
}

}  // namespace cornfusion::sim
