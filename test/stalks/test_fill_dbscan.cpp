// FILL-DBSCAN (cornfusion/stalks/fill_dbscan.hpp): a stalk split by a leaf becomes one stalk, tilted
// or not; neighbouring plants stay apart; a tilted robot (up vector rotated) gives the same stalks;
// the centre and diameter definitions; bad input. Synthetic stalks: synthetic_stalks.hpp (seeded).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "cornfusion/stalks/dbscan.hpp"
#include "cornfusion/stalks/error.hpp"
#include "cornfusion/stalks/fill_dbscan.hpp"
#include "synthetic_stalks.hpp"

namespace st = cornfusion::stalks;
namespace sy = cornfusion::stalks::testing;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

constexpr double kDeg = M_PI / 180.0;
const Vector3d kViewer(0.0, 0.0, 0.4);  // the sensor, in front of the stalks (which stand at x >= 0.8)

/// Depth-camera density (the paper's parameters apply): 3000 points on 0.5 m of a 2.5 cm stalk's
/// visible half, about 4 mm apart, 1 mm noise.
constexpr std::size_t kDensePoints = 3000;
constexpr double kNoise = 0.001;

struct Frame {
  std::vector<Vector3d> points;
  std::vector<std::uint32_t> mask_ids;
  std::vector<int> plant;  ///< truth per point
};

void add_stalk(Frame& f, const sy::StalkSpec& spec, int plant, std::uint32_t mask, std::mt19937& rng,
               std::size_t n = kDensePoints) {
  for (const Vector3d& p : sy::sample_stalk(spec, kViewer, n, kNoise, rng)) {
    f.points.push_back(p);
    f.mask_ids.push_back(mask);
    f.plant.push_back(plant);
  }
}

/// Distance in the ground plane (up = z) between a stalk's centre and the true axis at its height.
double horizontal_error_m(const st::Stalk& s, const sy::StalkSpec& spec) {
  const Vector3d a = sy::axis_at(spec, s.centre_m.z());
  return (s.centre_m.head<2>() - a.head<2>()).norm();
}

/// The stalk centre of points seen from one side lies off the axis, towards the viewer, by the
/// centroid of a half circle, 2 r / pi; allow that plus noise.
double centre_tolerance_m(const sy::StalkSpec& spec) { return 2.0 * (0.5 * spec.diameter_m) / M_PI + 0.004; }

}  // namespace

TEST(FillDbscan, EmptyInputGivesNoStalks) {
  const st::FillDbscanResult r = st::fill_dbscan({}, {}, Vector3d::UnitZ(), {});
  EXPECT_TRUE(r.stalks.empty());
  EXPECT_TRUE(r.stalk_of_point.empty());
  EXPECT_EQ(r.num_segments, 0u);
}

class SplitTiltedStalk : public ::testing::TestWithParam<double> {};

TEST_P(SplitTiltedStalk, SegmentsMergeIntoOneStalk) {
  std::mt19937 rng(21);
  sy::StalkSpec spec;
  spec.base_m = Vector2d(1.0, 0.3);
  spec.tilt_rad = 8.0 * kDeg;
  spec.tilt_azimuth_rad = GetParam() * kDeg;
  spec.hidden_z_m = {{0.20, 0.26}};  // a leaf 6 cm wide in front of the stalk
  Frame f;
  add_stalk(f, spec, 0, 1, rng);
  // The problem: 3D DBSCAN alone sees two stalks.
  EXPECT_EQ(st::dbscan(f.points, st::DbscanParams{}).num_clusters, 2);
  const st::FillDbscanResult r = st::fill_dbscan(f.points, f.mask_ids, Vector3d::UnitZ(), {});
  ASSERT_EQ(r.stalks.size(), 1u);
  const st::Stalk& s = r.stalks[0];
  EXPECT_EQ(s.num_segments, 2u);
  EXPECT_EQ(s.mask_ids, (std::vector<std::uint32_t>{1}));
  EXPECT_GE(s.num_points(), f.points.size() * 98 / 100);
  EXPECT_LT(horizontal_error_m(s, spec), centre_tolerance_m(spec));
}

INSTANTIATE_TEST_SUITE_P(LeanDirections, SplitTiltedStalk, ::testing::Values(0.0, 90.0, 180.0, 270.0, 45.0));

