// FrameFusion (motion_fusion.hpp): two frames of a constructed scene seen from a rig that moved by a known
// T_prev_curr; the gyro samples integrate to the same rotation. Registration per sensor must recover the motion,
// the rotation errors must follow the sensors' noise, the weights the rule of the mode, and every degenerate
// case (first frame, time going back, a gap, no gyro, an object seen by one sensor, NaN points) its written
// state.
#include <cmath>
#include <cstddef>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "cornfusion/fusion/motion_fusion.hpp"

namespace {

namespace cf = cornfusion::fusion;
using Points = std::vector<Eigen::Vector3d>;
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

/// The rig's frame F is a camera optical frame (z forward, x right, y down); the IMU's axes are base_link's
/// (x forward, y left, z up): R_F_imu maps them.
Eigen::Matrix3d R_frame_imu() {
  Eigen::Matrix3d R;
  R << 0, -1, 0,  //
      0, 0, -1,   //
      1, 0, 0;
  return R;
}

/// The motion of the rig between the frames, in F: 2 cm forward, 1 cm right, yaw 1.5 deg to the left
/// (about -y of F = up), roll 0.5 deg.
Eigen::Isometry3d motion() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(1.5 * kDeg, -Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(0.5 * kDeg, Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.01, 0.0, 0.02);
  return T;
}

/// A curved, tilted leaf-like patch centred at c (F), nu x nv samples over a half-size h.
Points patch(const Eigen::Vector3d& c, double h, int nu, int nv, double tilt) {
  Points out;
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      const double u = -h + 2 * h * i / (nu - 1), v = -h + 2 * h * j / (nv - 1);
      out.emplace_back(c.x() + u, c.y() + v, c.z() + 2.0 * u * u + tilt * v + 0.5 * u * v);
    }
  }
  return out;
}

/// The scene of the previous frame: three leaves and a stalk ahead, LiDAR sparse (lines), depth dense.
struct Scene {
  std::vector<Points> lidar, depth;
};

Scene scene() {
  Scene s;
  const Eigen::Vector3d centres[4] = {{-0.25, 0.05, 0.8}, {0.2, -0.05, 1.0}, {0.05, 0.15, 1.3}, {0.35, 0.0, 1.2}};
  const double tilts[4] = {0.6, -0.8, 1.2, 0.3};
  for (int k = 0; k < 4; ++k) {
    s.lidar.push_back(patch(centres[k], 0.1, 30, 4, tilts[k]));
    s.depth.push_back(patch(centres[k], 0.1, 25, 25, tilts[k]));
  }
  return s;
}

Points moved(const Points& prev, const Eigen::Isometry3d& T_prev_curr) {
  Points out;
  const Eigen::Isometry3d inv = T_prev_curr.inverse();
  for (const auto& p : prev) out.push_back(inv * p);
  return out;
}

/// Gyro samples (IMU frame) at 200 Hz over [t0 - 0.02, t1 + 0.02] turning by the motion's rotation.
std::vector<cf::GyroSample> gyro(double t0, double t1, const Eigen::Matrix3d& R_F) {
  const Eigen::AngleAxisd aa(R_frame_imu().transpose() * R_F * R_frame_imu());
  const Eigen::Vector3d omega = aa.angle() * aa.axis() / (t1 - t0);
  std::vector<cf::GyroSample> out;
  for (double t = t0 - 0.02; t <= t1 + 0.02 + 1e-9; t += 0.005) out.push_back({t, omega});
  return out;
}

cf::FusionFrame frame(double t, const Scene& prev, const Eigen::Isometry3d& T, bool with_gyro, double t_prev) {
  cf::FusionFrame f;
  f.stamp_s = t;
  for (std::size_t k = 0; k < prev.lidar.size(); ++k) {
    cf::FusionObject o;
    o.id = static_cast<uint32_t>(10 + k);
    o.lidar_m = moved(prev.lidar[k], T);
    o.depth_m = moved(prev.depth[k], T);
    f.objects.push_back(o);
  }
  if (with_gyro) f.gyro = gyro(t_prev, t, T.linear());
  f.imu_extrinsics_known = true;
  f.R_frame_imu = R_frame_imu();
  return f;
}

