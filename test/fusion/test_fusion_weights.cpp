// Optimal confidence fusion (confidence_fusion.hpp): weights monotone in the errors for every mode,
// the degenerate cases, the noise model's range dependence, rotation errors, per-object fusion.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "cornfusion/fusion/confidence_fusion.hpp"
#include "cornfusion/fusion/pose6.hpp"

namespace cf = cornfusion::fusion;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

cf::SensorEvidence ev(double error_rad, double range_m = 1.0) { return {true, error_rad, range_m}; }

cf::FusionWeightsParams mode(const std::string& m) {
  cf::FusionWeightsParams p;
  p.mode = m;
  return p;
}

}  // namespace

struct ModeCase {
  const char* mode;
  int lidar_direction;  ///< sign of d w_L / d e_L: -1 inverse to the error, +1 the paper's eq. 19
};

void PrintTo(const ModeCase& c, std::ostream* os) { *os << c.mode; }

class FusionWeightModes : public ::testing::TestWithParam<ModeCase> {};

TEST_P(FusionWeightModes, MonotoneInTheErrors) {
  const auto p = mode(GetParam().mode);
  const int dir = GetParam().lidar_direction;
  const std::vector<double> errors{0.0, 1e-4, 1e-3, 0.005, 0.01, 0.05, 0.2};
  for (double eD : errors) {
    double previous = kNaN;
    for (double eL : errors) {
      const auto w = cf::compute_fusion_weights(ev(eL), ev(eD), p);
      EXPECT_NEAR(w.lidar + w.depth, 1.0, 1e-15);
      EXPECT_GE(w.lidar, 0.0);
      EXPECT_LE(w.lidar, 1.0);
      if (!std::isnan(previous)) {
        if (dir < 0) {
          EXPECT_LE(w.lidar, previous) << "eL " << eL << " eD " << eD;
        } else {
          EXPECT_GE(w.lidar, previous) << "eL " << eL << " eD " << eD;
        }
      }
      previous = w.lidar;
    }
  }
  // And strictly so somewhere: a LiDAR error 10x the depth error moves the weight.
  const auto a = cf::compute_fusion_weights(ev(0.001), ev(0.01), p);
  const auto b = cf::compute_fusion_weights(ev(0.01), ev(0.001), p);
  EXPECT_EQ(dir < 0, a.lidar > b.lidar);
}

TEST_P(FusionWeightModes, OneSensorUnavailableGivesTheOtherAll) {
  const auto p = mode(GetParam().mode);
  const cf::SensorEvidence missing;
  const auto l = cf::compute_fusion_weights(ev(0.3), missing, p);
  EXPECT_EQ(l.fusion_case, cf::FusionCase::kLidarOnly);
  EXPECT_EQ(l.lidar, 1.0);
  EXPECT_EQ(l.depth, 0.0);
  const auto d = cf::compute_fusion_weights(missing, ev(0.3), p);
  EXPECT_EQ(d.fusion_case, cf::FusionCase::kDepthOnly);
  EXPECT_EQ(d.depth, 1.0);
  const auto none = cf::compute_fusion_weights(missing, missing, p);
  EXPECT_EQ(none.fusion_case, cf::FusionCase::kNone);
  EXPECT_EQ(none.lidar + none.depth, 0.0);
  EXPECT_TRUE(std::isnan(cf::fuse_value(1.0, 2.0, none)));
  EXPECT_FALSE(cf::fuse_point(Vector3d::Ones(), Vector3d::Zero(), none).allFinite());
}

TEST_P(FusionWeightModes, InvalidErrorsThrow) {
  const auto p = mode(GetParam().mode);
  EXPECT_THROW(cf::compute_fusion_weights(ev(-0.1), ev(0.1), p), std::invalid_argument);
  EXPECT_THROW(cf::compute_fusion_weights(ev(0.1), ev(kNaN), p), std::invalid_argument);
  // An unavailable sensor's error is not looked at.
  EXPECT_NO_THROW(cf::compute_fusion_weights(ev(0.1), cf::SensorEvidence{false, kNaN, kNaN}, p));
}

