// Row line and odometry scoring against the truth (cornfusion/evaluation/row_scoring.hpp): the sign conventions
// agree with fit_rows() (row_fit.hpp) on stalks placed on the true rows, errors and tallies, the odometry drift
// after aligning odom to the field.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "cornfusion/evaluation/row_scoring.hpp"
#include "cornfusion/stalks/row_fit.hpp"

namespace ev = cornfusion::evaluation;

namespace {

constexpr double kDeg = M_PI / 180.0;

/// Field point -> base_link of a robot at `r` (planar).
Eigen::Vector3d to_base(const ev::Pose2& r, double x, double y) {
  const double c = std::cos(r.yaw), s = std::sin(r.yaw), dx = x - r.x, dy = y - r.y;
  return Eigen::Vector3d(c * dx + s * dy, -s * dx + c * dy, 0.0);
}

}  // namespace

TEST(RowScoring, FitRowsOnTheTrueRowsScoresZeroError) {
  // Rows at field y = +-0.3 (centre line y = 0), a plant every 0.4 m; robots left / right of the centre line and
  // turned either way. fit_rows() of the exact stalks in base_link must give the truth this scorer computes:
  // a sign error in either convention (offset left positive, heading = the row seen from the robot) fails.
  for (const ev::Pose2 robot : {ev::Pose2{1.3, 0.05, 3.0 * kDeg}, ev::Pose2{-0.4, -0.08, -7.0 * kDeg},
                                ev::Pose2{2.0, 0.0, 0.0}, ev::Pose2{0.7, 0.1, -2.0 * kDeg}}) {
    std::vector<Eigen::Vector3d> stalks;
    for (int k = -3; k < 8; ++k) {
      for (double y : {0.3, -0.3}) {
        const Eigen::Vector3d p = to_base(robot, 0.4 * k, y);
        if (p.x() > -1.0 && p.x() < 3.0) stalks.push_back(p);
      }
    }
    const cornfusion::stalks::RowFit fit = cornfusion::stalks::fit_rows(stalks, {});
    ASSERT_TRUE(fit.valid);
    const ev::RowFrameScore s =
        ev::score_rows(ev::RowEstimate{fit.valid, fit.lateral_offset_m, fit.heading_rad, fit.quality}, robot, 0.0);
    EXPECT_TRUE(s.valid);
    EXPECT_NEAR(s.true_lateral_offset_m, robot.y, 1e-12);
    EXPECT_NEAR(s.true_heading_rad, -robot.yaw, 1e-12);
    EXPECT_NEAR(s.lateral_error_m, 0.0, 1e-9) << "robot y " << robot.y << " yaw " << robot.yaw;
    EXPECT_NEAR(s.heading_error_rad, 0.0, 1e-9) << "robot y " << robot.y << " yaw " << robot.yaw;
    EXPECT_GT(s.quality, 0.99);  // exact stalks: rms 0
  }
}

TEST(RowScoring, ErrorsAreEstimateMinusTruthAndTheHeadingWraps) {
  const ev::Pose2 robot{0.0, 0.02, 179.0 * kDeg};  // facing back along the row: the row is at -179 deg, i.e. +181
  const ev::RowFrameScore s = ev::score_rows(ev::RowEstimate{true, -0.01, 178.0 * kDeg, 0.5}, robot, -0.01);
  EXPECT_NEAR(s.true_lateral_offset_m, 0.03, 1e-12);
  EXPECT_NEAR(s.lateral_error_m, -0.04, 1e-12);
  EXPECT_NEAR(s.heading_error_rad, -3.0 * kDeg, 1e-12);  // 178 - (-179) = 357 deg = -3 deg
  const ev::RowFrameScore bad = ev::score_rows(ev::RowEstimate{false, std::nan(""), std::nan(""), 0.0}, robot, 0.0);
  EXPECT_FALSE(bad.valid);
  EXPECT_EQ(bad.lateral_error_m, 0.0);
  EXPECT_DOUBLE_EQ(ev::wrap_angle(M_PI), M_PI);
  EXPECT_DOUBLE_EQ(ev::wrap_angle(-M_PI), M_PI);
  EXPECT_NEAR(ev::wrap_angle(5.0 * M_PI / 2.0), M_PI / 2.0, 1e-12);
}