TEST(FillDbscan, SegmentsFromSeparateMasksMerge) {
  // YOLO sees the two parts of an occluded stalk as two masks: one stalk, both mask ids.
  std::mt19937 rng(22);
  sy::StalkSpec lower, upper;
  lower.base_m = upper.base_m = Vector2d(1.2, -0.3);
  lower.tilt_rad = upper.tilt_rad = 5.0 * kDeg;
  lower.z_max_m = 0.2;
  upper.z_min_m = 0.27;
  Frame f;
  add_stalk(f, lower, 0, 7, rng, 1200);
  add_stalk(f, upper, 0, 3, rng, 1400);
  const st::FillDbscanResult r = st::fill_dbscan(f.points, f.mask_ids, Vector3d::UnitZ(), {});
  ASSERT_EQ(r.stalks.size(), 1u);
  EXPECT_EQ(r.stalks[0].mask_ids, (std::vector<std::uint32_t>{3, 7}));
  EXPECT_EQ(r.stalks[0].num_segments, 2u);
}

// The baseline (dbscan_3d_stalks): plain 3D DBSCAN of all the frame's stalk points. The two masks of the occluded
// stalk above stay two stalks, each with its mask, its own points and their centroid; a NaN point is counted.
TEST(Dbscan3dStalks, TheBaselineKeepsTheOccludedStalkInPieces) {
  std::mt19937 rng(22);
  sy::StalkSpec lower, upper;
  lower.base_m = upper.base_m = Vector2d(1.2, -0.3);
  lower.tilt_rad = upper.tilt_rad = 5.0 * kDeg;
  lower.z_max_m = 0.2;
  upper.z_min_m = 0.27;
  Frame f;
  add_stalk(f, lower, 0, 7, rng, 1200);
  add_stalk(f, upper, 0, 3, rng, 1400);
  f.points.emplace_back(std::nan(""), 0.0, 0.0);
  f.mask_ids.push_back(7);
  const st::FillDbscanResult r = st::dbscan_3d_stalks(f.points, f.mask_ids, Vector3d::UnitZ(), {});
  EXPECT_EQ(r.num_non_finite, 1u);
  ASSERT_EQ(r.stalks.size(), 2u);
  EXPECT_EQ(r.num_segments, 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const st::Stalk& s = r.stalks[k];
    ASSERT_EQ(s.mask_ids.size(), 1u);
    EXPECT_EQ(s.num_segments, 1u);
    Vector3d mean = Vector3d::Zero();
    for (std::size_t i : s.point_indices) {
      EXPECT_EQ(f.mask_ids[i], s.mask_ids[0]);  // no point of the other piece
      EXPECT_EQ(r.stalk_of_point[i], static_cast<int>(k));
      mean += f.points[i];
    }
    mean /= static_cast<double>(s.num_points());
    EXPECT_LT((s.centre_m - mean).norm(), 1e-12);
    EXPECT_GE(s.num_points(), (s.mask_ids[0] == 7 ? 1200u : 1400u) * 98 / 100);
  }
  EXPECT_NE(r.stalks[0].mask_ids, r.stalks[1].mask_ids);
  // The same points through FILL-DBSCAN: one stalk (SegmentsFromSeparateMasksMerge).
  EXPECT_EQ(st::fill_dbscan(f.points, f.mask_ids, Vector3d::UnitZ(), {}).stalks.size(), 1u);
  EXPECT_THROW(st::dbscan_3d_stalks(f.points, {1, 2}, Vector3d::UnitZ(), {}), st::StalksError);
}

class NeighbouringPlants : public ::testing::TestWithParam<double> {};

TEST_P(NeighbouringPlants, StayTwoStalks) {
  // Two plants `spacing` apart along the row, leaning 6 deg towards each other, both split by leaves.
  const double spacing = GetParam();
  std::mt19937 rng(23);
  sy::StalkSpec a, b;
  a.base_m = Vector2d(1.0, 0.3);
  b.base_m = Vector2d(1.0 + spacing, 0.3);
  a.tilt_rad = b.tilt_rad = 6.0 * kDeg;
  a.tilt_azimuth_rad = 0.0;
  b.tilt_azimuth_rad = M_PI;
  a.hidden_z_m = {{0.15, 0.22}};
  b.hidden_z_m = {{0.30, 0.36}};
  Frame f;
  add_stalk(f, a, 0, 1, rng);
  add_stalk(f, b, 1, 2, rng);
  const st::FillDbscanResult r = st::fill_dbscan(f.points, f.mask_ids, Vector3d::UnitZ(), {});
  ASSERT_EQ(r.stalks.size(), 2u);
  for (const st::Stalk& s : r.stalks) {
    std::set<int> plants;
    for (std::size_t i : s.point_indices) plants.insert(f.plant[i]);
    EXPECT_EQ(plants.size(), 1u) << "a stalk holds points of both plants";
    EXPECT_EQ(s.num_segments, 2u);
    const sy::StalkSpec& spec = *plants.begin() == 0 ? a : b;
    EXPECT_LT(horizontal_error_m(s, spec), centre_tolerance_m(spec));
  }
}

