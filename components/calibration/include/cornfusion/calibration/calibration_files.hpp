// Calibration in the formats users have (issue 9 item 5), read and validated with file:line:column errors:
//   camera intrinsics as ROS camera_info YAML (the camera_calibration_parsers layout that
//     camera_calibration / camera_info_manager write: image_width, image_height, camera_name, camera_matrix,
//     distortion_model, distortion_coefficients, rectification_matrix, projection_matrix; matrices as
//     {rows, cols, data});
//   extrinsics as a small YAML of frame pairs:
//     transforms:
//       - parent: base_link
//         child: lidar_link
//         translation: [0.10, 0.0, 0.46]          # metres, child origin in the parent frame
//         rotation: [0.0, 0.0, 0.0, 1.0]           # unit quaternion x, y, z, w (parent <- child)
//     (or rotation_matrix: [9 numbers, row-major] instead of rotation).
// Unknown keys are errors, as in launch files; nothing is normalised silently.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "cornfusion/common/camera_info.hpp"

namespace cornfusion::calibration {

/// A calibration file problem; what() is "file:line:column: message" (1-based; line 0 = the whole file).
class CalibrationError : public std::runtime_error {
 public:
  CalibrationError(const std::string& file, int line, int column, const std::string& message);
  const std::string& file() const noexcept { return file_; }
  int line() const noexcept { return line_; }
  int column() const noexcept { return column_; }

 private:
  std::string file_;
  int line_, column_;
};

/// A camera_info YAML file's content.
struct CameraCalibration {
  std::string camera_name;
  common::CameraIntrinsics intrinsics;                       ///< K, distortion, size
  Eigen::Matrix3d rectification = Eigen::Matrix3d::Identity();  ///< R (identity for a monocular camera)
  Eigen::Matrix<double, 3, 4> projection = Eigen::Matrix<double, 3, 4>::Zero();  ///< P
};

/// Reads and validates a camera_info YAML file.
/// @throws CalibrationError for unreadable or malformed YAML, a missing or unknown key, a matrix whose rows x cols
/// differ from its layout or from its data's length, non-finite numbers, fx or fy <= 0 (a negative focal length),
/// a principal point outside the image, K's last row not (0, 0, 1), a distortion model other than plumb_bob (5
/// coefficients), rational_polynomial (8), equidistant (4) or none (0), a rectification matrix that is not a
/// rotation, or a projection matrix with fx' or fy' <= 0.
CameraCalibration read_camera_info_yaml(const std::string& path);

/// The file text of `c` in the same layout (read_camera_info_yaml(write) gives `c` back to the digits printed: 17
/// significant).
std::string camera_info_yaml(const CameraCalibration& c);

/// One frame pair of an extrinsics file.
struct FrameTransform {
  std::string parent;
  std::string child;
  Eigen::Isometry3d T_parent_child = Eigen::Isometry3d::Identity();
};

/// Reads and validates an extrinsics YAML file.
/// @throws CalibrationError for malformed YAML, a missing or unknown key, an empty or repeated frame pair, a
/// parent equal to its child, a translation that is not 3 finite numbers, a quaternion that is not 4 finite
/// numbers of norm 1 (within 1e-6), a rotation matrix that is not 9 finite numbers forming a rotation
/// (|R Rᵀ − I| <= 1e-6 and det R = +1 within 1e-6), or both/neither of rotation and rotation_matrix.
std::vector<FrameTransform> read_extrinsics_yaml(const std::string& path);

/// The file text of `transforms` (quaternions, 17 significant digits).
std::string extrinsics_yaml(const std::vector<FrameTransform>& transforms);

}  // namespace cornfusion::calibration
