#include "cornfusion/sim/rig.hpp"

#include <cmath>
#include <string>

#include "sensor_detail.hpp"

namespace cornfusion::sim {

namespace {

void check_vector(const char* name, const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) detail::require_finite("RigParams", name, v[i]);
}

void check_angles(const char* roll, double roll_deg, const char* pitch, double pitch_deg, const char* yaw,
                  double yaw_deg) {
  detail::require_open_range("RigParams", roll, roll_deg, -180.0, 180.0);
  detail::require_open_range("RigParams", pitch, pitch_deg, -90.0, 90.0);
  detail::require_open_range("RigParams", yaw, yaw_deg, -180.0, 180.0);
}

Eigen::Isometry3d mount(const Eigen::Vector3d& xyz_m, double roll_deg, double pitch_deg, double yaw_deg) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotation_from_rpy(detail::deg_to_rad(roll_deg), detail::deg_to_rad(pitch_deg),
                                 detail::deg_to_rad(yaw_deg));
  T.translation() = xyz_m;
  return T;
}

}  // namespace

Eigen::Matrix3d rotation_from_rpy(double roll_rad, double pitch_rad, double yaw_rad) {
  return (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Matrix3d R_camera_optical() {
  // Columns: the optical axes expressed in camera_link: x_opt = -y, y_opt = -z, z_opt = +x.
  Eigen::Matrix3d R;
  R << 0.0, 0.0, 1.0,  //
      -1.0, 0.0, 0.0,  //
      0.0, -1.0, 0.0;
  return R;
}

Extrinsics make_extrinsics(const RigParams& p) {
  check_vector("lidar_xyz_base_m", p.lidar_xyz_base_m);
  check_vector("camera_xyz_base_m", p.camera_xyz_base_m);
  check_vector("color_offset_camera_m", p.color_offset_camera_m);
  check_vector("imu_xyz_base_m", p.imu_xyz_base_m);
  check_angles("lidar_roll_deg", p.lidar_roll_deg, "lidar_pitch_deg", p.lidar_pitch_deg, "lidar_yaw_deg",
               p.lidar_yaw_deg);
  check_angles("camera_roll_deg", p.camera_roll_deg, "camera_pitch_down_deg", p.camera_pitch_down_deg,
               "camera_yaw_deg", p.camera_yaw_deg);
  check_angles("imu_roll_deg", p.imu_roll_deg, "imu_pitch_deg", p.imu_pitch_deg, "imu_yaw_deg", p.imu_yaw_deg);

  Extrinsics e;
  e.T_base_lidar = mount(p.lidar_xyz_base_m, p.lidar_roll_deg, p.lidar_pitch_deg, p.lidar_yaw_deg);
  e.T_base_camera = mount(p.camera_xyz_base_m, p.camera_roll_deg, p.camera_pitch_down_deg, p.camera_yaw_deg);
  e.T_camera_camera_optical.linear() = R_camera_optical();
  e.T_camera_camera_optical.translation() = p.color_offset_camera_m;
  e.T_base_camera_optical = e.T_base_camera * e.T_camera_camera_optical;
  e.T_base_imu = mount(p.imu_xyz_base_m, p.imu_roll_deg, p.imu_pitch_deg, p.imu_yaw_deg);
  e.T_camera_optical_lidar = e.T_base_camera_optical.inverse() * e.T_base_lidar;
  return e;
}

}  // namespace cornfusion::sim