INSTANTIATE_TEST_SUITE_P(Modes, FusionWeightModes,
                         ::testing::Values(ModeCase{"inverse_error", -1}, ModeCase{"paper_literal", +1},
                                           ModeCase{"noise_model", -1}),
                         [](const auto& test_info) { return std::string(test_info.param.mode); });

TEST(FusionWeights, InverseErrorFormula) {
  const auto w = cf::compute_fusion_weights(ev(0.01), ev(0.03), mode("inverse_error"));
  EXPECT_NEAR(w.lidar, 0.75, 1e-15);  // e_D / (e_L + e_D)
  EXPECT_EQ(w.fusion_case, cf::FusionCase::kBoth);
  const auto lit = cf::compute_fusion_weights(ev(0.01), ev(0.03), mode("paper_literal"));
  EXPECT_NEAR(lit.lidar, 0.25, 1e-15);  // eq. 19 as printed: e_L / (e_L + e_D)
}

TEST(FusionWeights, BothErrorsZeroIsHalfHalf) {
  for (const char* m : {"inverse_error", "paper_literal"}) {
    const auto w = cf::compute_fusion_weights(ev(0.0), ev(0.0), mode(m));
    EXPECT_EQ(w.fusion_case, cf::FusionCase::kBothZeroError) << m;
    EXPECT_EQ(w.lidar, 0.5);
    EXPECT_EQ(w.depth, 0.5);
  }
  // One error zero: that sensor gets everything (inverse_error).
  EXPECT_EQ(cf::compute_fusion_weights(ev(0.0), ev(0.02), mode("inverse_error")).lidar, 1.0);
}

// Equal IMU agreement: the weights are the inverse variances. Depth sigma 0.005 z^2 against the
// LiDAR's 2 cm beyond 0.5 m: the depth camera wins near (z = 1 m: 5 mm), the LiDAR far
// (z = 2.5 m: 31 mm); they are equal at z = 2 m (sigma_D = 2 cm).
TEST(FusionWeights, NoiseModelFollowsTheRangeErrorModels) {
  const auto p = mode("noise_model");
  // Default models: depth sigma = 0.01 z^2, LiDAR 2 cm beyond 0.5 m.
  const auto near = cf::compute_fusion_weights(ev(0.001, 1.0), ev(0.001, 1.0), p);
  EXPECT_NEAR(near.lidar, (1 / 4e-4) / (1 / 4e-4 + 1 / 1e-4), 1e-12);
  const auto equal = cf::compute_fusion_weights(ev(0.001, std::sqrt(2.0)), ev(0.001, std::sqrt(2.0)), p);
  EXPECT_NEAR(equal.lidar, 0.5, 1e-12);
  const auto far = cf::compute_fusion_weights(ev(0.001, 2.0), ev(0.001, 2.0), p);
  EXPECT_GT(far.lidar, 0.5);
  // Within 0.5 m the LiDAR's sigma is 5 cm.
  const auto close = cf::compute_fusion_weights(ev(0.0, 0.4), ev(0.0, 0.4), p);
  EXPECT_NEAR(close.lidar, (1 / 2.5e-3) / (1 / 2.5e-3 + 1 / std::pow(0.01 * 0.16, 2)), 1e-12);
  // Invalid range for noise_model.
  EXPECT_THROW(cf::compute_fusion_weights(ev(0.0, 0.0), ev(0.0, 1.0), p), std::invalid_argument);
  EXPECT_THROW(cf::compute_fusion_weights(ev(0.0, 1.0), ev(0.0, kNaN), p), std::invalid_argument);
}

TEST(FusionWeights, InvalidParametersThrow) {
  auto p = mode("average");
  EXPECT_THROW(cf::compute_fusion_weights(ev(0.1), ev(0.1), p), std::invalid_argument);
  p = mode("noise_model");
  p.depth_k_per_m = 0.0;
  EXPECT_THROW(cf::validate(p), std::invalid_argument);
}

