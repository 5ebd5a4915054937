// The plane an object is projected on for its hull (paper 3.2: "perpendicular to the line
// connecting the maize axis and the robot axis"). Both axes are vertical lines, so that line is
// horizontal: the plane is vertical, its normal the horizontal direction from the viewing origin to
// the target (the object's centroid, or a given plant axis), and it passes through the centroid.
// In-plane coordinates, metres: u along `right` = normal x z (horizontal; standing at the origin
// facing the target, to the right), v along `up` = +z; (u, v) = (0, 0) at the centroid.
// Frame: base_link (x forward, y left, z up).
#pragma once

#include <Eigen/Core>

namespace cornfusion::ranging {

struct ProjectionPlane {
  Eigen::Vector3d point_base_link_m = Eigen::Vector3d::Zero();  ///< (u, v) = (0, 0): the centroid
  Eigen::Vector3d normal_base_link = Eigen::Vector3d::UnitX();  ///< unit, horizontal, origin -> target
  Eigen::Vector3d right_base_link = -Eigen::Vector3d::UnitY();  ///< unit, horizontal, normal x z
  Eigen::Vector3d up_base_link = Eigen::Vector3d::UnitZ();
  /// The target was within 1e-9 m horizontally of the origin (straight above / below it): the
  /// normal fell back to +x (forward), so right = -y.
  bool normal_fallback = false;
};

/// The plane through `point_base_link_m` whose normal is the horizontal direction from
/// `origin_base_link_m` to `target_base_link_m` (only their x, y matter for the normal).
/// @pre all arguments finite (not checked here; object_range() checks its inputs).
ProjectionPlane make_projection_plane(const Eigen::Vector3d& origin_base_link_m,
                                      const Eigen::Vector3d& target_base_link_m,
                                      const Eigen::Vector3d& point_base_link_m);

/// (u, v) of p: its offset from the plane point along right and up (the orthogonal projection).
inline Eigen::Vector2d to_plane_m(const ProjectionPlane& plane, const Eigen::Vector3d& p_base_link_m) {
  const Eigen::Vector3d d = p_base_link_m - plane.point_base_link_m;
  return {d.dot(plane.right_base_link), d.dot(plane.up_base_link)};
}

/// The point of the plane at (u, v), in base_link.
inline Eigen::Vector3d from_plane_m(const ProjectionPlane& plane, const Eigen::Vector2d& uv_m) {
  return plane.point_base_link_m + uv_m.x() * plane.right_base_link + uv_m.y() * plane.up_base_link;
}

}  // namespace cornfusion::ranging
