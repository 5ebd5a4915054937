// Registration (pose6.hpp, ndt.hpp, pcl_ndt.hpp): the pose parameterisation of eqs. 7-8, the analytic
// derivatives of the NDT score against finite differences, recovery of known transforms (a seeded
// synthetic structured scene; the real Velodyne pair of ../shared/data/small_gicp), agreement with
// PCL's NDT, and the failure states.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <ostream>
#include <random>
#include <stdexcept>
#include <vector>

#include "cornfusion/fusion/ndt.hpp"
#include "cornfusion/fusion/pcl_ndt.hpp"
#include "cornfusion/fusion/pose6.hpp"
#include "cornfusion/fusion/voxel_nearest.hpp"
#include "ply_reader.hpp"

namespace cf = cornfusion::fusion;
using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

constexpr double kDeg = M_PI / 180.0;

double rotation_angle(const Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

/// Translation [m] and rotation [rad] of A^-1 B.
std::pair<double, double> pose_error(const Isometry3d& A, const Isometry3d& B) {
  const Isometry3d D = A.inverse() * B;
  return {D.translation().norm(), rotation_angle(D.linear())};
}

/// A structured scene seen from a sensor at the origin: ground, a back wall, a side wall and a
/// stalk-like cylinder, sampled uniformly at random (seeded) with 1 mm noise.
std::vector<Vector3d> structured_scene(unsigned seed, std::size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.001);
  std::vector<Vector3d> pts;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = u(rng), b = u(rng);
    Vector3d p;
    switch (i % 4) {
      case 0: p = {0.5 + 1.5 * a, -0.5 + b, -0.3}; break;           // ground
      case 1: p = {2.0, -0.5 + a, -0.3 + b}; break;                 // back wall
      case 2: p = {0.5 + 1.5 * a, 0.5, -0.3 + b}; break;            // side wall
      default: {                                                    // stalk, r = 3 cm
        const double phi = 2.0 * M_PI * a;
        p = {1.2 + 0.03 * std::cos(phi), -0.1 + 0.03 * std::sin(phi), -0.3 + b};
      }
    }
    pts.push_back(p + Vector3d(noise(rng), noise(rng), noise(rng)));
  }
  return pts;
}

std::vector<Vector3d> transformed(const Isometry3d& T, const std::vector<Vector3d>& pts) {
  std::vector<Vector3d> out;
  out.reserve(pts.size());
  for (const auto& p : pts) out.push_back(T * p);
  return out;
}

Isometry3d make_T(double tx, double ty, double tz, double rx_deg, double ry_deg, double rz_deg) {
  cf::Pose6 p;
  p << tx, ty, tz, rx_deg * kDeg, ry_deg * kDeg, rz_deg * kDeg;
  return cf::to_isometry(p);
}

cf::RegistrationParams synthetic_params() {
  cf::RegistrationParams p;
  p.resolution_m = 0.1;
  return p;
}

}  // namespace

// ---- eqs. 7-8 ------------------------------------------------------------------------------------------------

TEST(FusionPose6, RotationIsEq8WithTheTypoFixed) {
  const Vector3d phi(0.3, -0.7, 1.1);
  const double cx = std::cos(phi.x()), sx = std::sin(phi.x()), cy = std::cos(phi.y()), sy = std::sin(phi.y()),
               cz = std::cos(phi.z()), sz = std::sin(phi.z());
  Matrix3d eq8;  // the paper's matrix, entry (2,2) corrected to c_x c_z - s_x s_y s_z
  eq8 << cy * cz, -cy * sz, sy,                                 //
      cx * sz + sx * sy * cz, cx * cz - sx * sy * sz, -sx * cy,  //
      sx * sz - cx * sy * cz, cx * sy * sz + sx * cz, cx * cy;
  EXPECT_LT((cf::rotation_xyz(phi) - eq8).norm(), 1e-15);
  // The printed (2,2) is not a rotation.
  Matrix3d printed = eq8;
  printed(1, 1) = cx * cz - sx * sy * cz;
  EXPECT_GT((printed.transpose() * printed - Matrix3d::Identity()).norm(), 1e-3);
}

