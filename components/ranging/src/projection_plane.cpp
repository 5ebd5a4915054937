#include "cornfusion/ranging/projection_plane.hpp"

namespace cornfusion::ranging {

ProjectionPlane make_projection_plane(const Eigen::Vector3d& origin_base_link_m,
                                      const Eigen::Vector3d& target_base_link_m,
                                      const Eigen::Vector3d& point_base_link_m) {
  ProjectionPlane plane;
  plane.point_base_link_m = point_base_link_m;
  const Eigen::Vector2d horizontal = (target_base_link_m - origin_base_link_m).head<2>();
  const double length = horizontal.norm();
  if (length <= 1e-9) {
    plane.normal_fallback = true;
    return plane;
  }
  plane.normal_base_link = Eigen::Vector3d(horizontal.x() / length, horizontal.y() / length, 0.0);
  plane.right_base_link = Eigen::Vector3d(plane.normal_base_link.y(), -plane.normal_base_link.x(), 0.0);  // n x z
  plane.up_base_link = Eigen::Vector3d::UnitZ();
  return plane;
}

}  // namespace cornfusion::ranging