cf::MotionFusionParams params(const char* mode = "inverse_error") {
  cf::MotionFusionParams p;
  p.mode = mode;
  p.resolution_m = 0.1;
  p.min_points_per_voxel = 6;
  return p;
}

double angle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

void add_noise(cf::FusionFrame& f, double sigma, uint32_t seed, bool lidar) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, sigma);
  for (auto& o : f.objects) {
    for (auto& p : lidar ? o.lidar_m : o.depth_m) p += Eigen::Vector3d(n(rng), n(rng), n(rng));
  }
}

TEST(FrameFusion, FirstFrameHasNoRegistrationAndNoWeights) {
  cf::FrameFusion ff(params());
  const Scene s = scene();
  const auto r = ff.process(frame(10.0, s, Eigen::Isometry3d::Identity(), true, 9.9));
  EXPECT_FALSE(r.has_previous);
  EXPECT_EQ(r.lidar.state, cf::SensorState::kNoPrevious);
  EXPECT_EQ(r.depth.state, cf::SensorState::kNoPrevious);
  EXPECT_FALSE(r.lidar.registration);
  EXPECT_EQ(r.frame_weights.fusion_case, cf::FusionCase::kNone);
  EXPECT_EQ(r.motion_state, cf::MotionState::kMissing);
  ASSERT_EQ(r.objects.size(), 4u);
  // The fused cloud still carries every object, its points sharing the weight equally.
  std::map<uint32_t, double> sum;
  for (const auto& p : r.fused_cloud) sum[p.object_id] += p.weight;
  ASSERT_EQ(sum.size(), 4u);
  for (const auto& [id, w] : sum) EXPECT_NEAR(w, 1.0, 1e-9) << id;
}

TEST(FrameFusion, RecoversTheMotionWithBothSensorsAndAgreesWithTheGyro) {
  cf::FrameFusion ff(params());
  const Scene s = scene();
  const Eigen::Isometry3d T = motion();
  ff.process(frame(10.0, s, Eigen::Isometry3d::Identity(), false, 9.9));
  const auto r = ff.process(frame(10.1, s, T, true, 10.0));
  ASSERT_TRUE(r.has_previous);
  EXPECT_DOUBLE_EQ(r.previous_stamp_s, 10.0);
  ASSERT_TRUE(r.gyro);
  EXPECT_EQ(r.gyro->status, cf::GyroStatus::kOk);
  // The gyro in F is the motion's rotation (constant rate: the integration is exact to rounding).
  EXPECT_LT(angle(r.q_imu_in_frame.toRotationMatrix().transpose() * T.linear()), 1e-9);
  for (const auto* sensor : {&r.lidar, &r.depth}) {
    ASSERT_TRUE(sensor->registration);
    EXPECT_EQ(sensor->state, cf::SensorState::kAvailable) << cf::to_string(sensor->registration->status);
    const Eigen::Isometry3d& E = sensor->registration->T_target_source;
    // Noise-free points on smooth surfaces: NDT's Gaussians bias the optimum slightly; 2 mm / 0.1 deg.
    EXPECT_LT((E.translation() - T.translation()).norm(), 2e-3);
    EXPECT_LT(angle(E.linear().transpose() * T.linear()), 0.1 * kDeg);
    EXPECT_LT(sensor->rotation_error_rad, 0.1 * kDeg);
    EXPECT_NEAR(sensor->rotation_error_vector_rad.norm(), sensor->rotation_error_rad, 1e-9);
  }
  EXPECT_EQ(r.lidar.num_points, 4u * 120u);
  EXPECT_LT(r.depth.num_points, 4u * 625u);  // downsampled at 1 cm
  EXPECT_NEAR(r.frame_weights.lidar + r.frame_weights.depth, 1.0, 1e-12);
  EXPECT_EQ(r.motion_state, cf::MotionState::kRegistered);
  EXPECT_LT((r.motion.translation() - T.translation()).norm(), 2e-3);
  EXPECT_LT(angle(r.motion.linear().transpose() * T.linear()), 1e-9);  // the gyro's rotation
  for (const auto& o : r.objects) EXPECT_EQ(o.weights.fusion_case, cf::FusionCase::kBoth);
}

