// Ranging errors against truth (cornfusion/evaluation/ranging_error.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "cornfusion/evaluation/ranging_error.hpp"

namespace {

using cornfusion::evaluation::match_ranging;
using cornfusion::evaluation::RangedDistances;
using cornfusion::evaluation::RangingTally;
using cornfusion::evaluation::count_unranged;
using cornfusion::evaluation::CommonSetErrors;
using cornfusion::evaluation::ObjectFrameErrors;
using cornfusion::evaluation::common_set_errors;
using cornfusion::evaluation::kBottom;
using cornfusion::evaluation::kLeft;
using cornfusion::evaluation::kRight;
using cornfusion::evaluation::kTop;

RangedDistances object(uint32_t id, double mean, double hull_offset = 0.0) {
  RangedDistances d;
  d.id = id;
  d.object_class = 1;
  d.mean_m = mean;
  d.left_m = mean + hull_offset;
  d.right_m = mean - hull_offset;
  d.top_m = mean;
  d.bottom_m = mean;
  return d;
}

TEST(RangingError, MatchesByTheOracleIdAndMeasuresErrors) {
  const std::vector<RangedDistances> truth{object(7, 0.80), object(9, 0.25)};
  // Output ids: truth id x 256 + piece; 7*256+1 and 9*256; 5*256 has no truth object.
  std::vector<RangedDistances> measured{object(7 * 256 + 1, 0.83, 0.02), object(9 * 256, 0.24), object(5 * 256, 1.0)};
  std::size_t unmatched = 0;
  const auto m = match_ranging(measured, truth, &unmatched);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(unmatched, 1u);
  EXPECT_EQ(m[0].truth_id, 7u);
  EXPECT_NEAR(m[0].error_mean_m, 0.03, 1e-12);
  EXPECT_NEAR(m[0].error_hull_max_m, 0.05, 1e-12);  // left: 0.85 vs 0.80
  EXPECT_NEAR(m[0].true_feature_m[kLeft], 0.80, 1e-12);
  EXPECT_NEAR(m[0].error_feature_m[kLeft], 0.05, 1e-12);
  EXPECT_NEAR(m[0].error_feature_m[kRight], 0.03 - 0.02, 1e-12);
  EXPECT_NEAR(m[0].error_feature_m[kTop], 0.03, 1e-12);
  EXPECT_NEAR(m[1].error_mean_m, -0.01, 1e-12);
  EXPECT_EQ(count_unranged(m, truth), 0u);
  measured[0].mean_m = std::numeric_limits<double>::quiet_NaN();  // non-finite: skipped, counted
  const auto m2 = match_ranging(measured, truth, &unmatched);
  EXPECT_EQ(m2.size(), 1u);
  EXPECT_EQ(unmatched, 2u);
  // Truth 7 now has no ranged output; a truth object without a finite mean is not counted.
  EXPECT_EQ(count_unranged(m2, truth), 1u);
  std::vector<RangedDistances> truth3 = truth;
  truth3.push_back(object(11, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_EQ(count_unranged(m2, truth3), 1u);
  EXPECT_EQ(count_unranged({}, truth), 2u);
}

TEST(RangingError, TallySplitsAtThirtyCentimetresAndGroups) {
  const std::vector<RangedDistances> truth{object(7, 0.80), object(9, 0.25)};
  const auto m = match_ranging({object(7 * 256, 0.83, 0.02), object(9 * 256, 0.24)}, truth);
  RangingTally t;
  t.add(m, 3);
  EXPECT_EQ(t.all().n, 2u);
  EXPECT_NEAR(t.below().mean_abs_error_m(), 0.01, 1e-12);
  EXPECT_NEAR(t.beyond().mean_abs_error_m(), 0.03, 1e-12);
  EXPECT_NEAR(t.beyond().hull_max_m, 0.05, 1e-12);
  EXPECT_NEAR(t.all().mean_abs_error_m(), 0.02, 1e-12);
  ASSERT_EQ(t.groups().count(3), 1u);
  EXPECT_NEAR(t.groups().at(3).true_mean_sum_m, 1.05, 1e-12);
  EXPECT_NEAR(t.groups().at(3).measured_mean_sum_m, 1.07, 1e-12);
  // Hull features: left 0.85 (truth 0.80) and 0.24 (0.25); bottom 0.83 and 0.24.
  EXPECT_NEAR(t.groups().at(3).true_feature_sum_m[kLeft], 1.05, 1e-12);
  EXPECT_NEAR(t.groups().at(3).measured_feature_sum_m[kLeft], 1.09, 1e-12);
  EXPECT_NEAR(t.groups().at(3).abs_feature_sum_m[kLeft], 0.06, 1e-12);
  EXPECT_NEAR(t.groups().at(3).abs_feature_sum_m[kBottom], 0.04, 1e-12);
  EXPECT_TRUE(std::isnan(RangingTally().all().mean_abs_error_m()));
}

TEST(RangingError, CommonSetComparesTheSeriesOnTheSameObjectFrames) {
  // Series A ranges truth 7 and 9 in frame 1 and truth 7 in frame 2 (two fragments of it); series B only truth 7 of
  // frame 1; truth 5 is below 30 cm. On the common set (frame 1, truth 7) A's error 0.01 and B's 0.04; A's own mean
  // over everything (0.01 + 0.10 + 0.02) / 3 would hide that B is worse there.
  const std::vector<RangedDistances> truth{object(7, 0.80), object(9, 1.20), object(5, 0.25)};
  ObjectFrameErrors a, b;
  a.add(1, match_ranging({object(7 * 256, 0.81), object(9 * 256, 1.30), object(5 * 256, 0.75)}, truth));
  a.add(2, match_ranging({object(7 * 256, 0.79), object(7 * 256 + 1, 0.83)}, truth));
  b.add(1, match_ranging({object(7 * 256, 0.84), object(5 * 256, 0.75)}, truth));
  ASSERT_EQ(a.entries().size(), 4u);
  EXPECT_EQ(a.entries().at({2, 7}).n, 2u);
  EXPECT_NEAR(a.entries().at({2, 7}).abs_error_sum_m, 0.04, 1e-12);
  const CommonSetErrors c = common_set_errors({&a, &b});
  EXPECT_EQ(c.object_frames, 1u);
  ASSERT_EQ(c.mean_abs_error_m.size(), 2u);
  EXPECT_NEAR(c.mean_abs_error_m[0], 0.01, 1e-12);
  EXPECT_NEAR(c.mean_abs_error_m[1], 0.04, 1e-12);
  // A series with nothing in common: no object-frames, NaN errors; one series alone: all of its own beyond 30 cm.
  const ObjectFrameErrors empty;
  const CommonSetErrors none = common_set_errors({&a, &empty});
  EXPECT_EQ(none.object_frames, 0u);
  EXPECT_TRUE(std::isnan(none.mean_abs_error_m[0]));
  const CommonSetErrors alone = common_set_errors({&a});
  EXPECT_EQ(alone.object_frames, 3u);
  EXPECT_NEAR(alone.mean_abs_error_m[0], (0.01 + 0.10 + 0.02) / 3.0, 1e-12);
}

}  // namespace