TEST(FusionPose6, RoundTripsThroughIsometry) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> a(-1.5, 1.5), t(-2.0, 2.0);
  for (int k = 0; k < 100; ++k) {
    cf::Pose6 p;
    p << t(rng), t(rng), t(rng), a(rng) * 2.0, a(rng), a(rng) * 2.0;  // |phi_y| < pi/2
    const cf::Pose6 q = cf::to_pose6(cf::to_isometry(p));
    EXPECT_LT((p - q).norm(), 1e-12) << p.transpose();
  }
}

TEST(FusionPose6, RotationDerivativesMatchFiniteDifferences) {
  const Vector3d phi(0.2, -0.4, 0.9);
  const auto d = cf::rotation_derivatives(phi);
  const double h = 1e-6;
  for (int i = 0; i < 3; ++i) {
    const Vector3d e = h * Vector3d::Unit(i);
    const Matrix3d fd = (cf::rotation_xyz(phi + e) - cf::rotation_xyz(phi - e)) / (2 * h);
    EXPECT_LT((fd - d.dR[static_cast<std::size_t>(i)]).norm(), 1e-9);
    for (int j = 0; j < 3; ++j) {
      const Vector3d ej = h * Vector3d::Unit(j);
      const auto dp = cf::rotation_derivatives(phi + ej), dm = cf::rotation_derivatives(phi - ej);
      const Matrix3d fd2 = (dp.dR[static_cast<std::size_t>(i)] - dm.dR[static_cast<std::size_t>(i)]) / (2 * h);
      EXPECT_LT((fd2 - d.d2R[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)]).norm(), 1e-9);
    }
  }
}

// ---- score derivatives (eqs. 11-12) --------------------------------------------------------------------------

class FusionNdtDerivatives : public ::testing::TestWithParam<const char*> {};

// Central differences with h = 1e-7 (m / rad): truncation O(h^2 s''') and round-off
// O(eps |s| / h) are both below 1e-6 of the gradient's scale here; a point crossing a voxel face
// within +-h would make s jump, which this seeded configuration does not do.
TEST_P(FusionNdtDerivatives, AnalyticMatchesFiniteDifferences) {
  cf::RegistrationParams params = synthetic_params();
  params.score = GetParam();
  const cf::NdtTarget target(structured_scene(1, 4000), params);
  const auto source = structured_scene(2, 600);
  cf::Pose6 p;
  p << 0.012, -0.021, 0.007, 0.02, -0.015, 0.03;
  const auto at = cf::evaluate_ndt(target, source, p, params, true);
  ASSERT_GT(at.num_scored_points, 400u);
  const double h = 1e-7;
  const double gscale = at.gradient.cwiseAbs().maxCoeff();
  const double hscale = at.hessian.cwiseAbs().maxCoeff();
  for (int i = 0; i < 6; ++i) {
    cf::Pose6 e = cf::Pose6::Zero();
    e[i] = h;
    const auto plus = cf::evaluate_ndt(target, source, p + e, params, true);
    const auto minus = cf::evaluate_ndt(target, source, p - e, params, true);
    EXPECT_NEAR((plus.score - minus.score) / (2 * h), at.gradient[i], 1e-6 * gscale) << "gradient " << i;
    const cf::Pose6 col = (plus.gradient - minus.gradient) / (2 * h);
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(col[j], at.hessian(j, i), 1e-6 * hscale) << "hessian " << j << "," << i;
  }
  EXPECT_LT((at.hessian - at.hessian.transpose()).norm(), 1e-9 * hscale);
}

INSTANTIATE_TEST_SUITE_P(Score, FusionNdtDerivatives, ::testing::Values("gaussian", "magnusson"));

// ---- recovery on a synthetic scene ---------------------------------------------------------------------------

struct LmCase {
  const char* score;
  const char* neighbours;
  bool near_guess;  ///< start 5 mm / 0.5 deg from the answer instead of at the identity
};

void PrintTo(const LmCase& c, std::ostream* os) { *os << c.score << "_" << c.neighbours << (c.near_guess ? "_near" : ""); }

class FusionNdtLmRecovers : public ::testing::TestWithParam<LmCase> {};

