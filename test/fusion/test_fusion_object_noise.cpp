// The object-level noise model (object_noise.hpp, fusion mode object_noise_model): the depth camera's sigma of
// an object's mean from its correlated-patch model, ObjectHistory's following of objects and its LiDAR-depth
// disagreement statistics, the LiDAR's object sigma, the weights, and FrameFusion over many frames of objects
// whose LiDAR is biased or whose depth is noisy: the fused mean must beat both sensors.
#include <cmath>
#include <cstdio>
#include <cstddef>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "cornfusion/fusion/motion_fusion.hpp"
#include "cornfusion/fusion/object_noise.hpp"

namespace {

namespace cf = cornfusion::fusion;
using Points = std::vector<Eigen::Vector3d>;

cf::FusionWeightsParams object_params() {
  cf::FusionWeightsParams p;
  p.mode = "object_noise_model";
  return p;
}

/// Points on the plane z = z0 whose normalised image coordinates x/z, y/z fill cells_x x cells_y cells of
/// `cell` exactly (per_cell x per_cell points per cell, at the cells' interior).
Points angular_grid(double z0, int cells_x, int cells_y, int per_cell, double cell) {
  Points out;
  for (int cx = 0; cx < cells_x; ++cx) {
    for (int cy = 0; cy < cells_y; ++cy) {
      for (int i = 0; i < per_cell; ++i) {
        for (int j = 0; j < per_cell; ++j) {
          const double ax = (cx + (i + 0.5) / per_cell) * cell, ay = (cy + (j + 0.5) / per_cell) * cell;
          out.emplace_back(z0 * ax, z0 * ay, z0);
        }
      }
    }
  }
  return out;
}

TEST(DepthObjectSigma, CorrelatedPatchesDoNotAverageAway) {
  cf::FusionWeightsParams p = object_params();
  p.depth_k_per_m = 0.01;
  p.depth_correlated_fraction = 0.5;
  p.depth_correlation_rad = 0.06;
  // 2 x 3 cells, 5 x 5 points each = 150 points, ~1 m away.
  const Points pts = angular_grid(1.0, 2, 3, 5, 0.06);
  ASSERT_EQ(pts.size(), 150u);
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& q : pts) c += q;
  const double z = (c / 150.0).norm();
  const double sigma_point = 0.01 * z * z;
  EXPECT_NEAR(cf::depth_object_sigma_m(pts, p), sigma_point * std::sqrt(0.5 / 6.0 + 0.5 / 150.0), 1e-12);
  // All of the variance per pixel: sigma / sqrt(n); all of it in patches: sigma / sqrt(N).
  p.depth_correlated_fraction = 0.0;
  EXPECT_NEAR(cf::depth_object_sigma_m(pts, p), sigma_point / std::sqrt(150.0), 1e-12);
  p.depth_correlated_fraction = 1.0;
  EXPECT_NEAR(cf::depth_object_sigma_m(pts, p), sigma_point / std::sqrt(6.0), 1e-12);
  // Twice as far (same angles): the per-point sigma grows with z^2, the patch count stays.
  p.depth_correlated_fraction = 0.5;
  const Points far = angular_grid(2.0, 2, 3, 5, 0.06);
  EXPECT_NEAR(cf::depth_object_sigma_m(far, p) / cf::depth_object_sigma_m(pts, p), 4.0, 1e-9);
}

TEST(DepthObjectSigma, NonFinitePointsAreSkippedAndNoneGiveNaN) {
  const cf::FusionWeightsParams p = object_params();
  Points pts = angular_grid(1.0, 1, 1, 4, p.depth_correlation_rad);
  const double clean = cf::depth_object_sigma_m(pts, p);
  pts.emplace_back(std::nan(""), 0.0, 1.0);
  pts.emplace_back(0.0, INFINITY, 1.0);
  EXPECT_DOUBLE_EQ(cf::depth_object_sigma_m(pts, p), clean);
  EXPECT_TRUE(std::isnan(cf::depth_object_sigma_m({}, p)));
  EXPECT_TRUE(std::isnan(cf::depth_object_sigma_m({Eigen::Vector3d(NAN, 0, 1)}, p)));
}

