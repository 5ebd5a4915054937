// sensor_msgs/CameraInfo <-> pinhole intrinsics with distortion.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cornfusion/common/message_error.hpp"
#include "sensor_msgs/msg/CameraInfo.h"

namespace cornfusion::common {

/// A pinhole camera in pixels. distortion_model is a ROS name ("plumb_bob": k1 k2 t1 t2 k3,
/// "rational_polynomial": 8 coefficients, "equidistant": 4) or "" / "none" without distortion.
struct CameraIntrinsics {
  uint32_t width = 0;
  uint32_t height = 0;
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  double skew = 0.0;  ///< K(0,1)
  std::string distortion_model;
  std::vector<double> distortion;

  /// K as a matrix.
  Eigen::Matrix3d K() const;
  /// Whether any distortion coefficient is non-zero.
  bool has_distortion() const;
};

/// The intrinsics of `msg`, validated.
/// @throws MessageError kBadIntrinsics when: width/height 0; K non-finite; fx or fy <= 0; K(2,2) != 1
/// or K's bottom row not (0,0,1); principal point outside the image; distortion model unknown or its
/// coefficient count wrong (plumb_bob 5, rational_polynomial 8, equidistant 4) or non-finite;
/// binning or ROI in use (not supported: the pipeline uses full-resolution aligned images).
CameraIntrinsics intrinsics_from_camera_info(const sensor_msgs::msg::CameraInfo& msg);

/// A CameraInfo for `intrinsics` (R = identity, P = [K | 0], no binning, full ROI).
sensor_msgs::msg::CameraInfo to_camera_info(const CameraIntrinsics& intrinsics, const std_msgs::msg::Header& header);

}  // namespace cornfusion::common