// T_target_source = 3 cm / 2 cm / 1 cm and 2, -1.5, 3 deg; guess identity (or, for the paper's
// single-voxel neighbourhood, whose basin is smaller than a voxel: 5 mm / 0.5 deg off). Target and
// source are independent samplings of the scene (seeds 1 and 2), so the answer is exact only up to
// the sampling: tolerance 2 mm and 0.1 deg (observed: below 1 mm and 0.05 deg).
TEST_P(FusionNdtLmRecovers, KnownRotationAndTranslation) {
  cf::RegistrationParams params = synthetic_params();
  params.score = GetParam().score;
  params.neighbour_voxels = GetParam().neighbours;
  params.max_iterations = 200;
  const Isometry3d T_true = make_T(0.03, -0.02, 0.01, 2.0, -1.5, 3.0);
  const Isometry3d guess =
      GetParam().near_guess ? Isometry3d(T_true * make_T(0.005, -0.004, 0.003, 0.3, -0.3, 0.5)) : Isometry3d::Identity();
  const auto target = structured_scene(1, 6000);
  const auto source = transformed(T_true.inverse(), structured_scene(2, 6000));
  const auto r = cf::register_points(target, source, guess, params);
  EXPECT_EQ(r.status, cf::RegistrationStatus::kOk) << r.message;
  EXPECT_TRUE(r.converged);
  const auto [dt, dr] = pose_error(T_true, r.T_target_source);
  EXPECT_LT(dt, 0.002);
  EXPECT_LT(dr, 0.1 * kDeg);
  std::printf("[ %s %s ] iterations %d, error %.2f mm %.4f deg, score %.1f\n", GetParam().score, GetParam().neighbours,
              r.iterations, dt * 1e3, dr / kDeg, r.score);
}

INSTANTIATE_TEST_SUITE_P(Variants, FusionNdtLmRecovers,
                         ::testing::Values(LmCase{"gaussian", "direct7", false}, LmCase{"gaussian", "direct27", false},
                                           LmCase{"magnusson", "direct7", false}, LmCase{"gaussian", "single", true},
                                           LmCase{"magnusson", "single", true}),
                         [](const auto& test_info) { return ::testing::PrintToString(test_info.param); });

// The paper's damping rule (eq. 13's linear ratio; lambda halved on a poor step, doubled on a good
// one) raises lambda exactly when the model is good, so the steps shrink below the tolerance before
// the minimum: on the problem above it stops off the answer, where the corrected rule converges.
// It must still return a state, never crash.
TEST(FusionNdtLm, PaperLiteralDampingStopsShortWhereTheCorrectedRuleConverges) {
  const Isometry3d T_true = make_T(0.03, -0.02, 0.01, 2.0, -1.5, 3.0);
  const auto target = structured_scene(1, 6000);
  const auto source = transformed(T_true.inverse(), structured_scene(2, 6000));
  cf::RegistrationParams params = synthetic_params();
  params.max_iterations = 200;
  const auto corrected = cf::register_points(target, source, Isometry3d::Identity(), params);
  params.lm_variant = "paper_literal";
  const auto literal = cf::register_points(target, source, Isometry3d::Identity(), params);
  EXPECT_TRUE(literal.T_target_source.matrix().allFinite());
  EXPECT_NE(literal.status, cf::RegistrationStatus::kOk) << literal.message;
  const double e_corrected = pose_error(T_true, corrected.T_target_source).second;
  const double e_literal = pose_error(T_true, literal.T_target_source).second;
  std::printf("[ paper_literal ] %s after %d iterations, rotation error %.3f deg (corrected: %.4f deg)\n",
              cf::to_string(literal.status), literal.iterations, e_literal / kDeg, e_corrected / kDeg);
  EXPECT_GT(e_literal, 10.0 * e_corrected);
}