TEST(FrameFusion, TheNoisierSensorDisagreesMoreWithTheGyroAndGetsLessWeight) {
  const Scene s = scene();
  const Eigen::Isometry3d T = motion();
  for (const bool noisy_depth : {true, false}) {
    SCOPED_TRACE(noisy_depth ? "noisy depth" : "noisy LiDAR");
    for (const char* mode : {"inverse_error", "paper_literal"}) {
      SCOPED_TRACE(mode);
      cf::FrameFusion ff(params(mode));
      ff.process(frame(10.0, s, Eigen::Isometry3d::Identity(), false, 9.9));
      auto f = frame(10.1, s, T, true, 10.0);
      add_noise(f, 0.01, 7, /*lidar=*/!noisy_depth);
      const auto r = ff.process(f);
      ASSERT_EQ(r.lidar.state, cf::SensorState::kAvailable);
      ASSERT_EQ(r.depth.state, cf::SensorState::kAvailable);
      const double e_noisy = noisy_depth ? r.depth.rotation_error_rad : r.lidar.rotation_error_rad;
      const double e_clean = noisy_depth ? r.lidar.rotation_error_rad : r.depth.rotation_error_rad;
      EXPECT_GT(e_noisy, 3 * e_clean);
      const double w_noisy = noisy_depth ? r.frame_weights.depth : r.frame_weights.lidar;
      // inverse_error: w = e_other / (e_L + e_D); the paper's eq. 19 gives the noisy sensor e_self / (...).
      const double expected = std::string(mode) == "inverse_error" ? e_clean / (e_noisy + e_clean)
                                                                   : e_noisy / (e_noisy + e_clean);
      EXPECT_NEAR(w_noisy, expected, 1e-12);
      if (std::string(mode) == "inverse_error") {
        EXPECT_LT(w_noisy, 0.25);
      } else {
        EXPECT_GT(w_noisy, 0.75);
      }
    }
  }
}

TEST(FrameFusion, ErrorWindowWeighsByTheMeanErrorOfTheLastFrames) {
  // Noisy LiDAR in frames 1 and 3, noisy depth in frame 2: with a window of 2 the weights of frame 3 come
  // from the means of frames 2-3 per sensor; a window of 1 is this frame's error (the paper's weights).
  const Scene s = scene();
  const Eigen::Isometry3d T = motion();
  for (const int window : {1, 2}) {
    SCOPED_TRACE(window);
    auto p = params();
    p.error_window_frames = window;
    cf::FrameFusion ff(p);
    cf::FrameFusionResult r;
    std::vector<double> e_l, e_d;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    ff.process(frame(10.0, s, pose, false, 9.9));
    for (int k = 1; k <= 3; ++k) {
      Scene base = s;
      for (auto& o : base.lidar) o = moved(o, pose);
      for (auto& o : base.depth) o = moved(o, pose);
      auto f = frame(10.0 + 0.1 * k, base, T, true, 10.0 + 0.1 * (k - 1));
      pose = pose * T;
      SCOPED_TRACE(k);
      add_noise(f, 0.004, 7u, /*lidar=*/k != 2);
      r = ff.process(f);
      ASSERT_EQ(r.lidar.state, cf::SensorState::kAvailable);
      ASSERT_EQ(r.depth.state, cf::SensorState::kAvailable);
      e_l.push_back(r.lidar.rotation_error_rad);
      e_d.push_back(r.depth.rotation_error_rad);
    }
    const double el = window == 1 ? e_l[2] : 0.5 * (e_l[1] + e_l[2]);
    const double ed = window == 1 ? e_d[2] : 0.5 * (e_d[1] + e_d[2]);
    EXPECT_NEAR(r.lidar.weight_error_rad, el, 1e-15);
    EXPECT_NEAR(r.depth.weight_error_rad, ed, 1e-15);
    EXPECT_NEAR(r.frame_weights.lidar, ed / (el + ed), 1e-12);
    EXPECT_DOUBLE_EQ(r.objects.front().weights.lidar, r.frame_weights.lidar);
  }
  // A time reset forgets the window: the next registered frame's weight error is its own.
  auto p = params();
  p.error_window_frames = 5;
  cf::FrameFusion ff(p);
  ff.process(frame(10.0, s, Eigen::Isometry3d::Identity(), false, 9.9));
  auto noisy = frame(10.1, s, T, true, 10.0);
  add_noise(noisy, 0.004, 7, true);
  ff.process(noisy);
  ff.process(frame(5.0, s, Eigen::Isometry3d::Identity(), false, 4.9));  // time going back
  const auto r = ff.process(frame(5.1, s, T, true, 5.0));
  ASSERT_EQ(r.lidar.state, cf::SensorState::kAvailable);
  EXPECT_DOUBLE_EQ(r.lidar.weight_error_rad, r.lidar.rotation_error_rad);
}

