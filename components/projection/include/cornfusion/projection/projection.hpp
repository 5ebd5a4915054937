// LiDAR points into the image (paper 2.1, eqs. 1-2) with field-of-view matching:
//   p_C = T_camera_lidar p_L                      (eq. 1: [R_LtoC | T_LtoC])
//   Z_C [u v 1]^T = K D(p_C / Z_C)                (eq. 2, D the lens distortion of camera_model.hpp)
// Points are removed before anything else, in this order (each counted): not finite; behind the camera
// (Z_C <= min_depth_m); outside the field of view (normalised radius beyond the camera's fov_radius, or
// the pixel outside the image). What is left is what the camera sees: the paper's FOV matching.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "cornfusion/projection/camera_model.hpp"

namespace cornfusion::projection {

struct ProjectionOptions {
  double min_depth_m = 0.05;  ///< points with Z_C <= this are behind the camera [m], >= 0
};

/// The points of a cloud that fall in the image, in input order.
struct ImagePoints {
  std::vector<Eigen::Vector3f> points_camera_m;  ///< in the camera optical frame
  std::vector<Eigen::Vector2f> pixels_px;        ///< (u, v), inside the image
  std::vector<uint32_t> source_index;            ///< index into the input cloud
  std::size_t non_finite = 0;
  std::size_t behind_camera = 0;
  std::size_t outside_fov = 0;
};

/// @throws ProjectionError kBadExtrinsics if T_camera_lidar is not finite or its rotation is not
///         orthonormal (|R^T R - I| > 1e-6, det < 0).
void validate_extrinsics(const Eigen::Isometry3d& T_camera_lidar);

/// Projects `points_lidar_m` (LiDAR frame) into `camera`. Empty input gives empty output.
/// @pre camera from make_camera_model(). @throws as validate_extrinsics; kBadParameter for a negative or
///      non-finite options.min_depth_m.
ImagePoints project_points(const std::vector<Eigen::Vector3f>& points_lidar_m, const Eigen::Isometry3d& T_camera_lidar,
                           const CameraModel& camera, const ProjectionOptions& options = {});

}  // namespace cornfusion::projection
