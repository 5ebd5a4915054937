// Row lines from stalk positions (issue 7 item 3): one line per side of the robot through the stalk
// positions, and from them the robot's lateral offset from the inter-row centre line and its heading
// error. Frame: base_link (x forward, y left, z up), metres, radians; only x and y are used.
//   sides: first a stalk with y > 0 belongs to the left row, y < 0 to the right row (y == 0:
//     neither); with both lines fitted, each stalk moves to the nearer line and both are refitted
//     until nothing moves (at a large heading the far stalks of one row cross y = 0);
//   line per side: total least squares (the principal axis of the points: minimises perpendicular
//     distances, so a row at any heading is fitted alike), refitted once without the stalks farther
//     than outlier_m from the first fit; needs >= 2 stalks left (else the side is invalid);
//   direction: the unit vector along the line with x >= 0; heading_rad = atan2(dir.y, dir.x), the
//     row's angle from the robot's x axis (positive: the row turns left of the robot's heading; the
//     robot's heading error relative to the row is -heading_rad);
//   signed offset c of a line: the distance of the robot origin to it along the left normal
//     n = (-dir.y, dir.x); c > 0: the line passes left of the robot;
//   centre line: both sides valid: c_centre = (c_left + c_right) / 2, heading = the mean of the two
//     (as the angle of dir_left + dir_right); one side: that line shifted by row_spacing_m / 2
//     towards the robot side; none: invalid;
//   lateral_offset_m = -c_centre: the robot's offset from the centre line, positive = left of it;
//   rms_m per side: RMS perpendicular residual of the stalks kept;
//   quality in [0, 1]: 0 when invalid, else (valid sides / 2) x min(1, kept stalks / good_stalks)
//     x 1 / (1 + (rms / rms_scale_m)^2), rms the larger side's.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "cornfusion/stalks/fill_dbscan.hpp"

namespace cornfusion::stalks {

struct RowFitParams {
  double row_spacing_m = 0.6;   ///< between the two rows; used when only one side is seen
  double outlier_m = 0.1;       ///< stalks farther than this from the first fit are dropped
  int good_stalks = 6;          ///< stalks (both sides together) for full quality
  double rms_scale_m = 0.03;    ///< residual RMS that halves the quality

  template <typename B>
  static void describe(B& p) {
    using P = RowFitParams;
    p.field("row_spacing_m", &P::row_spacing_m, "distance between the rows [m]").greater_than(0.0);
    p.field("outlier_m", &P::outlier_m, "stalks farther from the first line fit are dropped [m]").greater_than(0.0);
    p.field("good_stalks", &P::good_stalks, "stalks for full fit quality").min(1);
    p.field("rms_scale_m", &P::rms_scale_m, "residual RMS that halves the quality [m]").greater_than(0.0);
  }
};

/// @throws StalksError(kInvalidParameter) naming the field.
void validate(const RowFitParams& params);

struct RowLine {
  bool valid = false;
  Eigen::Vector2d point_m = Eigen::Vector2d::Constant(kNaN);  ///< centroid of the kept stalks
  Eigen::Vector2d direction = Eigen::Vector2d::Constant(kNaN);
  double offset_m = kNaN;  ///< signed offset c (file comment)
  double rms_m = kNaN;
  std::size_t num_stalks = 0, num_outliers = 0;
};

struct RowFit {
  RowLine left, right;
  bool valid = false;
  double lateral_offset_m = kNaN;  ///< robot left of the centre line: positive
  double heading_rad = kNaN;       ///< row direction from the robot's x axis
  double quality = 0.0;
};

/// Fits the rows to stalk positions (x, y in base_link; z ignored; non-finite positions ignored).
/// Empty input: invalid, quality 0. @throws StalksError(kInvalidParameter) as validate().
RowFit fit_rows(const std::vector<Eigen::Vector3d>& stalk_positions_base_m, const RowFitParams& params);

}  // namespace cornfusion::stalks