cf::ObjectObservation observation(const Eigen::Vector3d& c, double delta, double depth_sigma) {
  cf::ObjectObservation o;
  o.centroid_m = c;
  o.delta_m = delta;
  o.depth_sigma_m = depth_sigma;
  return o;
}

TEST(ObjectHistory, FollowsJitteringObjectsAndAveragesTheirDisagreement) {
  cf::ObjectHistory h;  // window 10, gate 5 cm
  std::mt19937 rng(3);
  std::normal_distribution<double> jitter(0.0, 0.01);
  const Eigen::Vector3d a(0.1, 0.0, 1.0), b(-0.1, 0.05, 1.2);  // 21 cm apart
  std::vector<cf::ObjectHistoryStats> s;
  for (int f = 0; f < 25; ++f) {
    const Eigen::Vector3d ja(jitter(rng), jitter(rng), jitter(rng)), jb(jitter(rng), jitter(rng), jitter(rng));
    // Object a: LiDAR 3 cm long every frame, depth sigma 1 cm; b: LiDAR agrees, depth sigma 0.5 cm.
    s = h.update({observation(a + ja, 0.03, 0.01), observation(b + jb, 0.0, 0.005)}, Eigen::Isometry3d::Identity());
    ASSERT_EQ(s.size(), 2u);
    EXPECT_EQ(s[0].track, 1u) << "frame " << f;
    EXPECT_EQ(s[1].track, 2u) << "frame " << f;
    EXPECT_EQ(s[0].frames, static_cast<std::size_t>(std::min(f + 1, 10)));
  }
  EXPECT_NEAR(s[0].lidar_mse_m2, 0.03 * 0.03 - 0.01 * 0.01, 1e-15);
  EXPECT_NEAR(s[1].lidar_mse_m2, -0.005 * 0.005, 1e-15);
  EXPECT_EQ(h.num_tracks(), 2u);
}

TEST(ObjectHistory, TheFramesMotionMovesTheTracks) {
  // The rig drives 10 cm forward (+z of F) a frame: a standing object comes 10 cm closer in F each frame,
  // beyond the gate without the motion.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.0, 0.0, 0.10);  // a point p of this frame is T p in the previous one
  cf::ObjectHistory with, without;
  for (int f = 0; f < 5; ++f) {
    const Eigen::Vector3d c(0.2, 0.0, 2.0 - 0.10 * f);
    EXPECT_EQ(with.update({observation(c, 0.01, 0.01)}, T)[0].track, 1u);
    EXPECT_EQ(without.update({observation(c, 0.01, 0.01)}, Eigen::Isometry3d::Identity())[0].track,
              static_cast<uint64_t>(f + 1));
  }
}

TEST(ObjectHistory, NearestPairsFirstOneToOneAndForgetting) {
  cf::ObjectHistoryParams p;
  p.association_gate_m = 0.05;
  p.max_missed_frames = 1;
  cf::ObjectHistory h(p);
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  h.update({observation({0.00, 0, 1}, 0.0, 0.01), observation({0.06, 0, 1}, 0.0, 0.01)}, I);
  // Both new objects are within the gate of track 1; the nearer takes it, the other goes to track 2 (4 cm).
  auto s = h.update({observation({0.03, 0, 1}, 0.0, 0.01), observation({0.01, 0, 1}, 0.0, 0.01)}, I);
  EXPECT_EQ(s[1].track, 1u);
  EXPECT_EQ(s[0].track, 2u);
  // An object without a centroid is not followed; a delta of NaN adds no sample.
  s = h.update({observation(Eigen::Vector3d::Constant(NAN), 0.0, 0.01), observation({0.01, 0, 1}, NAN, 0.01)}, I);
  EXPECT_EQ(s[0].track, 0u);
  EXPECT_EQ(s[1].track, 1u);
  EXPECT_EQ(s[1].frames, 2u);
  // Track 2 was missed once (kept), twice (forgotten): the object coming back starts track 3.
  h.update({observation({0.01, 0, 1}, 0.0, 0.01)}, I);
  s = h.update({observation({0.01, 0, 1}, 0.0, 0.01), observation({0.03, 0, 1.0}, 0.0, 0.01)}, I);
  EXPECT_EQ(s[0].track, 1u);
  EXPECT_EQ(s[1].track, 3u);
  h.reset();
  EXPECT_EQ(h.num_tracks(), 0u);
  EXPECT_EQ(h.update({observation({0, 0, 1}, 0.0, 0.01)}, I)[0].track, 1u);
  EXPECT_THROW(cf::ObjectHistory(cf::ObjectHistoryParams{0, 3, 0.05, 5}), std::invalid_argument);
  EXPECT_THROW(cf::ObjectHistory(cf::ObjectHistoryParams{10, 3, 0.0, 5}), std::invalid_argument);
}

