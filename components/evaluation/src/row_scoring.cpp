// Row line and odometry scoring; the rules are in row_scoring.hpp.
#include "cornfusion/evaluation/row_scoring.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cornfusion::evaluation {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// a ∘ b of two planar rigid transforms.
Pose2 compose(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  return Pose2{a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, wrap_angle(a.yaw + b.yaw)};
}

Pose2 inverse(const Pose2& a) {
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  return Pose2{-(c * a.x + s * a.y), -(-s * a.x + c * a.y), wrap_angle(-a.yaw)};
}

double mean_or_nan(double sum, std::size_t n) { return n == 0 ? kNaN : sum / static_cast<double>(n); }

}  // namespace

double wrap_angle(double a) {
  const double two_pi = 2.0 * M_PI;
  a = std::fmod(a, two_pi);
  if (a > M_PI) a -= two_pi;
  if (a <= -M_PI) a += two_pi;
  return a;
}

RowFrameScore score_rows(const RowEstimate& e, const Pose2& robot, double centre_y_m) {
  RowFrameScore s;
  s.true_lateral_offset_m = robot.y - centre_y_m;
  s.true_heading_rad = wrap_angle(-robot.yaw);
  s.valid = e.valid && std::isfinite(e.lateral_offset_m) && std::isfinite(e.heading_rad);
  s.quality = s.valid && std::isfinite(e.quality) ? e.quality : 0.0;
  if (s.valid) {
    s.lateral_error_m = e.lateral_offset_m - s.true_lateral_offset_m;
    s.heading_error_rad = wrap_angle(e.heading_rad - s.true_heading_rad);
  }
  return s;
}

double RowTally::Cell::mean_abs_lateral_m() const { return mean_or_nan(sum_abs_lateral_m, valid); }
double RowTally::Cell::rms_lateral_m() const { return std::sqrt(mean_or_nan(sum_sq_lateral_m2, valid)); }
double RowTally::Cell::mean_abs_heading_rad() const { return mean_or_nan(sum_abs_heading_rad, valid); }
double RowTally::Cell::rms_heading_rad() const { return std::sqrt(mean_or_nan(sum_sq_heading_rad2, valid)); }
double RowTally::Cell::mean_quality() const { return mean_or_nan(sum_quality, frames); }

void RowTally::add(const RowFrameScore& s, int group) {
  for (Cell* c : {&all_, &groups_[group]}) {
    ++c->frames;
    c->sum_quality += s.quality;
    if (!s.valid) continue;
    ++c->valid;
    const double l = std::abs(s.lateral_error_m), h = std::abs(s.heading_error_rad);
    c->sum_abs_lateral_m += l;
    c->sum_sq_lateral_m2 += l * l;
    c->max_abs_lateral_m = std::max(c->max_abs_lateral_m, l);
    c->sum_abs_heading_rad += h;
    c->sum_sq_heading_rad2 += h * h;
    c->max_abs_heading_rad = std::max(c->max_abs_heading_rad, h);
  }
}

double OdometryTally::Cell::mean_distance_m() const { return mean_or_nan(sum_distance_m, frames); }

OdometryTally::Error OdometryTally::add(const Pose2& odom_pose, const Pose2& true_pose, int group) {
  if (!aligned_) {
    T_field_odom_ = compose(true_pose, inverse(odom_pose));
    aligned_ = true;
  }
  const Pose2 p = compose(T_field_odom_, odom_pose);
  Error e;
  e.along_m = p.x - true_pose.x;
  e.across_m = p.y - true_pose.y;
  e.distance_m = std::hypot(e.along_m, e.across_m);
  e.yaw_rad = wrap_angle(p.yaw - true_pose.yaw);
  for (Cell* c : {&all_, &groups_[group]}) {
    ++c->frames;
    c->sum_distance_m += e.distance_m;
    c->max_distance_m = std::max(c->max_distance_m, e.distance_m);
    c->max_abs_yaw_rad = std::max(c->max_abs_yaw_rad, std::abs(e.yaw_rad));
    c->last = e;
  }
  return e;
}

}  // namespace cornfusion::evaluation
