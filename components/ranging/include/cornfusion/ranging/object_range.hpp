// Ranging of one object (leaf or stalk), DESIGN §5 step 13, paper 3.2 / Tables 2-3; the exact
// definitions and where they differ from the paper: docs/algorithms/ranging.md.
//
// All positions in base_link (x forward, y left, z up), metres; all distances relative to the
// viewing origin o (options.origin_base_link_m, e.g. the sensor; default the base_link origin). The
// "sensor plane" is the vertical plane x = o.x; a depth is a forward distance from it, x - o.x
// (negative = behind the sensor plane).
//   mean_forward_distance_m = mean(x_i) - o.x            (paper: "Average Distance")
//   centroid = mean(p_i); range_m = |centroid - o|; lateral_m = centroid.y - o.y (left positive)
//   plane: projection_plane.hpp, normal towards the centroid (or options.plant_axis_xy_base_link_m)
//   hull: alpha_shape_2d() of the projected (u, v) points, options.alpha_radius_m
//   left / right / top / bottom: the hull vertex with the smallest u / largest u / largest v /
//     smallest v, reported as the original 3D point and its depth. Ties (within tie_tolerance_m
//     of the extreme): the smaller depth (nearer the sensor plane), then the smaller input index.
//     Points outside the alpha shape (in no kept triangle) cannot be extremes. If the alpha shape is
//     empty (< 3 distinct projections, collinear, or alpha below every triangle's circumradius),
//     the extremes are taken over all used points and extremes_from_all_points is set.
#pragma once

#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "cornfusion/ranging/alpha_shape.hpp"
#include "cornfusion/ranging/projection_plane.hpp"

namespace cornfusion::ranging {

struct RangingOptions {
  /// Alpha radius of the hull [m]: keep triangles with circumradius <= it. Must exceed half the
  /// largest point gap to hold the object together (LiDAR rings 2 deg apart: 4.4 cm gap at 1.25 m);
  /// +infinity = convex hull. Only which points can be extremes depends on it.
  double alpha_radius_m = 0.05;
  /// Viewing origin in base_link [m] (sensor position); every distance is relative to it.
  Eigen::Vector3d origin_base_link_m = Eigen::Vector3d::Zero();
  /// If set: the plane normal points from the origin to this vertical axis (x, y in base_link [m]),
  /// e.g. the plant's stalk, as the paper states; otherwise to the object's own centroid.
  std::optional<Eigen::Vector2d> plant_axis_xy_base_link_m;
  /// Extreme-point ties: candidates within this of the extreme coordinate [m], >= 0.
  double tie_tolerance_m = 1e-9;
};

/// @throws std::invalid_argument naming the field: alpha not > 0, non-finite origin / axis,
///         tie tolerance negative or non-finite.
void validate(const RangingOptions& options);

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct HullExtreme {
  std::size_t index = kNoIndex;  ///< into the input points; kNoIndex when there is no point
  Eigen::Vector3d point_base_link_m = Eigen::Vector3d::Constant(kNaN);  ///< the original point
  Eigen::Vector2d point_plane_m = Eigen::Vector2d::Constant(kNaN);      ///< its (u, v)
  double depth_m = kNaN;  ///< point.x - origin.x; negative = behind the sensor plane
};

struct ObjectRange {
  std::size_t num_points_used = 0;     ///< finite input points (duplicates count: they are measurements)
  std::size_t num_points_skipped = 0;  ///< non-finite input points
  double mean_forward_distance_m = kNaN;
  Eigen::Vector3d centroid_base_link_m = Eigen::Vector3d::Constant(kNaN);
  double range_m = kNaN;
  double lateral_m = kNaN;
  ProjectionPlane plane;                        ///< default (forward) plane when no point is used
  std::vector<Eigen::Vector2d> points_plane_m;  ///< (u, v) per input point; NaN where skipped
  AlphaShape hull;                              ///< of points_plane_m; indices into the input
  HullExtreme left, right, top, bottom;
  bool extremes_from_all_points = false;  ///< the alpha shape was empty (see the file comment)
};

/// Ranges one object. Empty input (or only non-finite points): num_points_used == 0, every distance
/// NaN, empty hull, extremes with index kNoIndex. Any order of the same points gives the same
/// result except for indices and ties broken by index.
/// @throws std::invalid_argument as validate().
ObjectRange range_object(const std::vector<Eigen::Vector3d>& points_base_link_m, const RangingOptions& options);

/// The outer ring of the largest hull polygon as (u, v) points [m], counter-clockwise, not closed:
/// what HullFeatures.hull carries. Empty when the hull is empty.
std::vector<Eigen::Vector2d> largest_outer_ring_plane_m(const ObjectRange& range);

}  // namespace cornfusion::ranging
