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

}  // namespace
