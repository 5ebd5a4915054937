// Row lines from stalk positions (cornfusion/stalks/row_fit.hpp): offset and heading of a robot off
// the centre line, outliers, one side seen, too few stalks, quality.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "cornfusion/stalks/error.hpp"
#include "cornfusion/stalks/row_fit.hpp"

namespace st = cornfusion::stalks;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

constexpr double kDeg = M_PI / 180.0;

/// Stalks of two rows 0.6 m apart seen from a robot `offset` left of the centre line, its heading
/// `heading` right of the row (so the row is at +heading in base_link), plants 0.3 m apart with
/// `noise` across the row.
std::vector<Vector3d> rows_seen(double offset, double heading, double noise, unsigned seed, bool left = true, bool right = true) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  const Vector2d dir(std::cos(heading), std::sin(heading)), normal(-dir.y(), dir.x());
  std::vector<Vector3d> out;
  for (int side : {+1, -1}) {
    if ((side > 0 && !left) || (side < 0 && !right)) continue;
    const double c = side * 0.3 - offset;  // the row's signed offset along the left normal
    for (int k = 0; k < 7; ++k) {
      const Vector2d p = (0.3 + 0.3 * k) * dir + (c + n(rng)) * normal;
      out.emplace_back(p.x(), p.y(), 0.2);
    }
  }
  return out;
}

}  // namespace

class RowFitPose : public ::testing::TestWithParam<std::pair<double, double>> {};

TEST_P(RowFitPose, RecoversOffsetAndHeading) {
  const auto [offset, heading_deg] = GetParam();
  const st::RowFit f = st::fit_rows(rows_seen(offset, heading_deg * kDeg, 0.01, 51), {});
  ASSERT_TRUE(f.valid);
  ASSERT_TRUE(f.left.valid && f.right.valid);
  // 7 stalks a side, 1 cm noise: the offset to ~0.5 cm, the heading to ~0.5 deg; 3 sigma.
  EXPECT_NEAR(f.lateral_offset_m, offset, 0.012);
  EXPECT_NEAR(f.heading_rad / kDeg, heading_deg, 1.5);
  EXPECT_GT(f.quality, 0.5);
  EXPECT_LT(f.left.rms_m, 0.02);
}

INSTANTIATE_TEST_SUITE_P(Poses, RowFitPose,
                         ::testing::Values(std::make_pair(0.0, 0.0), std::make_pair(0.08, 5.0), std::make_pair(-0.1, -8.0),
                                           std::make_pair(0.05, 12.0)));

TEST(RowFit, OutlierStalkIsDropped) {
  std::vector<Vector3d> pts = rows_seen(0.05, 3.0 * kDeg, 0.005, 52);
  pts.emplace_back(1.0, 0.05, 0.2);  // a weed / a stalk of no row, left side, 20 cm off the left row
  const st::RowFit f = st::fit_rows(pts, {});
  EXPECT_EQ(f.left.num_outliers, 1u);
  EXPECT_EQ(f.left.num_stalks, 7u);
  EXPECT_NEAR(f.lateral_offset_m, 0.05, 0.01);
}

TEST(RowFit, OneSideUsesTheRowSpacing) {
  const st::RowFit f = st::fit_rows(rows_seen(-0.07, 4.0 * kDeg, 0.005, 53, false, true), {});
  ASSERT_TRUE(f.valid);
  EXPECT_FALSE(f.left.valid);
  EXPECT_TRUE(f.right.valid);
  EXPECT_NEAR(f.lateral_offset_m, -0.07, 0.01);
  EXPECT_NEAR(f.heading_rad / kDeg, 4.0, 1.0);
  const st::RowFit both = st::fit_rows(rows_seen(-0.07, 4.0 * kDeg, 0.005, 53), {});
  EXPECT_LT(f.quality, both.quality);  // one side: half the quality
}

TEST(RowFit, TooFewStalksIsInvalid) {
  EXPECT_FALSE(st::fit_rows({}, {}).valid);
  EXPECT_EQ(st::fit_rows({}, {}).quality, 0.0);
  const st::RowFit f = st::fit_rows({Vector3d(1.0, 0.3, 0.0), Vector3d(1.0, -0.3, 0.0), Vector3d(std::nan(""), 0.3, 0)}, {});
  EXPECT_FALSE(f.valid);
  EXPECT_EQ(f.left.num_stalks, 1u);
}

TEST(RowFit, NoiseLowersQuality) {
  const double clean = st::fit_rows(rows_seen(0.0, 0.0, 0.002, 54), {}).quality;
  const double noisy = st::fit_rows(rows_seen(0.0, 0.0, 0.03, 54), {}).quality;
  EXPECT_GT(clean, 0.95);
  EXPECT_LT(noisy, clean);
}

TEST(RowFit, InvalidParametersThrow) {
  st::RowFitParams p;
  p.row_spacing_m = 0.0;
  EXPECT_THROW(st::fit_rows({}, p), st::StalksError);
  p = {};
  p.good_stalks = 0;
  EXPECT_THROW(st::fit_rows({}, p), st::StalksError);
  p = {};
  p.rms_scale_m = std::nan("");
  EXPECT_THROW(st::fit_rows({}, p), st::StalksError);
}

namespace {

template <typename P>
struct RecordingBinder {
  struct Field {
    Field& min(double) { return *this; }
    Field& greater_than(double) { return *this; }
  };
  template <typename F>
  Field field(const char* name, F P::*, const char*) {
    keys.push_back(name);
    return {};
  }
  std::vector<std::string> keys;
};

}  // namespace

TEST(RowFit, ParamsDescribeEveryField) {
  RecordingBinder<st::RowFitParams> b;
  st::RowFitParams::describe(b);
  EXPECT_EQ(b.keys, (std::vector<std::string>{"row_spacing_m", "outlier_m", "good_stalks", "rms_scale_m"}));
}