TEST(LidarObjectSigma, PerPointModelUntilEnoughHistoryThenTheDisagreementWithAFloor) {
  const cf::FusionWeightsParams p = object_params();  // 5 cm within 0.5 m, 2 cm beyond
  cf::ObjectHistoryStats s;
  s.frames = 2;
  s.lidar_mse_m2 = 1e-4;
  EXPECT_DOUBLE_EQ(cf::lidar_object_sigma_m(s, 1.0, 10, 3, p), 0.02);
  EXPECT_DOUBLE_EQ(cf::lidar_object_sigma_m(s, 0.4, 10, 3, p), 0.05);
  s.frames = 3;
  EXPECT_NEAR(cf::lidar_object_sigma_m(s, 1.0, 10, 3, p), 0.01, 1e-15);
  // Less than its per-point noise averaged over its points cannot be: the floor 2 cm / sqrt(16).
  s.lidar_mse_m2 = -1e-5;
  EXPECT_NEAR(cf::lidar_object_sigma_m(s, 1.0, 16, 3, p), 0.005, 1e-15);
}

TEST(ObjectNoiseModelWeights, InverseVariancesOfTheObjectMeansTimesTheAgreementIfAsked) {
  cf::FusionWeightsParams p = object_params();
  cf::SensorEvidence l, d;
  l.available = d.available = true;
  l.rotation_error_rad = d.rotation_error_rad = 0.0;
  l.object_sigma_m = 0.02;
  d.object_sigma_m = 0.01;
  cf::FusionWeights w = cf::compute_fusion_weights(l, d, p);
  EXPECT_NEAR(w.lidar, 0.2, 1e-12);  // 1/4 : 1/1
  EXPECT_NEAR(w.depth, 0.8, 1e-12);
  EXPECT_EQ(w.fusion_case, cf::FusionCase::kBoth);
  // The LiDAR disagreeing with the gyro by one agreement scale halves its factor, with object_noise_agreement.
  l.rotation_error_rad = p.agreement_scale_rad;
  EXPECT_NEAR(cf::compute_fusion_weights(l, d, p).lidar, 0.2, 1e-12);
  p.object_noise_agreement = true;
  w = cf::compute_fusion_weights(l, d, p);
  EXPECT_NEAR(w.lidar, 0.125 / (0.125 + 1.0), 1e-12);
  p.object_noise_agreement = false;
  // Monotone: a larger LiDAR sigma never raises its weight.
  double last = 1.0;
  for (double s = 0.002; s < 0.1; s *= 1.5) {
    l.object_sigma_m = s;
    const double wl = cf::compute_fusion_weights(l, d, p).lidar;
    EXPECT_LE(wl, last);
    last = wl;
  }
  // One sensor without points: the other gets 1; a missing sigma of an available sensor is an error.
  d.available = false;
  EXPECT_EQ(cf::compute_fusion_weights(l, d, p).fusion_case, cf::FusionCase::kLidarOnly);
  d.available = true;
  d.object_sigma_m = NAN;
  EXPECT_THROW(cf::compute_fusion_weights(l, d, p), std::invalid_argument);
}

