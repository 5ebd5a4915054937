#include "cornfusion/ranging/object_range.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cornfusion::ranging {

void validate(const RangingOptions& options) {
  if (!(options.alpha_radius_m > 0.0))
    throw std::invalid_argument("RangingOptions.alpha_radius_m must be > 0 (+inf for the convex hull), got " +
                                std::to_string(options.alpha_radius_m));
  if (!options.origin_base_link_m.allFinite())
    throw std::invalid_argument("RangingOptions.origin_base_link_m must be finite");
  if (options.plant_axis_xy_base_link_m && !options.plant_axis_xy_base_link_m->allFinite())
    throw std::invalid_argument("RangingOptions.plant_axis_xy_base_link_m must be finite");
  if (!(options.tie_tolerance_m >= 0.0) || !std::isfinite(options.tie_tolerance_m))
    throw std::invalid_argument("RangingOptions.tie_tolerance_m must be finite and >= 0, got " +
                                std::to_string(options.tie_tolerance_m));
}

namespace {

/// The candidate maximising key(i); ties within `tolerance` go to the smaller depth, then index.
template <class Key>
std::size_t pick_extreme(const std::vector<std::size_t>& candidates, const std::vector<Eigen::Vector3d>& points,
                         double tolerance, Key key) {
  double best_key = -std::numeric_limits<double>::infinity();
  for (const std::size_t i : candidates) best_key = std::max(best_key, key(i));
  std::size_t best = kNoIndex;
  for (const std::size_t i : candidates) {
    if (key(i) < best_key - tolerance) continue;
    if (best == kNoIndex || points[i].x() < points[best].x() || (points[i].x() == points[best].x() && i < best))
      best = i;
  }
  return best;
}

}  // namespace

ObjectRange range_object(const std::vector<Eigen::Vector3d>& points_base_link_m, const RangingOptions& options) {
  validate(options);
  const Eigen::Vector3d& origin = options.origin_base_link_m;
  const std::size_t n = points_base_link_m.size();
  ObjectRange result;
  std::vector<std::size_t> used;
  used.reserve(n);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    if (points_base_link_m[i].allFinite()) {
      used.push_back(i);
      sum += points_base_link_m[i];
    }
  }
  result.num_points_used = used.size();
  result.num_points_skipped = n - used.size();
  result.points_plane_m.assign(n, Eigen::Vector2d::Constant(kNaN));
  if (used.empty()) {
    result.hull = alpha_shape_2d(result.points_plane_m, {options.alpha_radius_m});
    return result;
  }

  const Eigen::Vector3d centroid = sum / static_cast<double>(used.size());
  result.centroid_base_link_m = centroid;
  result.mean_forward_distance_m = centroid.x() - origin.x();
  result.range_m = (centroid - origin).norm();
  result.lateral_m = centroid.y() - origin.y();
  const Eigen::Vector3d target = options.plant_axis_xy_base_link_m
                                     ? Eigen::Vector3d(options.plant_axis_xy_base_link_m->x(),
                                                       options.plant_axis_xy_base_link_m->y(), centroid.z())
                                     : centroid;
  result.plane = make_projection_plane(origin, target, centroid);
  for (const std::size_t i : used) result.points_plane_m[i] = to_plane_m(result.plane, points_base_link_m[i]);
  result.hull = alpha_shape_2d(result.points_plane_m, {options.alpha_radius_m});

  // Candidates: every used point whose projection is a vertex of a kept triangle.
  std::vector<char> on_hull(n, 0);
  for (const auto& tri : result.hull.triangles)
    for (const std::size_t v : tri) on_hull[v] = 1;
  std::vector<std::size_t> candidates;
  for (const std::size_t i : used) {
    const std::size_t c = result.hull.canonical_index[i];
    if (c != kNoIndex && on_hull[c]) candidates.push_back(i);
  }
  if (candidates.empty()) {
    candidates = used;
    result.extremes_from_all_points = true;
  }
  const auto& uv = result.points_plane_m;
  const double tol = options.tie_tolerance_m;
  const auto make = [&](std::size_t i) {
    HullExtreme e;
    e.index = i;
    e.point_base_link_m = points_base_link_m[i];
    e.point_plane_m = uv[i];
    e.depth_m = points_base_link_m[i].x() - origin.x();
    return e;
  };
  result.left = make(pick_extreme(candidates, points_base_link_m, tol, [&](std::size_t i) { return -uv[i].x(); }));
  result.right = make(pick_extreme(candidates, points_base_link_m, tol, [&](std::size_t i) { return uv[i].x(); }));
  result.top = make(pick_extreme(candidates, points_base_link_m, tol, [&](std::size_t i) { return uv[i].y(); }));
  result.bottom = make(pick_extreme(candidates, points_base_link_m, tol, [&](std::size_t i) { return -uv[i].y(); }));
  return result;
}

std::vector<Eigen::Vector2d> largest_outer_ring_plane_m(const ObjectRange& range) {
  std::vector<Eigen::Vector2d> ring;
  if (range.hull.polygons.empty()) return ring;
  for (const std::size_t i : range.hull.polygons.front().outer) ring.push_back(range.points_plane_m[i]);
  return ring;
}

}  // namespace cornfusion::ranging