TEST(FusionRotationError, AngleBetweenRegistrationAndImu) {
  const Matrix3d R_imu = Eigen::AngleAxisd(0.02, Vector3d(0, 0, 1)).toRotationMatrix();
  const Matrix3d R_reg = R_imu * Eigen::AngleAxisd(0.003, Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  EXPECT_NEAR(cf::rotation_error_rad(R_reg, R_imu), 0.003, 1e-15);
  EXPECT_EQ(cf::rotation_error_rad(R_imu, R_imu), 0.0);
  // Eqs. 17-18: Euler angles minus the component-wise integral; equal to the angle for one axis.
  const Vector3d d = cf::rotation_error_componentwise_rad(cf::rotation_xyz(Vector3d(0, 0, 0.025)), Vector3d(0, 0, 0.02));
  EXPECT_NEAR(d.z(), 0.005, 1e-15);
  EXPECT_NEAR(d.head<2>().norm(), 0.0, 1e-15);
}

TEST(FusionObject, ScalarsAndPointsUseTheWeights) {
  const cf::FusionWeights w{0.25, 0.75, cf::FusionCase::kBoth};
  EXPECT_NEAR(cf::fuse_value(1.0, 2.0, w), 1.75, 1e-15);
  EXPECT_EQ(cf::fuse_value(kNaN, 2.0, w), 2.0);  // LiDAR saw nothing of this object
  EXPECT_EQ(cf::fuse_value(1.0, kNaN, w), 1.0);
  EXPECT_TRUE(std::isnan(cf::fuse_value(kNaN, kNaN, w)));
  EXPECT_LT((cf::fuse_point({1, 0, 0}, {0, 1, 0}, w) - Vector3d(0.25, 0.75, 0)).norm(), 1e-15);
  EXPECT_EQ(cf::fuse_point({kNaN, 0, 0}, {0, 1, 0}, w), Vector3d(0, 1, 0));
}

// Eq. 20 per object: the union, each LiDAR point w_L / n_L, each depth point w_D / n_D; the
// weighted centroid is w_L c_L + w_D c_D whatever the set sizes.
TEST(FusionObject, CloudIsTheWeightedUnion) {
  const std::vector<Vector3d> lidar{{1, 0, 0}, {1.2, 0, 0}};
  const std::vector<Vector3d> depth{{1.1, 0.1, 0}, {1.1, 0.2, 0}, {1.1, 0.3, 0}, {kNaN, 0, 0}};
  const cf::FusionWeights w{0.4, 0.6, cf::FusionCase::kBoth};
  const auto c = cf::fuse_clouds(lidar, depth, w);
  ASSERT_EQ(c.points.size(), 5u);
  EXPECT_EQ(c.num_lidar, 2u);
  double sum = 0.0;
  for (double x : c.weights) sum += x;
  EXPECT_NEAR(sum, 1.0, 1e-15);
  EXPECT_NEAR(c.weights[0], 0.2, 1e-15);
  EXPECT_NEAR(c.weights[4], 0.2, 1e-15);
  const Vector3d expected = 0.4 * Vector3d(1.1, 0, 0) + 0.6 * Vector3d(1.1, 0.2, 0);
  EXPECT_LT((cf::weighted_centroid(c) - expected).norm(), 1e-15);
  // A sensor without points for this object: the other's points carry everything.
  const auto only_depth = cf::fuse_clouds({}, depth, w);
  EXPECT_NEAR(only_depth.weights[0], 1.0 / 3.0, 1e-15);
  const auto none = cf::fuse_clouds({}, {}, w);
  EXPECT_TRUE(none.points.empty());
  EXPECT_FALSE(cf::weighted_centroid(none).allFinite());
  // Both registrations failed: every point the same weight.
  const auto equal = cf::fuse_clouds(lidar, depth, cf::FusionWeights{});
  EXPECT_NEAR(equal.weights[0], 0.2, 1e-15);
  EXPECT_NEAR(equal.weights[3], 0.2, 1e-15);
}