TEST(FusionNdtLm, PclNdtRecoversTheSameSyntheticTransform) {
  cf::RegistrationParams params = synthetic_params();
  params.method = "pcl_ndt";
  params.pcl_step_size_m = 0.05;
  const Isometry3d T_true = make_T(0.03, -0.02, 0.01, 2.0, -1.5, 3.0);
  const auto target = structured_scene(1, 6000);
  const auto source = transformed(T_true.inverse(), structured_scene(2, 6000));
  const auto r = cf::register_points(target, source, Isometry3d::Identity(), params);
  EXPECT_EQ(r.status, cf::RegistrationStatus::kOk) << r.message;
  const auto [dt, dr] = pose_error(T_true, r.T_target_source);
  EXPECT_LT(dt, 0.002);
  EXPECT_LT(dr, 0.1 * kDeg);
}

// ---- failure states ------------------------------------------------------------------------------------------

TEST(FusionNdtLm, TooFewSourcePointsIsAState) {
  const auto params = synthetic_params();
  const auto target = structured_scene(1, 2000);
  for (const char* method : {"ndt_lm", "pcl_ndt"}) {
    auto p = params;
    p.method = method;
    const auto r = cf::register_points(target, structured_scene(2, 5), Isometry3d::Identity(), p);
    EXPECT_EQ(r.status, cf::RegistrationStatus::kTooFewPoints) << method;
    EXPECT_FALSE(r.converged);
    EXPECT_FALSE(r.message.empty());
    const auto empty = cf::register_points({}, {}, Isometry3d::Identity(), p);
    EXPECT_EQ(empty.status, cf::RegistrationStatus::kTooFewPoints) << method;
  }
}

TEST(FusionNdtLm, TargetWithoutUsableVoxelsIsTooFewPoints) {
  // 3 points per voxel (< min_points_per_voxel = 6) and coincident points (no spread).
  std::vector<Vector3d> sparse, coincident(50, Vector3d(1.0, 0.0, 0.0));
  for (int i = 0; i < 30; ++i) sparse.emplace_back(0.25 * i + 0.01, 0.01, 0.01 + 0.001 * (i % 3));
  const auto source = structured_scene(2, 100);
  for (const auto& target : {sparse, coincident}) {
    const auto r = cf::register_points(target, source, Isometry3d::Identity(), synthetic_params());
    EXPECT_EQ(r.status, cf::RegistrationStatus::kTooFewPoints);
    EXPECT_EQ(r.num_target_voxels, 0u);
  }
}

TEST(FusionNdtLm, DisjointCloudsAreNoOverlap) {
  const auto target = structured_scene(1, 2000);
  const auto source = transformed(make_T(50.0, 0, 0, 0, 0, 0), structured_scene(2, 2000));
  for (const char* method : {"ndt_lm", "pcl_ndt"}) {
    auto p = synthetic_params();
    p.method = method;
    const auto r = cf::register_points(target, source, Isometry3d::Identity(), p);
    EXPECT_EQ(r.status, cf::RegistrationStatus::kNoOverlap) << method;
  }
}

// Points on a line (a thin stalk seen edge-on): the rotation about the line does not change the
// score, so the Hessian has a zero eigenvalue: degenerate, not ok.
TEST(FusionNdtLm, PointsOnALineAreDegenerate) {
  std::vector<Vector3d> line_t, line_s;
  for (int i = 0; i < 2000; ++i) line_t.emplace_back(0.0005 * i, 0.0, 0.0);
  for (int i = 0; i < 1500; ++i) line_s.emplace_back(0.0002 + 0.0006 * i, 0.0, 0.0);
  const auto r = cf::register_points(line_t, line_s, Isometry3d::Identity(), synthetic_params());
  EXPECT_EQ(r.status, cf::RegistrationStatus::kDegenerate) << cf::to_string(r.status) << " " << r.message;
  EXPECT_TRUE(r.converged);
}

TEST(FusionNdtLm, NonFinitePointsAreSkippedAndCounted) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto target = structured_scene(1, 4000);
  const Isometry3d T_true = make_T(0.02, 0.0, 0.0, 0.0, 0.0, 1.0);
  auto source = transformed(T_true.inverse(), structured_scene(2, 4000));
  target.emplace_back(nan, 0.0, 0.0);
  source.emplace_back(0.0, std::numeric_limits<double>::infinity(), 0.0);
  source.emplace_back(nan, nan, nan);
  const auto r = cf::register_points(target, source, Isometry3d::Identity(), synthetic_params());
  EXPECT_EQ(r.status, cf::RegistrationStatus::kOk) << r.message;
  EXPECT_EQ(r.num_non_finite, 3u);
  EXPECT_EQ(r.num_source_points, 4000u);
  EXPECT_LT(pose_error(T_true, r.T_target_source).first, 0.002);
}