INSTANTIATE_TEST_SUITE_P(Spacings, NeighbouringPlants, ::testing::Values(0.20, 0.30, 0.40));

TEST(FillDbscan, TiltedRobotGivesTheSameStalks) {
  // A field in the robot frame of a level robot, and the same points seen by a robot rolled 12 deg,
  // pitched -8 deg and turned 30 deg: the points rotate by R, gravity's up becomes R z.
  std::mt19937 rng(24);
  Frame f;
  std::vector<sy::StalkSpec> specs;
  for (int k = 0; k < 4; ++k) {
    sy::StalkSpec s;
    s.base_m = Vector2d(0.9 + 0.38 * k, k % 2 == 0 ? 0.3 : -0.3);
    s.tilt_rad = (2.0 + 2.0 * k) * kDeg;
    s.tilt_azimuth_rad = 1.3 * k;
    s.hidden_z_m = {{0.18 + 0.03 * k, 0.24 + 0.03 * k}};
    specs.push_back(s);
    add_stalk(f, s, k, static_cast<std::uint32_t>(k), rng);
  }
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(30.0 * kDeg, Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(-8.0 * kDeg, Vector3d::UnitY()) *
                             Eigen::AngleAxisd(12.0 * kDeg, Vector3d::UnitX()))
                                .toRotationMatrix();
  std::vector<Vector3d> rotated;
  for (const Vector3d& p : f.points) rotated.push_back(R * p);
  const st::FillDbscanResult level = st::fill_dbscan(f.points, f.mask_ids, Vector3d::UnitZ(), {});
  const st::FillDbscanResult tilted = st::fill_dbscan(rotated, f.mask_ids, R * Vector3d::UnitZ(), {});
  ASSERT_EQ(level.stalks.size(), specs.size());
  ASSERT_EQ(tilted.stalks.size(), level.stalks.size());
  for (std::size_t k = 0; k < level.stalks.size(); ++k) {
    const st::Stalk &a = level.stalks[k], &b = tilted.stalks[k];
    EXPECT_EQ(a.point_indices, b.point_indices) << "stalk " << k;
    EXPECT_LT((R * a.centre_m - b.centre_m).norm(), 1e-9) << "stalk " << k;
    EXPECT_NEAR(a.diameter_m, b.diameter_m, 1e-9);
    EXPECT_NEAR(a.height_min_m, b.height_min_m, 1e-9);
    EXPECT_LT(horizontal_error_m(a, specs[static_cast<std::size_t>(f.plant[a.point_indices[0]])]),
              centre_tolerance_m(specs[0]));
  }
}

TEST(FillDbscan, CentreIsTheCentroidOfTheStalkPoints) {
  // A dense patch, the definition checked against the points themselves, with up = y.
  std::mt19937 rng(25);
  std::uniform_real_distribution<double> u(0.0, 0.02), h(0.0, 0.3);
  std::vector<Vector3d> pts;
  for (int k = 0; k < 2000; ++k) pts.emplace_back(0.5 + u(rng), h(rng), -0.2 + u(rng));
  const st::FillDbscanResult r = st::fill_dbscan(pts, {}, Vector3d::UnitY(), {});
  ASSERT_EQ(r.stalks.size(), 1u);
  const st::Stalk& s = r.stalks[0];
  ASSERT_EQ(s.num_points(), pts.size());
  Vector3d mean = Vector3d::Zero();
  double lo = 1e9, hi = -1e9;
  for (const Vector3d& p : pts) {
    mean += p;
    lo = std::min(lo, p.y());
    hi = std::max(hi, p.y());
  }
  mean /= static_cast<double>(pts.size());
  EXPECT_LT((s.centre_m - mean).norm(), 1e-12);
  // centre_plane_m: the coordinates along e1 = x (up = y: x is perpendicular) and e2 = up x e1.
  EXPECT_NEAR(s.centre_plane_m.x(), mean.dot(r.basis.e1), 1e-12);
  EXPECT_NEAR(s.centre_plane_m.y(), mean.dot(r.basis.e2), 1e-12);
  EXPECT_DOUBLE_EQ(s.height_min_m, lo);
  EXPECT_DOUBLE_EQ(s.height_max_m, hi);
}