TEST(RowScoring, TallyAveragesTheValidFramesAndCountsQualityOverAll) {
  ev::RowTally t;
  const std::vector<double> lateral{0.01, -0.03, 0.02};
  const std::vector<double> heading{1.0 * kDeg, -2.0 * kDeg, 0.5 * kDeg};
  for (std::size_t k = 0; k < lateral.size(); ++k) {
    ev::RowFrameScore s;
    s.valid = true;
    s.lateral_error_m = lateral[k];
    s.heading_error_rad = heading[k];
    s.quality = 0.6;
    t.add(s, k < 2 ? 1 : 2);
  }
  t.add(ev::RowFrameScore{}, 2);  // invalid: quality 0, no error
  double sa = 0, sq = 0, ha = 0;
  for (std::size_t k = 0; k < lateral.size(); ++k) {
    sa += std::abs(lateral[k]);
    sq += lateral[k] * lateral[k];
    ha += std::abs(heading[k]);
  }
  EXPECT_EQ(t.all().frames, 4u);
  EXPECT_EQ(t.all().valid, 3u);
  EXPECT_NEAR(t.all().mean_abs_lateral_m(), sa / 3.0, 1e-15);
  EXPECT_NEAR(t.all().rms_lateral_m(), std::sqrt(sq / 3.0), 1e-15);
  EXPECT_NEAR(t.all().max_abs_lateral_m, 0.03, 1e-15);
  EXPECT_NEAR(t.all().mean_abs_heading_rad(), ha / 3.0, 1e-15);
  EXPECT_NEAR(t.all().max_abs_heading_rad, 2.0 * kDeg, 1e-15);
  EXPECT_NEAR(t.all().mean_quality(), 3.0 * 0.6 / 4.0, 1e-15);
  ASSERT_EQ(t.groups().size(), 2u);
  EXPECT_EQ(t.groups().at(2).valid, 1u);
  EXPECT_NEAR(t.groups().at(2).mean_quality(), 0.3, 1e-15);
  EXPECT_TRUE(std::isnan(ev::RowTally::Cell{}.mean_abs_lateral_m()));
}

TEST(OdometryScoring, AnOdomFrameOfAnyOriginHasNoDriftAndADriftIsMeasuredInTheField) {
  // The odom frame is the field moved by (0.7, -0.2) and turned by 30 deg: an exact odometry has no error after the
  // alignment at the first frame. Then a drift of 5 cm along the row and 1 deg of yaw (applied in the field) is
  // measured as such, whatever odom's orientation.
  const ev::Pose2 T_odom_field{0.7, -0.2, 30.0 * kDeg};
  auto in_odom = [&](const ev::Pose2& p) {
    const double c = std::cos(T_odom_field.yaw), s = std::sin(T_odom_field.yaw);
    return ev::Pose2{T_odom_field.x + c * p.x - s * p.y, T_odom_field.y + s * p.x + c * p.y,
                     ev::wrap_angle(T_odom_field.yaw + p.yaw)};
  };
  ev::OdometryTally t;
  for (int k = 0; k < 10; ++k) {
    const ev::Pose2 truth{-0.65 + 0.04 * k, 0.01 * std::sin(k), 0.5 * kDeg * k};
    const ev::OdometryTally::Error e = t.add(in_odom(truth), truth, 1);
    EXPECT_NEAR(e.distance_m, 0.0, 1e-12);
    EXPECT_NEAR(e.yaw_rad, 0.0, 1e-12);
  }
  const ev::Pose2 truth{0.2, 0.03, 2.0 * kDeg};
  const ev::Pose2 drifted{truth.x + 0.05, truth.y, truth.yaw + 1.0 * kDeg};
  const ev::OdometryTally::Error e = t.add(in_odom(drifted), truth, 2);
  EXPECT_NEAR(e.along_m, 0.05, 1e-12);
  EXPECT_NEAR(e.across_m, 0.0, 1e-12);
  EXPECT_NEAR(e.distance_m, 0.05, 1e-12);
  EXPECT_NEAR(e.yaw_rad, 1.0 * kDeg, 1e-12);
  EXPECT_EQ(t.all().frames, 11u);
  EXPECT_NEAR(t.all().max_distance_m, 0.05, 1e-12);
  EXPECT_NEAR(t.groups().at(2).last.along_m, 0.05, 1e-12);
  EXPECT_NEAR(t.groups().at(1).max_distance_m, 0.0, 1e-12);
  EXPECT_NEAR(t.all().mean_distance_m(), 0.05 / 11.0, 1e-12);
}