TEST(FusionNdtLm, InvalidInputThrows) {
  auto p = synthetic_params();
  const auto pts = structured_scene(1, 100);
  Isometry3d bad = Isometry3d::Identity();
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(cf::register_points(pts, pts, bad, p), std::invalid_argument);
  p.resolution_m = -1.0;
  EXPECT_THROW(cf::register_points(pts, pts, Isometry3d::Identity(), p), std::invalid_argument);
  p = synthetic_params();
  p.method = "icp";
  EXPECT_THROW(cf::register_points(pts, pts, Isometry3d::Identity(), p), std::invalid_argument);
  p = synthetic_params();
  p.min_points_per_voxel = 3;
  EXPECT_THROW(cf::validate(p), std::invalid_argument);
}

// Seeded random clouds (0 to 300 points, clustered or spread, some huge coordinates) and random
// guesses, 0.1 m and 1 m voxels: every call returns a state with a finite transform, for both methods.
TEST(FusionNdtLm, RandomInputAlwaysGivesAState) {
  std::map<std::string, int> states;
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> count(0, 300);
  for (int trial = 0; trial < 40; ++trial) {
    const double spread = trial % 3 == 0 ? 0.05 : 2.0;
    auto cloud = [&] {
      std::vector<Vector3d> v(static_cast<std::size_t>(count(rng)));
      for (auto& p : v) p = spread * Vector3d(u(rng), u(rng), u(rng));
      if (trial % 7 == 0 && !v.empty()) v.front() = Vector3d(1e9, 0.0, 0.0);
      return v;
    };
    const auto target = cloud(), source = cloud();
    const Isometry3d guess = make_T(0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng), 30 * u(rng), 30 * u(rng), 30 * u(rng));
    for (const char* method : {"ndt_lm", "pcl_ndt"}) {
      auto p = synthetic_params();
      p.method = method;
      p.max_iterations = 20;
      p.resolution_m = trial % 2 == 0 ? 0.1 : 1.0;
      const auto r = cf::register_points(target, source, guess, p);
      ++states[std::string(method) + ":" + cf::to_string(r.status)];
      EXPECT_TRUE(r.T_target_source.matrix().allFinite()) << method << " trial " << trial;
      EXPECT_EQ(r.converged, r.status == cf::RegistrationStatus::kOk || r.status == cf::RegistrationStatus::kDegenerate);
    }
  }
  std::printf("[ states ]");
  for (const auto& [k, n] : states) std::printf(" %s %d", k.c_str(), n);
  std::printf("\n");
}

TEST(FusionNdtLm, MaxIterationsReachedIsNotConverged) {
  auto p = synthetic_params();
  p.max_iterations = 1;
  const auto target = structured_scene(1, 4000);
  const auto source = transformed(make_T(0.03, -0.02, 0.01, 2.0, -1.5, 3.0).inverse(), structured_scene(2, 4000));
  const auto r = cf::register_points(target, source, Isometry3d::Identity(), p);
  EXPECT_EQ(r.status, cf::RegistrationStatus::kNotConverged);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_TRUE(r.T_target_source.matrix().allFinite());
}

// ---- the real Velodyne pair ----------------------------------------------------------------------------------