/// Many frames of a standing rig seeing two leaves: leaf A's LiDAR reads 3 cm long on every frame (a biased
/// laser, a scan line across its near edge) while its depth camera is right on average; leaf B's LiDAR is
/// unbiased (2 mm) and its depth camera off by the correlated error its model predicts, redrawn every frame.
/// Each sensor's error of the object's mean is known per frame, so the fused mean's error is scored without
/// ranging: object_noise_model must beat both sensors, keep A close to its depth camera and pull B towards
/// its LiDAR.
TEST(FrameFusion, ObjectNoiseModelBeatsBothSensorsOnABiasedLidarAndANoisyDepth) {
  cf::MotionFusionParams p;
  p.mode = "object_noise_model";
  cf::FrameFusion fusion(p);
  std::mt19937 rng(11);
  std::normal_distribution<double> unit(0.0, 1.0);
  const Eigen::Vector3d centre_a(0.15, 0.0, 1.0), centre_b(-0.15, 0.0, 1.2);
  // 12 LiDAR / 200 depth points on a 8 x 6 cm leaf, all moved by `along_m` along the viewing direction.
  auto leaf = [&](const Eigen::Vector3d& c, double along_m, int n) {
    Points out;
    const Eigen::Vector3d u = c.normalized();
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d q(c.x() + 0.04 * (i % 7 - 3) / 3.0, c.y() + 0.03 * (i / 7 % 5 - 2) / 2.0, c.z());
      out.push_back(q + along_m * u);
    }
    return out;
  };
  const double sigma_da = cf::depth_object_sigma_m(leaf(centre_a, 0.0, 200), p);
  const double sigma_db = cf::depth_object_sigma_m(leaf(centre_b, 0.0, 200), p);
  ASSERT_GT(sigma_db, 0.005);  // the model's error of B's depth mean, well above B's LiDAR's 2 mm
  double err_f = 0, err_l = 0, err_d = 0, err_fa = 0, err_da = 0, err_fb = 0, err_db = 0, w_b = 0;
  int scored = 0;
  for (int f = 0; f < 40; ++f) {
    const double la = 0.03, lb = 0.002 * unit(rng);
    const double da = sigma_da * unit(rng), db = sigma_db * unit(rng);
    cf::FusionFrame frame;
    frame.stamp_s = 0.1 * f;
    frame.objects.push_back({1, leaf(centre_a, la, 12), leaf(centre_a, da, 200)});
    frame.objects.push_back({2, leaf(centre_b, lb, 12), leaf(centre_b, db, 200)});
    const cf::FrameFusionResult r = fusion.process(frame);
    ASSERT_EQ(r.objects.size(), 2u);
    EXPECT_EQ(r.objects[0].track, 1u);
    EXPECT_EQ(r.objects[1].track, 2u);
    if (f + 1 < p.history_min_frames) continue;  // the LiDAR's sigma is still the per-point model
    const cf::FusionWeights& wa = r.objects[0].weights;
    const cf::FusionWeights& wb = r.objects[1].weights;
    EXPECT_LT(wa.lidar, 0.1) << "frame " << f << ": leaf A's LiDAR is 3 cm off every frame";
    const double fa = wa.lidar * la + wa.depth * da, fb = wb.lidar * lb + wb.depth * db;
    err_f += std::abs(fa) + std::abs(fb);
    err_l += std::abs(la) + std::abs(lb);
    err_d += std::abs(da) + std::abs(db);
    err_fa += std::abs(fa);
    err_da += std::abs(da);
    err_fb += std::abs(fb);
    err_db += std::abs(db);
    w_b += wb.lidar;
    ++scored;
  }
  ASSERT_GT(scored, 30);
  std::printf("mean |error| [mm] fused %.2f, LiDAR %.2f, depth %.2f; A fused %.2f depth %.2f; B fused %.2f depth %.2f, "
              "B's mean LiDAR weight %.2f\n",
              500 * err_f / scored, 500 * err_l / scored, 500 * err_d / scored, 1000 * err_fa / scored,
              1000 * err_da / scored, 1000 * err_fb / scored, 1000 * err_db / scored, w_b / scored);
  EXPECT_LT(err_f, err_l);
  EXPECT_LT(err_f, err_d);
  EXPECT_LT(err_fa, 0.3 * 0.03 * scored);  // A: far from its LiDAR's 3 cm
  EXPECT_LT(err_fb, 0.7 * err_db);         // B: well below its depth camera's error
  EXPECT_GT(w_b / scored, 0.3);
}

}  // namespace