TEST(FillDbscan, DiameterOfAOneSidedStalk) {
  for (double diameter : {0.015, 0.025, 0.035}) {
    std::mt19937 rng(26);
    sy::StalkSpec spec;
    spec.base_m = Vector2d(1.0, 0.0);
    spec.diameter_m = diameter;
    spec.tilt_rad = 4.0 * kDeg;
    Frame f;
    add_stalk(f, spec, 0, 0, rng, 4000);
    const st::FillDbscanResult r = st::fill_dbscan(f.points, f.mask_ids, Vector3d::UnitZ(), {});
    ASSERT_EQ(r.stalks.size(), 1u);
    // Noise widens the extent by ~2-3 sigma; the 2 cm slabs of a 4 deg lean add 1.4 mm.
    EXPECT_NEAR(r.stalks[0].diameter_m, diameter, 0.004) << diameter;
  }
}

TEST(FillDbscan, IsolatedPointsAreSegmentNoise) {
  std::mt19937 rng(27);
  sy::StalkSpec spec;
  spec.base_m = Vector2d(1.0, 0.1);
  Frame f;
  add_stalk(f, spec, 0, 0, rng);
  for (int k = 0; k < 10; ++k) {
    f.points.emplace_back(1.5 + 0.1 * k, -0.4, 0.1 * k);
    f.mask_ids.push_back(0);
  }
  const st::FillDbscanResult r = st::fill_dbscan(f.points, f.mask_ids, Vector3d::UnitZ(), {});
  ASSERT_EQ(r.stalks.size(), 1u);
  EXPECT_GE(r.num_segment_noise, 10u);
  for (std::size_t i = kDensePoints; i < f.points.size(); ++i) EXPECT_EQ(r.stalk_of_point[i], st::FillDbscanResult::kNone);
  // Without the 3D step the mask is one segment: nothing is 3D noise.
  st::FillDbscanParams p;
  p.segment_clustering = false;
  const st::FillDbscanResult whole = st::fill_dbscan(f.points, f.mask_ids, Vector3d::UnitZ(), p);
  EXPECT_EQ(whole.num_segment_noise, 0u);
  EXPECT_EQ(whole.num_segments, 1u);
  ASSERT_EQ(whole.stalks.size(), 1u);
  EXPECT_EQ(whole.stalks[0].num_points(), f.points.size());  // the segment joins as a whole
}

TEST(FillDbscan, NonFinitePointsAreSkippedAndCounted) {
  std::mt19937 rng(28);
  Frame f;
  sy::StalkSpec spec;
  spec.base_m = Vector2d(1.0, 0.0);
  add_stalk(f, spec, 0, 0, rng);
  f.points.insert(f.points.begin(), Vector3d(std::nan(""), 0.0, 0.0));
  f.points.emplace_back(0.0, std::numeric_limits<double>::infinity(), 0.0);
  const st::FillDbscanResult r = st::fill_dbscan(f.points, {}, Vector3d::UnitZ(), {});
  EXPECT_EQ(r.num_non_finite, 2u);
  ASSERT_EQ(r.stalks.size(), 1u);
  EXPECT_EQ(r.stalk_of_point.front(), st::FillDbscanResult::kNone);
  EXPECT_EQ(r.stalk_of_point.back(), st::FillDbscanResult::kNone);
}