namespace {

const std::filesystem::path kSmallGicp = CORNFUSION_SMALL_GICP_DIR;

struct VelodynePair {
  std::vector<Vector3d> target, source;
  Isometry3d T_ref = Isometry3d::Identity();
};

/// Both scans downsampled with voxel_nearest (0.25 m voxels), as a stage would.
const VelodynePair& velodyne_pair() {
  static const VelodynePair pair = [] {
    VelodynePair v;
    cf::VoxelNearestParams vp;
    vp.leaf_size_m = 0.25;
    v.target = cf::voxel_nearest_downsample(cf::test::read_ply_xyz((kSmallGicp / "target.ply").string()), vp).points;
    v.source = cf::voxel_nearest_downsample(cf::test::read_ply_xyz((kSmallGicp / "source.ply").string()), vp).points;
    const Eigen::Matrix4d M = cf::test::read_matrix4((kSmallGicp / "T_target_source.txt").string());
    v.T_ref.linear() = Eigen::Quaterniond(Matrix3d(M.topLeftCorner<3, 3>())).normalized().toRotationMatrix();
    v.T_ref.translation() = M.topRightCorner<3, 1>();
    return v;
  }();
  return pair;
}

bool have_small_gicp() { return std::filesystem::exists(kSmallGicp / "source.ply"); }

cf::RegistrationParams velodyne_params(const char* method) {
  cf::RegistrationParams p;
  p.method = method;
  p.resolution_m = 2.0;
  p.score = "magnusson";  // outdoor scan: many points without a counterpart
  p.max_iterations = 100;
  p.translation_tolerance_m = 1e-4;
  p.rotation_tolerance_rad = 1e-5;
  return p;
}

/// The reference perturbed by 0.2 m, -0.15 m, 0.1 m and 1, -1, 2 deg (in its own frame).
Isometry3d perturbed_guess(const Isometry3d& T_ref) { return T_ref * make_T(0.2, -0.15, 0.1, 1.0, -1.0, 2.0); }

}  // namespace

// small_gicp's reference comes from its own (GICP) registration of the full scans. NDT on the
// 0.25 m-downsampled scans with 2 m voxels lands 8-9 mm and 0.05 deg from it, ours and PCL's alike
// (with 1 m voxels both land ~14 mm / 0.26 deg off: the minimum of the NDT score itself moves,
// the ground rings of the scans alias with smaller voxels). Tolerance 3 cm and 0.15 deg.
TEST(FusionNdtLmVelodyne, RecoversTheReferenceFromAPerturbedGuess) {
  if (!have_small_gicp()) GTEST_SKIP() << "no " << kSmallGicp << " (shared data absent)";
  const auto& v = velodyne_pair();
  const auto r = cf::register_points(v.target, v.source, perturbed_guess(v.T_ref), velodyne_params("ndt_lm"));
  EXPECT_EQ(r.status, cf::RegistrationStatus::kOk) << r.message;
  const auto [dt, dr] = pose_error(v.T_ref, r.T_target_source);
  std::printf("[ ndt_lm ] %zu / %zu points, %d iterations, error %.1f mm %.3f deg\n", v.source.size(), v.target.size(),
              r.iterations, dt * 1e3, dr / kDeg);
  EXPECT_LT(dt, 0.03);
  EXPECT_LT(dr, 0.15 * kDeg);
}

// Same input, same voxel size and score: ours (LM) and PCL's (Newton + More-Thuente) optimise nearly
// the same function (PCL scores the voxels within one resolution of a point, we the 7 direct ones),
// so they must land within 2 cm and 0.1 deg of each other.
TEST(FusionNdtLmVelodyne, AgreesWithPclNdt) {
  if (!have_small_gicp()) GTEST_SKIP() << "no " << kSmallGicp << " (shared data absent)";
  const auto& v = velodyne_pair();
  const auto guess = perturbed_guess(v.T_ref);
  const auto ours = cf::register_points(v.target, v.source, guess, velodyne_params("ndt_lm"));
  const auto pcl = cf::register_points(v.target, v.source, guess, velodyne_params("pcl_ndt"));
  EXPECT_EQ(pcl.status, cf::RegistrationStatus::kOk) << pcl.message;
  const auto [dt, dr] = pose_error(ours.T_target_source, pcl.T_target_source);
  const auto [pt, pr] = pose_error(v.T_ref, pcl.T_target_source);
  std::printf("[ pcl_ndt ] %d iterations, error %.1f mm %.3f deg; ours vs PCL %.1f mm %.3f deg\n", pcl.iterations,
              pt * 1e3, pr / kDeg, dt * 1e3, dr / kDeg);
  EXPECT_LT(dt, 0.02);
  EXPECT_LT(dr, 0.1 * kDeg);
}