TEST(FrameFusion, NoiseModelWeighsByRangeAndAgreement) {
  const Scene s = scene();
  cf::FrameFusion ff(params("noise_model"));
  ff.process(frame(10.0, s, Eigen::Isometry3d::Identity(), false, 9.9));
  const auto r = ff.process(frame(10.1, s, motion(), true, 10.0));
  ASSERT_EQ(r.objects.size(), 4u);
  // Both agree with the gyro (errors << agreement scale): the range models decide. At 0.8-1.3 m the depth
  // sigma k z^2 (3-8.5 mm) is below the LiDAR's far sigma (2 cm): depth weighs more, less so farther away.
  std::vector<double> w;
  for (const auto& o : r.objects) {
    EXPECT_EQ(o.weights.fusion_case, cf::FusionCase::kBoth);
    EXPECT_LT(o.weights.lidar, 0.5);
    w.push_back(o.weights.lidar);
  }
  EXPECT_LT(w[0], w[1]);  // 0.8 m < 1.0 m
  EXPECT_LT(w[1], w[2]);  // 1.0 m < 1.3 m
}

TEST(FrameFusion, AnObjectSeenByOneSensorUsesThatSensorOnly) {
  const Scene s = scene();
  cf::FrameFusion ff(params());
  ff.process(frame(10.0, s, Eigen::Isometry3d::Identity(), false, 9.9));
  auto f = frame(10.1, s, motion(), true, 10.0);
  f.objects[1].lidar_m.clear();
  f.objects[2].depth_m.clear();
  const auto r = ff.process(f);
  EXPECT_EQ(r.objects[1].weights.fusion_case, cf::FusionCase::kDepthOnly);
  EXPECT_EQ(r.objects[1].weights.depth, 1.0);
  EXPECT_EQ(r.objects[2].weights.fusion_case, cf::FusionCase::kLidarOnly);
  EXPECT_EQ(r.objects[2].weights.lidar, 1.0);
  EXPECT_EQ(r.objects[0].weights.fusion_case, cf::FusionCase::kBoth);
  std::map<uint32_t, double> sum;
  for (const auto& p : r.fused_cloud) {
    sum[p.object_id] += p.weight;
    if (p.object_id == 11) {
      EXPECT_EQ(p.sensor, 1);
    }
    if (p.object_id == 12) {
      EXPECT_EQ(p.sensor, 0);
    }
  }
  for (const auto& [id, w] : sum) EXPECT_NEAR(w, 1.0, 1e-9) << id;
}

TEST(FrameFusion, WithoutGyroTheRegistrationsGiveTheMotionButNoWeights) {
  const Scene s = scene();
  cf::FrameFusion ff(params());
  ff.process(frame(10.0, s, Eigen::Isometry3d::Identity(), false, 9.9));
  const auto r = ff.process(frame(10.1, s, motion(), false, 10.0));
  EXPECT_FALSE(r.gyro);
  EXPECT_EQ(r.lidar.state, cf::SensorState::kNoGyro);
  EXPECT_EQ(r.depth.state, cf::SensorState::kNoGyro);
  EXPECT_TRUE(std::isnan(r.lidar.rotation_error_rad));
  EXPECT_EQ(r.frame_weights.fusion_case, cf::FusionCase::kNone);
  EXPECT_EQ(r.motion_state, cf::MotionState::kRegistered);
  EXPECT_LT((r.motion.translation() - motion().translation()).norm(), 2e-3);
  EXPECT_LT(angle(r.motion.linear().transpose() * motion().linear()), 0.1 * kDeg);
}

