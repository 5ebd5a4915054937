#include "cornfusion/projection/projection.hpp"

#include <cmath>

#include "cornfusion/projection/errors.hpp"

namespace cornfusion::projection {

void validate_extrinsics(const Eigen::Isometry3d& T) {
  const Eigen::Matrix4d& m = T.matrix();
  if (!m.allFinite()) throw ProjectionError(ProjectionErrorCode::kBadExtrinsics, "T_camera_lidar is not finite");
  const Eigen::Matrix3d R = T.linear();
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err > 1e-6 || R.determinant() < 0.0) {
    throw ProjectionError(ProjectionErrorCode::kBadExtrinsics, "T_camera_lidar's rotation is not a rotation (|R^T R - I| = " +
                                                                   std::to_string(err) + ")");
  }
}

ImagePoints project_points(const std::vector<Eigen::Vector3f>& points, const Eigen::Isometry3d& T,
                           const CameraModel& camera, const ProjectionOptions& options) {
  validate_extrinsics(T);
  if (!std::isfinite(options.min_depth_m) || options.min_depth_m < 0.0) {
    throw ProjectionError(ProjectionErrorCode::kBadParameter, "min_depth_m must be finite and >= 0");
  }
  ImagePoints out;
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d t = T.translation();
  const double r2_max = camera.fov_radius * camera.fov_radius;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f& pl = points[i];
    if (!pl.allFinite()) {
      ++out.non_finite;
      continue;
    }
    const Eigen::Vector3d pc = R * pl.cast<double>() + t;
    if (!(pc.z() > options.min_depth_m)) {
      ++out.behind_camera;
      continue;
    }
    const Eigen::Vector2d xn(pc.x() / pc.z(), pc.y() / pc.z());
    if (xn.squaredNorm() > r2_max) {
      ++out.outside_fov;
      continue;
    }
    const Eigen::Vector2d uv = to_pixel(camera, distort(camera, xn));
    if (!in_image(camera, uv.x(), uv.y())) {
      ++out.outside_fov;
      continue;
    }
    out.points_camera_m.push_back(pc.cast<float>());
    out.pixels_px.push_back(uv.cast<float>());
    out.source_index.push_back(static_cast<uint32_t>(i));
  }
  return out;
}

}  // namespace cornfusion::projection