TEST(FillDbscan, BadInputThrowsWithCode) {
  const std::vector<Vector3d> pts = {Vector3d::Zero(), Vector3d::UnitX()};
  auto code_of = [](auto&& fn) {
    try {
      fn();
    } catch (const st::StalksError& e) {
      return std::string(st::to_string(e.code()));
    }
    return std::string("none");
  };
  EXPECT_EQ(code_of([&] { st::fill_dbscan(pts, {1}, Vector3d::UnitZ(), {}); }), "size_mismatch");
  EXPECT_EQ(code_of([&] { st::fill_dbscan(pts, {}, Vector3d::Zero(), {}); }), "bad_up_vector");
  EXPECT_EQ(code_of([&] { st::fill_dbscan(pts, {}, Vector3d(0, std::nan(""), 1), {}); }), "bad_up_vector");
  const std::vector<void (*)(st::FillDbscanParams&)> breakers = {
      [](st::FillDbscanParams& p) { p.plane_eps_m = 0.0; },
      [](st::FillDbscanParams& p) { p.plane_eps_m = std::nan(""); },
      [](st::FillDbscanParams& p) { p.segment_eps_m = -0.01; },
      [](st::FillDbscanParams& p) { p.plane_min_points = 0; },
      [](st::FillDbscanParams& p) { p.segment_min_points = -3; },
      [](st::FillDbscanParams& p) { p.diameter_slab_m = 0.0; },
      [](st::FillDbscanParams& p) { p.diameter_min_slab_points = 1; },
  };
  for (auto breaker : breakers) {
    st::FillDbscanParams p;
    breaker(p);
    EXPECT_EQ(code_of([&] { st::fill_dbscan(pts, {}, Vector3d::UnitZ(), p); }), "invalid_parameter");
  }
}

TEST(FillDbscan, GroundBasisIsOrthonormalAndRightHanded) {
  const st::GroundBasis z = st::ground_basis(Vector3d(0, 0, 2));
  EXPECT_TRUE(z.e1.isApprox(Vector3d::UnitX()));
  EXPECT_TRUE(z.e2.isApprox(Vector3d::UnitY()));
  for (const Vector3d& up : {Vector3d(1, 0, 0), Vector3d(0.3, -0.2, 0.9), Vector3d(-1, 1e-9, 0)}) {
    const st::GroundBasis b = st::ground_basis(up);
    EXPECT_NEAR(b.up.dot(up.normalized()), 1.0, 1e-15);
    EXPECT_NEAR(b.e1.dot(b.up), 0.0, 1e-15);
    EXPECT_NEAR(b.e2.dot(b.up), 0.0, 1e-15);
    EXPECT_NEAR(b.e1.dot(b.e2), 0.0, 1e-15);
    EXPECT_TRUE(b.e1.cross(b.e2).isApprox(b.up, 1e-14));
  }
}

TEST(FillDbscan, SuggestedEpsIsTheKDistanceQuantile) {
  // A plane grid of spacing 1/64 m: inner points have 4 neighbours at exactly one spacing, so the
  // 5-distance (itself counted) of every inner point is 1/64.
  std::vector<Vector3d> grid;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) grid.emplace_back(i / 64.0, 0.3, j / 64.0);
  EXPECT_DOUBLE_EQ(st::suggest_eps_m(grid, 5, 0.5), 1.0 / 64.0);
  grid.emplace_back(std::nan(""), 0.0, 0.0);  // ignored
  EXPECT_DOUBLE_EQ(st::suggest_eps_m(grid, 5, 0.5), 1.0 / 64.0);
  EXPECT_TRUE(std::isnan(st::suggest_eps_m({}, 5, 0.5)));
  EXPECT_THROW(st::suggest_eps_m(grid, 0, 0.5), st::StalksError);
  EXPECT_THROW(st::suggest_eps_m(grid, 5, 1.5), st::StalksError);
}

namespace {

/// A stand-in for runtime::ParamBinder: records the declared keys and checks each bound member.
template <typename P>
struct RecordingBinder {
  struct Field {
    Field& range(double, double) { return *this; }
    Field& min(double) { return *this; }
    Field& max(double) { return *this; }
    Field& greater_than(double) { return *this; }
    Field& less_than(double) { return *this; }
  };
  template <typename F>
  Field field(const char* name, F P::*member, const char* description) {
    keys.push_back(name);
    EXPECT_NE(member, nullptr);
    EXPECT_GT(std::string(description).size(), 10u) << name;
    return {};
  }
  std::vector<std::string> keys;
};

}  // namespace

TEST(FillDbscan, ParamsDescribeEveryField) {
  RecordingBinder<st::FillDbscanParams> fill;
  st::FillDbscanParams::describe(fill);
  EXPECT_EQ(fill.keys, (std::vector<std::string>{"plane_eps_m", "plane_min_points", "segment_eps_m", "segment_min_points",
                                                 "segment_clustering", "diameter_slab_m", "diameter_min_slab_points"}));
  RecordingBinder<st::DbscanParams> db;
  st::DbscanParams::describe(db);
  EXPECT_EQ(db.keys, (std::vector<std::string>{"eps_m", "min_points"}));
}