TEST(FrameFusion, TimeGoingBackResetsAndAGapSkipsTheRegistration) {
  const Scene s = scene();
  cf::FrameFusion ff(params());
  ff.process(frame(10.0, s, Eigen::Isometry3d::Identity(), false, 9.9));
  const auto back = ff.process(frame(9.5, s, motion(), true, 9.4));
  EXPECT_TRUE(back.time_reset);
  EXPECT_FALSE(back.has_previous);
  EXPECT_EQ(back.lidar.state, cf::SensorState::kNoPrevious);
  // The reset frame is the new previous one: the next frame registers against it.
  const auto next = ff.process(frame(9.6, s, motion(), true, 9.5));
  EXPECT_TRUE(next.has_previous);
  EXPECT_EQ(next.depth.state, cf::SensorState::kAvailable);
  const auto late = ff.process(frame(9.6 + 1.5, s, motion(), true, 9.6));
  EXPECT_TRUE(late.gap);
  EXPECT_FALSE(late.has_previous);
  EXPECT_EQ(late.lidar.state, cf::SensorState::kNoPrevious);
  EXPECT_EQ(late.motion_state, cf::MotionState::kMissing);
}

TEST(FrameFusion, MissingPointsAndNonFiniteInput) {
  const Scene s = scene();
  cf::FrameFusion ff(params());
  auto f0 = frame(10.0, s, Eigen::Isometry3d::Identity(), false, 9.9);
  for (auto& o : f0.objects) o.lidar_m.clear();  // no LiDAR points in the previous frame
  ff.process(f0);
  auto f1 = frame(10.1, s, motion(), true, 10.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  f1.objects[0].lidar_m.push_back({nan, 0, 1});
  f1.objects[0].depth_m.push_back({0, std::numeric_limits<double>::infinity(), 1});
  const auto r = ff.process(f1);
  EXPECT_EQ(r.num_non_finite_points, 2u);
  EXPECT_EQ(r.lidar.state, cf::SensorState::kMissing);
  EXPECT_EQ(r.depth.state, cf::SensorState::kAvailable);
  EXPECT_EQ(r.frame_weights.fusion_case, cf::FusionCase::kDepthOnly);
  for (const auto& p : r.fused_cloud) EXPECT_TRUE(p.point_m.allFinite());
  // Too few points for a registration: a failed state, not an exception.
  cf::FrameFusion few(params());
  cf::FusionFrame tiny;
  tiny.stamp_s = 1.0;
  tiny.objects.push_back({1, {{0, 0, 1}, {0.01, 0, 1}}, {{0, 0, 1}}});
  few.process(tiny);
  tiny.stamp_s = 1.1;
  const auto rt = few.process(tiny);
  EXPECT_EQ(rt.lidar.state, cf::SensorState::kFailed);
  ASSERT_TRUE(rt.lidar.registration);
  EXPECT_EQ(rt.lidar.registration->status, cf::RegistrationStatus::kTooFewPoints);
  EXPECT_EQ(rt.motion_state, cf::MotionState::kMissing);
}

TEST(FrameFusion, InvalidParametersAreRefused) {
  auto p = params();
  p.depth_voxel_m = 0.0;
  EXPECT_THROW(cf::FrameFusion{p}, std::invalid_argument);
  p = params();
  p.initial_guess = "zero";
  EXPECT_THROW(cf::FrameFusion{p}, std::invalid_argument);
  p = params();
  p.mode = "best";
  EXPECT_THROW(cf::FrameFusion{p}, std::invalid_argument);
  p = params();
  p.gyro_bias_rad_s = {0.0};
  EXPECT_THROW(cf::FrameFusion{p}, std::invalid_argument);
}

}  // namespace
