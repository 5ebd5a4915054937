// Row lines and the tracker's odometry against the simulator's truth (issue 7 item 3; docs/algorithms/evaluation.md,
// "Row lines and odometry").
//
// Row lines (RowLines of StalkTracking, row_fit.hpp) against the field model's rows: straight lines along the
// field's x axis, the robot's inter-row centred on y = centre_y_m (sim field.hpp: rows at y = ±(k − ½)·spacing).
// With the robot's true pose (x, y, yaw) of base_link in the field frame:
//   true lateral offset = y − centre_y_m (the robot's offset from the centre line, left positive: RowLines'
//                         lateral_offset_m);
//   true heading        = −yaw (the row's direction seen from base_link: RowLines' heading_rad);
//   errors              = estimate − truth (heading wrapped to (−π, π]); only frames whose RowLines is valid.
// Odometry drift (StalkTracks.base_pose, base_link in odom) against the true pose: odom is mapped into the field
// by the rigid 2D transform that makes the first scored frame's pose the true one (T_field_odom = T_truth(t0) ·
// T_odom(t0)⁻¹); the error of a later frame is that mapped pose minus the true pose: along x (along the row),
// across (y), horizontal distance, yaw (wrapped).
#pragma once

#include <cstddef>
#include <map>

namespace cornfusion::evaluation {

/// A pose in the horizontal plane: position [m], yaw about the up axis [rad] (counter-clockwise).
struct Pose2 {
  double x = 0.0, y = 0.0, yaw = 0.0;
};

/// The angle wrapped to (−π, π].
double wrap_angle(double a);

/// What the row fit said in one frame (the RowLines fields scored).
struct RowEstimate {
  bool valid = false;
  double lateral_offset_m = 0.0;
  double heading_rad = 0.0;
  double quality = 0.0;
};

struct RowFrameScore {
  bool valid = false;
  double true_lateral_offset_m = 0.0, true_heading_rad = 0.0;
  double lateral_error_m = 0.0, heading_error_rad = 0.0;  ///< estimate − truth (0 when not valid)
  double quality = 0.0;
};

/// Scores one frame by the file comment's rule.
RowFrameScore score_rows(const RowEstimate& estimate, const Pose2& robot_in_field, double centre_y_m);

/// Running row line figures, over frames and per group (field site).
class RowTally {
 public:
  struct Cell {
    std::size_t frames = 0, valid = 0;
    double sum_abs_lateral_m = 0.0, sum_sq_lateral_m2 = 0.0, max_abs_lateral_m = 0.0;
    double sum_abs_heading_rad = 0.0, sum_sq_heading_rad2 = 0.0, max_abs_heading_rad = 0.0;
    double sum_quality = 0.0;  ///< over all frames (an invalid frame's quality is 0)
    double mean_abs_lateral_m() const;   ///< NaN without a valid frame
    double rms_lateral_m() const;
    double mean_abs_heading_rad() const;
    double rms_heading_rad() const;
    double mean_quality() const;         ///< NaN without frames
  };
  void add(const RowFrameScore& s, int group = 0);
  const Cell& all() const { return all_; }
  const std::map<int, Cell>& groups() const { return groups_; }

 private:
  Cell all_;
  std::map<int, Cell> groups_;
};

/// Odometry drift over frames (file comment), per group (field site).
class OdometryTally {
 public:
  struct Error {
    double along_m = 0.0, across_m = 0.0, distance_m = 0.0, yaw_rad = 0.0;
  };
  struct Cell {
    std::size_t frames = 0;
    double max_distance_m = 0.0, max_abs_yaw_rad = 0.0, sum_distance_m = 0.0;
    Error last;  ///< the group's last frame
    double mean_distance_m() const;  ///< NaN without frames
  };
  /// One frame: the tracker's pose of base_link in odom and the true pose in the field. Returns its error.
  Error add(const Pose2& odom_pose, const Pose2& true_pose, int group = 0);
  const Cell& all() const { return all_; }
  const std::map<int, Cell>& groups() const { return groups_; }

 private:
  bool aligned_ = false;
  Pose2 T_field_odom_;
  Cell all_;
  std::map<int, Cell> groups_;
};

}  // namespace cornfusion::evaluation
