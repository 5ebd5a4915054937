// Sensor models of the simulator (cornfusion_sim_sensors), measured against their own specs on
// analytic scenes. Tolerances come from the models and the sample counts (5 standard errors unless
// stated), never from a rerun that happened to pass.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "analytic_scene.hpp"
#include "cornfusion/sim/camera.hpp"
#include "cornfusion/sim/imu.hpp"
#include "cornfusion/sim/lidar.hpp"
#include "cornfusion/sim/rig.hpp"
#include "cornfusion/sim/trajectory.hpp"

namespace cs = cornfusion::sim;
using cs::test::AnalyticScene;

namespace {

constexpr double kPi = 3.14159265358979323846;
double deg(double d) { return d * kPi / 180.0; }

/// Sample moments; se_std() is the standard error of the sample standard deviation from the
/// sample's own fourth moment (sigma / sqrt(2n) for a Gaussian).
struct Moments {
  double n = 0.0, mean = 0.0, var = 0.0, m4 = 0.0;
  double std() const { return std::sqrt(var); }
  double se_std() const { return std::sqrt(std::max(0.0, m4 - var * var) / n) / (2.0 * std::sqrt(var)); }
  double se_mean() const { return std::sqrt(var / n); }
};
Moments moments(const std::vector<double>& x) {
  Moments m;
  m.n = static_cast<double>(x.size());
  m.mean = std::accumulate(x.begin(), x.end(), 0.0) / m.n;
  for (double v : x) {
    const double d = v - m.mean;
    m.var += d * d;
    m.m4 += d * d * d * d;
  }
  m.var /= m.n - 1.0;
  m.m4 /= m.n;
  return m;
}

/// |observed - expected| of a count of independent Bernoulli trials, in standard deviations.
double binomial_z(double observed, double expected, double variance) {
  return std::fabs(observed - expected) / std::sqrt(std::max(variance, 1e-12));
}

cs::CameraParams quiet_camera() {
  cs::CameraParams p;
  p.color_noise_std = 0.0;
  return p;
}

cs::Illumination no_shadows() {
  cs::Illumination l;
  l.cast_shadows = false;
  return l;
}

/// A fronto-parallel wall at optical depth z (the camera sits at the world origin, optical = world).
AnalyticScene wall_at(double z_m) {
  AnalyticScene s;
  s.shapes.push_back(cs::test::plane({0.0, 0.0, z_m}, {0.0, 0.0, -1.0}, 1, 0));
  return s;
}

double srgb_to_linear(double dn) {
  const double c = dn / 255.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

}  // namespace

// ================================================================================================
// Rig
// ================================================================================================

TEST(SimRig, FramesFollowRep103AndCameraIsBelowLidarPitchedDown) {
  cs::RigParams p;
  p.camera_pitch_down_deg = 10.0;
  const cs::Extrinsics e = cs::make_extrinsics(p);
  const Eigen::Matrix3d R = e.T_base_camera_optical.linear();
  // Optical z looks forward and down by the pitch, optical x to the right (-y), y down-ish.
  EXPECT_NEAR(R.col(2).x(), std::cos(deg(10.0)), 1e-12);
  EXPECT_NEAR(R.col(2).z(), -std::sin(deg(10.0)), 1e-12);
  EXPECT_NEAR(R.col(0).y(), -1.0, 1e-12);
  EXPECT_LT(R.col(1).z(), -0.9);
  EXPECT_GT(e.T_base_lidar.translation().z(), e.T_base_camera_optical.translation().z());
  // LiDAR -> optical agrees with the chain through base_link.
  EXPECT_TRUE((e.T_base_camera_optical * e.T_camera_optical_lidar).isApprox(e.T_base_lidar, 1e-12));
  // A point 1 m ahead of the LiDAR at its height lands in front of the camera (z > 0), above its axis (y < 0).
  const Eigen::Vector3d p_opt = e.T_camera_optical_lidar * Eigen::Vector3d(1.0, 0.0, 0.0);
  EXPECT_GT(p_opt.z(), 0.5);
  EXPECT_LT(p_opt.y(), 0.0);
}

TEST(SimRig, RejectsBadAngles) {
  cs::RigParams p;
  p.camera_pitch_down_deg = 95.0;
  try {
    (void)cs::make_extrinsics(p);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("camera_pitch_down_deg"), std::string::npos) << e.what();
  }
}

// ================================================================================================
// Camera: intrinsics
// ================================================================================================

TEST(SimCamera, IntrinsicsSpanTheFieldOfView) {
  const cs::PinholeIntrinsics k = cs::pinhole_from_fov(640, 480, 69.4, 42.5);
  EXPECT_NEAR(k.fx_px, 320.0 / std::tan(deg(34.7)), 1e-9);
  EXPECT_NEAR(k.fy_px, 240.0 / std::tan(deg(21.25)), 1e-9);
  EXPECT_DOUBLE_EQ(k.cx_px, 319.5);
  EXPECT_DOUBLE_EQ(k.cy_px, 239.5);
  // The outer edge of pixel 0 (u = -0.5) is at half the FOV.
  EXPECT_NEAR(std::atan((-0.5 - k.cx_px) / k.fx_px), -deg(34.7), 1e-12);
}

TEST(SimCamera, RejectsFovAtOrAbove180) {
  cs::CameraParams p;
  p.hfov_deg = 180.0;
  try {
    cs::RgbdCamera cam(p);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("hfov_deg"), std::string::npos) << e.what();
  }
  p = cs::CameraParams{};
  p.vfov_deg = 200.0;
  EXPECT_THROW(cs::RgbdCamera{p}, std::invalid_argument);
  p = cs::CameraParams{};
  p.depth.rms_k_per_m = -0.001;
  try {
    cs::RgbdCamera cam(p);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rms_k_per_m"), std::string::npos) << e.what();
  }
  p = cs::CameraParams{};
  p.depth.flying_pixel_probability = 1.5;
  EXPECT_THROW(cs::RgbdCamera{p}, std::invalid_argument);
}

// ================================================================================================
// Camera: depth error model
// ================================================================================================

class SimDepthNoise : public ::testing::TestWithParam<double> {};

// The measured RMS error on a flat wall matches sigma = k z^2 (plus the 1 mm quantisation's 1/12 mm^2)
// within 5 standard errors of the sample standard deviation; the hole rate matches p0 + p2 z^2.
TEST_P(SimDepthNoise, FlatWallErrorStdMatchesKZSquared) {
  const double z = GetParam();
  cs::CameraParams p = quiet_camera();
  p.depth.correlated_fraction = 0.0;  // independent pixels: the sample statistics below assume them
  const cs::RgbdCamera cam(p);
  std::mt19937_64 rng(42);
  const cs::RgbdFrame f = cam.render(wall_at(z), Eigen::Isometry3d::Identity(), no_shadows(), rng);

  std::vector<double> err_mm;
  std::size_t holes = 0;
  for (int v = 0; v < f.depth_mm.rows; ++v) {
    for (int u = 0; u < f.depth_mm.cols; ++u) {
      const uint16_t d = f.depth_mm.at<uint16_t>(v, u);
      if (d == 0) {
        ++holes;
      } else {
        err_mm.push_back(static_cast<double>(d) - 1000.0 * z);
      }
    }
  }
  const Moments m = moments(err_mm);
  const double sigma_mm = 1000.0 * p.depth.rms_k_per_m * z * z;
  ASSERT_DOUBLE_EQ(cs::depth_noise_sigma_m(p.depth, z) * 1000.0, sigma_mm);
  const double expected_std = std::sqrt(sigma_mm * sigma_mm + 1.0 / 12.0);
  EXPECT_NEAR(m.std(), expected_std, 5.0 * m.se_std()) << "z " << z << " n " << m.n;
  EXPECT_NEAR(m.mean, 0.0, 5.0 * m.se_mean());
  // Holes: every pixel meets the wall at < 40 deg incidence, below the grazing threshold.
  const double n = static_cast<double>(f.depth_mm.total());
  const double p_hole = p.depth.dropout_base + p.depth.dropout_per_m2 * z * z;
  EXPECT_LT(binomial_z(static_cast<double>(holes), n * p_hole, n * p_hole * (1.0 - p_hole)), 5.0)
      << holes << " holes, expected " << n * p_hole;
  // Ground truth is noise-free.
  EXPECT_NEAR(f.true_depth_m.at<float>(240, 320), z, 1e-5);
  EXPECT_EQ(f.instance_id.at<int32_t>(0, 0), 1);
}

INSTANTIATE_TEST_SUITE_P(Distances, SimDepthNoise, ::testing::Values(0.5, 1.0, 2.0));

// The correlated part (correlated_fraction of the variance, a smooth field of correlation_px cells, new every
// frame): every pixel keeps sigma = k z^2, but the mean over a 64 x 64 patch no longer averages the error away.
TEST(SimDepthNoiseCorrelated, KeepsThePixelRmsAndDoesNotAverageOutOverAPatch) {
  const double z = 1.0;
  const double sigma_mm = 1000.0 * cs::CameraParams{}.depth.rms_k_per_m * z * z;
  for (const double fraction : {0.0, 0.5}) {
    SCOPED_TRACE(fraction);
    cs::CameraParams p = quiet_camera();
    p.depth.correlated_fraction = fraction;
    const cs::RgbdCamera cam(p);
    std::mt19937_64 rng(7);
    std::vector<double> err_mm, patch_mean_mm;
    for (int frame = 0; frame < 24; ++frame) {
      const cs::RgbdFrame f = cam.render(wall_at(z), Eigen::Isometry3d::Identity(), no_shadows(), rng);
      double patch = 0.0;
      int n_patch = 0;
      for (int v = 0; v < f.depth_mm.rows; ++v) {
        for (int u = 0; u < f.depth_mm.cols; ++u) {
          const uint16_t d = f.depth_mm.at<uint16_t>(v, u);
          if (d == 0) continue;
          const double e = static_cast<double>(d) - 1000.0 * z;
          err_mm.push_back(e);
          if (v >= 208 && v < 272 && u >= 288 && u < 352) {
            patch += e;
            ++n_patch;
          }
        }
      }
      patch_mean_mm.push_back(patch / n_patch);
    }
    // Per pixel: sigma (and the 1 mm quantisation); 24 frames of ~300 independent cells: 3 % is > 5 standard
    // errors of the std estimate.
    EXPECT_NEAR(moments(err_mm).std(), std::sqrt(sigma_mm * sigma_mm + 1.0 / 12.0), 0.03 * sigma_mm);
    // Patch means over the frames: white noise alone averages to sigma / 64 (0.016 sigma); the field (variance
    // fraction * sigma^2; its average over the patch's 2 x 2 cells keeps about half of its std, ~0.35 sigma, and
    // 24 frames estimate that within +-15 %) does not.
    const double patch_std = moments(patch_mean_mm).std();
    if (fraction == 0.0) {
      EXPECT_LT(patch_std, 0.05 * sigma_mm);
    } else {
      EXPECT_GT(patch_std, 0.15 * sigma_mm);
      EXPECT_LT(patch_std, std::sqrt(fraction) * sigma_mm * 1.5);
    }
  }
}

TEST(SimDepthNoiseNear, InvalidBelowMinimumRange) {
  const cs::CameraParams p = quiet_camera();
  const cs::RgbdCamera cam(p);
  std::mt19937_64 rng(1);
  const cs::RgbdFrame f = cam.render(wall_at(0.29), Eigen::Isometry3d::Identity(), no_shadows(), rng);
  EXPECT_EQ(cv::countNonZero(f.depth_mm), 0);
  EXPECT_EQ(cv::countNonZero(f.instance_id), f.instance_id.rows * f.instance_id.cols);  // truth still there
}

TEST(SimDepthNoiseNear, ErrorGrowsSharplyNearTheLimit) {
  cs::CameraParams p = quiet_camera();
  p.depth.correlated_fraction = 0.0;  // independent pixels: the sample statistics below assume them
  const cs::RgbdCamera cam(p);
  const double z = 0.32;
  std::mt19937_64 rng(3);
  const cs::RgbdFrame f = cam.render(wall_at(z), Eigen::Isometry3d::Identity(), no_shadows(), rng);
  std::vector<double> err_mm;
  for (int v = 0; v < f.depth_mm.rows; ++v) {
    for (int u = 0; u < f.depth_mm.cols; ++u) {
      const uint16_t d = f.depth_mm.at<uint16_t>(v, u);
      if (d != 0) err_mm.push_back(static_cast<double>(d) - 1000.0 * z);
    }
  }
  const Moments m = moments(err_mm);
  const double model_mm = 1000.0 * cs::depth_noise_sigma_m(p.depth, z);
  const double far_law_mm = 1000.0 * p.depth.rms_k_per_m * z * z;
  EXPECT_NEAR(m.std(), std::sqrt(model_mm * model_mm + 1.0 / 12.0), 5.0 * m.se_std());
  EXPECT_GT(m.std(), 4.0 * far_law_mm);
  // The model's growth is monotone towards the limit.
  EXPECT_GT(cs::depth_noise_sigma_m(p.depth, 0.301), cs::depth_noise_sigma_m(p.depth, 0.35));
  EXPECT_DOUBLE_EQ(cs::depth_noise_sigma_m(p.depth, 0.29), 0.0);
}

namespace {
/// Pearson correlation of (x, y) pairs, accumulated.
struct Pairs {
  double n = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0;
  void add(double x, double y) {
    n += 1.0;
    sx += x;
    sy += y;
    sxx += x * x;
    syy += y * y;
    sxy += x * y;
  }
  double rho() const {
    const double cxy = sxy / n - sx / n * sy / n, cxx = sxx / n - sx / n * sx / n, cyy = syy / n - sy / n * sy / n;
    return cxy / std::sqrt(cxx * cyy);
  }
};
}  // namespace

// Each pixel's draws are its own (the depth pass takes them row by row, apart from the per-pixel arithmetic):
// with independent pixels (no correlated field) the errors of horizontal and vertical neighbours are
// uncorrelated, so are the errors of one pixel in two frames, and holes are no more likely next to a hole.
TEST(SimDepthNoise, DrawsAreIndependentBetweenPixelsAndFrames) {
  cs::CameraParams p = quiet_camera();
  p.depth.correlated_fraction = 0.0;
  p.depth.dropout_base = 0.05;  // enough holes to count hole pairs
  const cs::RgbdCamera cam(p);
  std::mt19937_64 rng(3);
  const cs::RgbdFrame a = cam.render(wall_at(1.0), Eigen::Isometry3d::Identity(), no_shadows(), rng);
  const cs::RgbdFrame b = cam.render(wall_at(1.0), Eigen::Isometry3d::Identity(), no_shadows(), rng);
  auto err = [](const cs::RgbdFrame& f, int v, int u) { return static_cast<double>(f.depth_mm.at<uint16_t>(v, u)) - 1000.0; };
  auto hole = [](const cs::RgbdFrame& f, int v, int u) { return f.depth_mm.at<uint16_t>(v, u) == 0; };
  // Pearson correlation (Pairs) of pairs where both pixels have a depth.
  Pairs right, below, next_frame;
  double holes = 0.0, pixels = 0.0, hole_pairs = 0.0;
  for (int v = 0; v + 1 < a.depth_mm.rows; ++v) {
    for (int u = 0; u + 1 < a.depth_mm.cols; ++u) {
      pixels += 1.0;
      if (hole(a, v, u)) {
        holes += 1.0;
        hole_pairs += hole(a, v, u + 1) ? 1.0 : 0.0;
        continue;
      }
      if (!hole(a, v, u + 1)) right.add(err(a, v, u), err(a, v, u + 1));
      if (!hole(a, v + 1, u)) below.add(err(a, v, u), err(a, v + 1, u));
      if (!hole(b, v, u)) next_frame.add(err(a, v, u), err(b, v, u));
    }
  }
  // 5 standard errors of a correlation estimate (1 / sqrt(n)) over ~290k pairs: 0.0093.
  for (const Pairs* q : {&right, &below, &next_frame}) EXPECT_LT(std::fabs(q->rho()), 5.0 / std::sqrt(q->n)) << q->n;
  // Holes: the share of holes right of a hole is the hole rate (p0 + p2 z^2 = 0.054) within 5 standard errors.
  const double rate = holes / pixels;
  EXPECT_NEAR(rate, 0.054, 5.0 * std::sqrt(0.054 * 0.946 / pixels));
  EXPECT_LT(binomial_z(hole_pairs, holes * rate, holes * rate * (1.0 - rate)), 5.0) << hole_pairs << " of " << holes;
}

// Holes at grazing incidence: a wall tilted away from the camera; the hole count over the pixels
// with a valid true depth matches the sum of the model's per-pixel probabilities.
TEST(SimDepthNoiseHoles, GrazingDropoutMatchesModel) {
  cs::CameraParams p = quiet_camera();
  p.depth.edge_dropout_probability = 0.0;  // isolate the per-pixel dropout
  const cs::RgbdCamera cam(p);
  const cs::PinholeIntrinsics& k = cam.intrinsics();
  // Wall through (0, 0, 1) with its normal 75 deg away from the optical axis (tilted about x).
  const Eigen::Vector3d normal(0.0, std::sin(deg(75.0)), -std::cos(deg(75.0)));
  AnalyticScene scene;
  scene.shapes.push_back(cs::test::plane({0.0, 0.0, 1.0}, normal, 1, 0));
  std::mt19937_64 rng(11);
  const cs::RgbdFrame f = cam.render(scene, Eigen::Isometry3d::Identity(), no_shadows(), rng);
  double expected = 0.0, variance = 0.0, observed = 0.0, n = 0.0, above_80 = 0.0;
  for (int v = 0; v < f.depth_mm.rows; ++v) {
    for (int u = 0; u < f.depth_mm.cols; ++u) {
      const auto zt = static_cast<double>(f.true_depth_m.at<float>(v, u));
      if (!(zt >= p.depth.min_z_m && zt <= p.depth.max_z_m)) continue;
      const Eigen::Vector3d ray = Eigen::Vector3d((u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0).normalized();
      const double incidence = std::acos(std::fabs(ray.dot(normal)));
      const double ph = cs::depth_dropout_probability(p.depth, zt, incidence);
      if (incidence > deg(80.0)) above_80 += 1.0;
      expected += ph;
      variance += ph * (1.0 - ph);
      observed += f.depth_mm.at<uint16_t>(v, u) == 0 ? 1.0 : 0.0;
      n += 1.0;
    }
  }
  ASSERT_GT(above_80, 1000.0) << "the scene must exercise the grazing range";
  EXPECT_GT(expected / n, 0.1);
  EXPECT_LT(binomial_z(observed, expected, variance), 5.0) << observed << " vs " << expected << " of " << n;
}

// Flying pixels: a leaf plate at 1 m in front of a wall at 2 m, noise and holes off. Mixed depths
// appear only on the plate's border, in the expected share of the border pixels.
TEST(SimDepthNoiseEdges, FlyingPixelsOnlyAtDiscontinuities) {
  for (double prob : {0.0, 0.5}) {
    cs::CameraParams p = quiet_camera();
    p.depth.rms_k_per_m = 0.0;
    p.depth.dropout_base = 0.0;
    p.depth.dropout_per_m2 = 0.0;
    p.depth.flying_pixel_probability = prob;
    const cs::RgbdCamera cam(p);
    AnalyticScene scene;
    scene.shapes.push_back(cs::test::plane({0.0, 0.0, 2.0}, {0.0, 0.0, -1.0}, 1, 0));
    scene.shapes.push_back(cs::test::plate({0.0, 0.0, 1.0}, {0.0, 0.0, -1.0}, {1.0, 0.0, 0.0}, 0.2, 0.15, 2, 1));
    std::mt19937_64 rng(5);
    const cs::RgbdFrame f = cam.render(scene, Eigen::Isometry3d::Identity(), no_shadows(), rng);
    const cv::Mat& id = f.instance_id;
    double border = 0.0, mixed = 0.0, mixed_off_border = 0.0;
    for (int v = 0; v < id.rows; ++v) {
      for (int u = 0; u < id.cols; ++u) {
        bool on_border = false;
        const int du[4] = {-1, 1, 0, 0};
        const int dv[4] = {0, 0, -1, 1};
        for (int j = 0; j < 4; ++j) {
          const int uu = u + du[j], vv = v + dv[j];
          if (uu >= 0 && uu < id.cols && vv >= 0 && vv < id.rows && id.at<int32_t>(vv, uu) != id.at<int32_t>(v, u)) {
            on_border = true;
          }
        }
        const uint16_t d = f.depth_mm.at<uint16_t>(v, u);
        const bool is_mixed = d != 1000 && d != 2000;
        border += on_border ? 1.0 : 0.0;
        mixed += is_mixed ? 1.0 : 0.0;
        mixed_off_border += (is_mixed && !on_border) ? 1.0 : 0.0;
      }
    }
    EXPECT_EQ(mixed_off_border, 0.0);
    ASSERT_GT(border, 500.0);
    // A mixed depth rounds back to an end value with probability ~1 / 1000 (u < 0.0005 or > 0.9995).
    const double q = prob * (1.0 - 1e-3);
    EXPECT_LT(binomial_z(mixed, border * q, border * q * (1.0 - q) + 1.0), 5.0) << "p " << prob << " mixed " << mixed
                                                                                << " border " << border;
    // Instance / class images: the plate covers its projected rectangle.
    const cs::PinholeIntrinsics& k = cam.intrinsics();
    const double area = (2.0 * 0.2 * k.fx_px) * (2.0 * 0.15 * k.fy_px);
    const double perimeter = 2.0 * (2.0 * 0.2 * k.fx_px + 2.0 * 0.15 * k.fy_px);
    EXPECT_NEAR(static_cast<double>(cv::countNonZero(id == 2)), area, perimeter);
    EXPECT_EQ(f.object_class.at<uint8_t>(240, 320), 1);
    EXPECT_EQ(f.object_class.at<uint8_t>(5, 5), 0);
  }
}

// ================================================================================================
// Camera: colour
// ================================================================================================

TEST(SimColor, ClassesLookLikeLeafStalkSoil) {
  // Camera 0.4 m above the ground looking along the row (optical z = world x), sun behind it; a leaf
  // plate and a stalk face the camera 1 m ahead.
  cs::CameraParams p = quiet_camera();
  const cs::RgbdCamera cam(p);
  AnalyticScene scene;
  scene.shapes.push_back(cs::test::plane({0.0, 0.0, 0.0}, {0.0, 0.0, 1.0}, 1, 0));
  scene.shapes.push_back(cs::test::plate({1.0, 0.15, 0.4}, {-1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, 0.08, 0.05, 2, 1));
  scene.shapes.push_back(cs::test::cylinder(1.0, -0.15, 0.03, 0.0, 1.0, 3, 2));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = cs::R_camera_optical();  // camera_link = world axes
  T.translation() = Eigen::Vector3d(0.0, 0.0, 0.4);
  cs::Illumination light = no_shadows();
  light.sun_direction_world = Eigen::Vector3d(-1.0, 0.0, 0.5);
  std::mt19937_64 rng(2);
  const cs::RgbdFrame f = cam.render(scene, T, light, rng);
  const cs::PinholeIntrinsics& k = cam.intrinsics();
  auto pixel_of = [&](const Eigen::Vector3d& p_world) {
    const Eigen::Vector3d q = T.inverse() * p_world;
    return cv::Point(static_cast<int>(std::lround(k.fx_px * q.x() / q.z() + k.cx_px)),
                     static_cast<int>(std::lround(k.fy_px * q.y() / q.z() + k.cy_px)));
  };
  const cv::Point leaf_px = pixel_of({1.0, 0.15, 0.4});
  const cv::Point stalk_px = pixel_of({0.97, -0.15, 0.4});
  ASSERT_EQ(f.object_class.at<uint8_t>(leaf_px), 1);
  ASSERT_EQ(f.object_class.at<uint8_t>(stalk_px), 2);
  const cv::Vec3b leaf = f.rgb8.at<cv::Vec3b>(leaf_px);   // channel 0 = R, 1 = G, 2 = B
  const cv::Vec3b stalk = f.rgb8.at<cv::Vec3b>(stalk_px);
  EXPECT_GT(leaf[1], leaf[0] + 30);  // green leaf
  EXPECT_GT(leaf[1], leaf[2] + 30);
  EXPECT_GT(stalk[1], leaf[1]);  // stalk lighter,
  EXPECT_GT(static_cast<int>(stalk[0]) - stalk[2], static_cast<int>(leaf[0]) - leaf[2]);  // and more yellow
  cv::Scalar soil_mean, soil_std;
  const cv::Mat soil_mask = (f.object_class == 0) & (f.instance_id != 0);  // class 0 without a hit is sky
  cv::meanStdDev(f.rgb8, soil_mean, soil_std, soil_mask);
  EXPECT_GT(soil_mean[0], soil_mean[2] + 20);  // brown soil
  EXPECT_GT(soil_mean[0], soil_mean[1]);
  EXPECT_GT(soil_std[0], 5.0) << "soil is textured even without sensor noise";
  // Sky above the horizon.
  EXPECT_EQ(f.instance_id.at<int32_t>(0, 320), 0);
  EXPECT_GT(f.rgb8.at<cv::Vec3b>(0, 320)[2], f.rgb8.at<cv::Vec3b>(0, 320)[0]);
}

// Shadows and exposure: measured radiance ratios (decoded from sRGB) match the lighting model.
TEST(SimColor, SunShadowAndExposureScaleRadiance) {
  cs::CameraParams p = quiet_camera();
  p.soil_texture_contrast = 0.0;
  const cs::RgbdCamera cam(p);
  AnalyticScene scene;
  scene.shapes.push_back(cs::test::plane({0.0, 0.0, 0.0}, {0.0, 0.0, 1.0}, 1, 0));
  cs::Illumination light;
  light.sun_direction_world = Eigen::Vector3d(0.0, 0.0, 1.0);  // noon
  light.ambient = 0.35;
  light.sun_irradiance = 1.0;
  const Eigen::Vector3d ball(0.0, 0.0, 0.5);
  scene.shapes.push_back(cs::test::sphere(ball, 0.1, 2, 1));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.8, 0.0, 1.5);  // off to the side so the ball does not hide its shadow
  std::mt19937_64 rng(9);
  const cs::RgbdFrame lit = cam.render(scene, T, light, rng);
  light.cast_shadows = false;
  const cs::RgbdFrame unlit = cam.render(scene, T, light, rng);
  // The ground point under the ball (0, 0, 0) seen from the camera.
  const cs::PinholeIntrinsics& k = cam.intrinsics();
  const Eigen::Vector3d p_opt = T.inverse() * Eigen::Vector3d(0.0, 0.0, 0.0);
  const int u = static_cast<int>(std::lround(k.fx_px * p_opt.x() / p_opt.z() + k.cx_px));
  const int v = static_cast<int>(std::lround(k.fy_px * p_opt.y() / p_opt.z() + k.cy_px));
  ASSERT_EQ(lit.object_class.at<uint8_t>(v, u), 0);
  const cv::Vec3b in_shadow = lit.rgb8.at<cv::Vec3b>(v, u);
  const cv::Vec3b in_sun = unlit.rgb8.at<cv::Vec3b>(v, u);
  // Radiance ratio ambient / (ambient + sun cos 0) for the soil's up-facing normal; 8-bit
  // quantisation of the sRGB values bounds the tolerance (relative 1/(2 * value * dlin/dDN)).
  const double expected = 0.35 / 1.35;
  for (int c = 0; c < 3; ++c) {
    const double ratio = srgb_to_linear(in_shadow[c]) / srgb_to_linear(in_sun[c]);
    const double tol = expected * (srgb_to_linear(in_shadow[c] + 0.5) / srgb_to_linear(in_shadow[c]) - 1.0) * 2.0 + 0.01;
    EXPECT_NEAR(ratio, expected, tol) << "channel " << c;
  }
  // Exposure x2 doubles the linear radiance of every unsaturated pixel.
  light.exposure = 2.0;
  const cs::RgbdFrame bright = cam.render(scene, T, light, rng);
  const cv::Vec3b b = bright.rgb8.at<cv::Vec3b>(v, u);
  for (int c = 0; c < 3; ++c) {
    ASSERT_LT(b[c], 250);
    EXPECT_NEAR(srgb_to_linear(b[c]) / srgb_to_linear(in_sun[c]), 2.0, 0.1) << "channel " << c;
  }
}

TEST(SimCamera, SameSeedSameFrameDifferentSeedDifferentFrame) {
  const cs::CameraParams p;  // with colour noise
  const cs::RgbdCamera cam(p);
  AnalyticScene scene = wall_at(1.5);
  scene.shapes.push_back(cs::test::sphere({0.1, 0.0, 1.0}, 0.15, 2, 1));
  auto render = [&](uint64_t seed) {
    std::mt19937_64 rng(seed);
    return cam.render(scene, Eigen::Isometry3d::Identity(), cs::Illumination{}, rng);
  };
  const cs::RgbdFrame a = render(7), b = render(7), c = render(8);
  EXPECT_EQ(cv::norm(a.rgb8, b.rgb8, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.depth_mm, b.depth_mm, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a.rgb8, c.rgb8, cv::NORM_L1), 0.0);
  EXPECT_GT(cv::norm(a.depth_mm, c.depth_mm, cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::norm(a.instance_id, c.instance_id, cv::NORM_INF), 0.0);  // truth has no noise
  // render_rgbd is the same camera.
  std::mt19937_64 rng(7);
  const cs::RgbdFrame d = cs::render_rgbd(scene, Eigen::Isometry3d::Identity(), p, cs::Illumination{}, rng);
  EXPECT_EQ(cv::norm(a.depth_mm, d.depth_mm, cv::NORM_INF), 0.0);
}

// Colour noise: on a flat, untextured wall (one value per channel everywhere, far from 0 and 255, so no
// clamping) the noisy frame minus the noise-free one is the noise: per channel zero mean and std
// color_noise_std (whole DN: the rounding adds 1/12 DN^2), uncorrelated between the channels of a pixel,
// horizontal and vertical neighbours and two frames.
TEST(SimColor, NoiseHasTheModelStdAndIndependentDraws) {
  cs::CameraParams p = quiet_camera();
  p.soil_texture_contrast = 0.0;
  p.color_noise_std = 2.0;
  const cs::RgbdCamera noisy(p);
  p.color_noise_std = 0.0;
  const cs::RgbdCamera clean(p);
  std::mt19937_64 rng(4), rng_clean(4);
  const cs::RgbdFrame a = noisy.render(wall_at(1.0), Eigen::Isometry3d::Identity(), no_shadows(), rng);
  const cs::RgbdFrame b = noisy.render(wall_at(1.0), Eigen::Isometry3d::Identity(), no_shadows(), rng);
  const cs::RgbdFrame ref = clean.render(wall_at(1.0), Eigen::Isometry3d::Identity(), no_shadows(), rng_clean);
  auto noise = [&](const cs::RgbdFrame& f, int v, int u, int c) {
    return static_cast<double>(f.rgb8.at<cv::Vec3b>(v, u)[c]) - static_cast<double>(ref.rgb8.at<cv::Vec3b>(v, u)[c]);
  };
  for (int c = 0; c < 3; ++c) {
    const int value = ref.rgb8.at<cv::Vec3b>(240, 320)[c];
    ASSERT_GT(value, 20) << "channel " << c;
    ASSERT_LT(value, 235) << "channel " << c;
  }
  std::vector<Pairs> checks(7);  // R-G, R-B, G-B of a pixel; R right, B right, R below; R in the next frame
  std::vector<double> all;
  for (int v = 0; v + 1 < a.rgb8.rows; ++v) {
    for (int u = 0; u + 1 < a.rgb8.cols; ++u) {
      const double r = noise(a, v, u, 0), g = noise(a, v, u, 1), bl = noise(a, v, u, 2);
      for (const double x : {r, g, bl}) all.push_back(x);
      checks[0].add(r, g);
      checks[1].add(r, bl);
      checks[2].add(g, bl);
      checks[3].add(r, noise(a, v, u + 1, 0));
      checks[4].add(bl, noise(a, v, u + 1, 2));
      checks[5].add(r, noise(a, v + 1, u, 0));
      checks[6].add(r, noise(b, v, u, 0));
    }
  }
  const Moments m = moments(all);
  EXPECT_NEAR(m.mean, 0.0, 5.0 * m.se_mean() + 0.01);  // + the half-up rounding's bias bound
  // 5 standard errors of the std (~0.007 DN here) + 0.01 DN for the table's 4096 quantiles and their
  // tails cut at 3.7 sigma (the 1/12 is exact only for a continuous distribution).
  EXPECT_NEAR(m.std(), std::sqrt(4.0 + 1.0 / 12.0), 5.0 * m.se_std() + 0.01);
  // 5 standard errors of a correlation estimate (1 / sqrt(n)) over ~305k pairs: 0.009.
  for (std::size_t k = 0; k < checks.size(); ++k) {
    EXPECT_LT(std::fabs(checks[k].rho()), 5.0 / std::sqrt(checks[k].n)) << "check " << k;
  }
}

// ================================================================================================
// LiDAR
// ================================================================================================

namespace {
/// A closed scene: the LiDAR at the origin on the axis of an infinite vertical cylinder of radius r.
AnalyticScene cylinder_around(double r_m, uint8_t cls = 2, uint32_t id = 7) {
  AnalyticScene s;
  s.shapes.push_back(cs::test::cylinder(0.0, 0.0, r_m, -1e9, 1e9, id, cls));
  return s;
}
}  // namespace

class SimLidarResolution : public ::testing::TestWithParam<double> {};

TEST_P(SimLidarResolution, SixteenRingsOverPlusMinus15DegAndFullRings) {
  cs::LidarParams p;
  p.horizontal_resolution_deg = GetParam();
  const cs::SpinningLidar lidar(p);
  std::mt19937_64 rng(1);
  const cs::LidarScan s = lidar.scan(cylinder_around(2.0), Eigen::Isometry3d::Identity(),
                                     Eigen::Isometry3d::Identity(), rng);
  const int columns = static_cast<int>(std::lround(360.0 / GetParam()));
  ASSERT_EQ(lidar.columns(), columns);
  ASSERT_EQ(s.size(), static_cast<std::size_t>(16 * columns));
  std::vector<std::size_t> per_ring(16, 0);
  std::vector<std::set<long>> elevations(16);  // measured elevation in millidegrees, per ring
  for (std::size_t i = 0; i < s.size(); ++i) {
    ASSERT_LT(s.ring[i], 16);
    ++per_ring[s.ring[i]];
    const double el = std::atan2(static_cast<double>(s.z_m[i]), std::hypot(static_cast<double>(s.x_m[i]), static_cast<double>(s.y_m[i])));
    const double expected = deg(-15.0 + 2.0 * s.ring[i]);
    ASSERT_NEAR(el, expected, deg(1e-4)) << "ring " << s.ring[i];
    elevations[s.ring[i]].insert(std::lround(el * 180.0 / kPi * 1000.0));
  }
  std::set<long> distinct;
  for (int r = 0; r < 16; ++r) {
    EXPECT_EQ(per_ring[static_cast<std::size_t>(r)], static_cast<std::size_t>(columns)) << "ring " << r;
    distinct.insert(*elevations[static_cast<std::size_t>(r)].begin());
  }
  EXPECT_EQ(distinct.size(), 16u);
}

INSTANTIATE_TEST_SUITE_P(Resolutions, SimLidarResolution, ::testing::Values(0.2, 0.4, 0.1));

TEST(SimLidar, AzimuthFollowsTimeAt10Hz) {
  for (bool cw : {false, true}) {
    cs::LidarParams p;
    p.clockwise = cw;
    const cs::SpinningLidar lidar(p);
    std::mt19937_64 rng(1);
    const cs::LidarScan s = lidar.scan(cylinder_around(3.0), Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity(), rng);
    for (std::size_t i = 0; i < s.size(); ++i) {
      ASSERT_GE(s.time_s[i], 0.0f);
      ASSERT_LT(s.time_s[i], 0.1f);
      const double az = std::atan2(static_cast<double>(s.y_m[i]), static_cast<double>(s.x_m[i]));
      const double expected = (cw ? -1.0 : 1.0) * 2.0 * kPi * 10.0 * static_cast<double>(s.time_s[i]);
      ASSERT_NEAR(std::remainder(az - expected, 2.0 * kPi), 0.0, 1e-5) << i;
    }
  }
}

struct RangeCase {
  double radius_m;
  cs::RangeNoiseModel model;
};

class SimLidarRangeNoise : public ::testing::TestWithParam<RangeCase> {};

// Range error along the beam: std matches accuracy / 2 (Gaussian, accuracy = 2 sigma) or
// accuracy / sqrt(3) (uniform), and the share inside +-accuracy is 95.45 % or 100 %.
TEST_P(SimLidarRangeNoise, MatchesSpec) {
  const RangeCase rc = GetParam();
  cs::LidarParams p;
  p.noise_model = rc.model;
  p.ring_bias_fraction = 0.0;  // independent points: the sample statistics below assume them
  const cs::SpinningLidar lidar(p);
  std::mt19937_64 rng(17);
  const cs::LidarScan s = lidar.scan(cylinder_around(rc.radius_m), Eigen::Isometry3d::Identity(),
                                     Eigen::Isometry3d::Identity(), rng);
  ASSERT_EQ(s.size(), 28800u);
  const double accuracy = rc.radius_m < 0.5 ? 0.05 : 0.02;  // the TM16 spec
  std::vector<double> err;
  double inside = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double el = deg(-15.0 + 2.0 * s.ring[i]);
    const double r_true = rc.radius_m / std::cos(el);
    ASSERT_NEAR(s.range_true_m[i], r_true, 1e-5);
    const Eigen::Vector3d q(static_cast<double>(s.x_m[i]), static_cast<double>(s.y_m[i]), static_cast<double>(s.z_m[i]));
    const double r = q.norm();
    err.push_back(r - r_true);
    inside += std::fabs(r - r_true) <= accuracy ? 1.0 : 0.0;
  }
  const Moments m = moments(err);
  const bool gaussian = rc.model == cs::RangeNoiseModel::kGaussianTwoSigma;
  const double sigma = gaussian ? accuracy / 2.0 : accuracy / std::sqrt(3.0);
  EXPECT_DOUBLE_EQ(lidar.range_sigma_m(rc.radius_m), sigma);
  EXPECT_NEAR(m.std(), sigma, 5.0 * m.se_std());
  EXPECT_NEAR(m.mean, 0.0, 5.0 * m.se_mean());
  const double n = m.n;
  const double p_in = gaussian ? std::erf(2.0 / std::sqrt(2.0)) : 1.0;
  // float storage of x, y, z adds ~1e-7 m, far below the bound.
  EXPECT_LT(binomial_z(inside, n * p_in, n * p_in * (1.0 - p_in) + 1e-9), 5.0) << inside / n;
}

INSTANTIATE_TEST_SUITE_P(Ranges, SimLidarRangeNoise,
                         ::testing::Values(RangeCase{2.0, cs::RangeNoiseModel::kGaussianTwoSigma},
                                           RangeCase{0.35, cs::RangeNoiseModel::kGaussianTwoSigma},
                                           RangeCase{2.0, cs::RangeNoiseModel::kUniform},
                                           RangeCase{0.35, cs::RangeNoiseModel::kUniform}));

// The per-laser bias (ring_bias_fraction of the variance): each ring's mean error over a sweep is its bias,
// the same every sweep; the scatter about it is the per-point part, sqrt(1 - fraction) sigma.
TEST(SimLidar, EachLaserHasItsOwnFixedBias) {
  cs::LidarParams p;
  p.ring_bias_fraction = 0.5;
  p.ring_bias_seed = 99;
  const cs::SpinningLidar lidar(p);
  const double sigma = lidar.range_sigma_m(2.0);
  std::vector<std::vector<double>> first(16);
  for (int sweep = 0; sweep < 2; ++sweep) {
    std::mt19937_64 rng(100 + sweep);
    const cs::LidarScan s = lidar.scan(cylinder_around(2.0), Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity(), rng);
    std::vector<std::vector<double>> err(16);
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Eigen::Vector3d q(static_cast<double>(s.x_m[i]), static_cast<double>(s.y_m[i]), static_cast<double>(s.z_m[i]));
      err[s.ring[i]].push_back(q.norm() - static_cast<double>(s.range_true_m[i]));
    }
    double biases = 0.0;
    for (int r = 0; r < 16; ++r) {
      const Moments m = moments(err[static_cast<std::size_t>(r)]);
      EXPECT_NEAR(m.mean, lidar.ring_bias_m(r, 2.0), 5.0 * m.se_mean()) << "ring " << r;
      EXPECT_NEAR(m.std(), std::sqrt(0.5) * sigma, 5.0 * m.se_std()) << "ring " << r;
      biases += std::fabs(lidar.ring_bias_m(r, 2.0));
    }
    EXPECT_GT(biases / 16.0, 0.2 * sigma);  // E|b| = 0.8 sqrt(0.5) sigma = 0.56 sigma for normal draws
  }
  // Another seed, other biases; fraction 0, none.
  cs::LidarParams q = p;
  q.ring_bias_seed = 100;
  EXPECT_NE(cs::SpinningLidar(q).ring_bias_m(3, 2.0), lidar.ring_bias_m(3, 2.0));
  q.ring_bias_fraction = 0.0;
  EXPECT_EQ(cs::SpinningLidar(q).ring_bias_m(3, 2.0), 0.0);
}

TEST(SimLidar, RangeLimits) {
  const cs::SpinningLidar lidar{cs::LidarParams{}};
  std::mt19937_64 rng(1);
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  EXPECT_EQ(lidar.scan(cylinder_around(0.15), I, I, rng).size(), 0u);   // inside 0.2 m
  EXPECT_EQ(lidar.scan(cylinder_around(160.0), I, I, rng).size(), 0u);  // beyond 150 m
  EXPECT_EQ(lidar.scan(cylinder_around(140.0), I, I, rng).size(), 28800u);  // 140 / cos 15 deg = 145 m
}

TEST(SimLidar, IntensityFromClassAndIncidence) {
  const cs::LidarParams p;
  const cs::SpinningLidar lidar(p);
  std::mt19937_64 rng(1);
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  const cs::LidarScan leaf = lidar.scan(cylinder_around(2.0, 1, 3), I, I, rng);
  const cs::LidarScan soil = lidar.scan(cylinder_around(2.0, 0, 4), I, I, rng);
  ASSERT_EQ(leaf.size(), soil.size());
  for (std::size_t i = 0; i < leaf.size(); ++i) {
    const double cos_inc = std::cos(deg(-15.0 + 2.0 * leaf.ring[i]));  // radial normal, beam at its elevation
    ASSERT_NEAR(leaf.intensity[i], 255.0 * p.reflectivity_leaf * cos_inc, 1e-3);
    ASSERT_NEAR(soil.intensity[i], 255.0 * p.reflectivity_soil * cos_inc, 1e-3);
    ASSERT_EQ(leaf.instance_id[i], 3u);
    ASSERT_EQ(soil.instance_id[i], 4u);
  }
}

// Motion during the sweep: driving at 1 m/s towards a wall 5 m ahead. Raw points are in the sensor
// frame at their own firing time (x = 5 - v t); de-skewed points are in the frame at the stamp.
TEST(SimLidar, MotionDuringSweepAndDeskew) {
  AnalyticScene wall;
  wall.shapes.push_back(cs::test::plane({5.0, 0.0, 0.0}, {-1.0, 0.0, 0.0}, 1, 0));
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d end = Eigen::Isometry3d::Identity();
  end.translation().x() = 0.1;  // 1 m/s over the 0.1 s sweep
  for (cs::ScanStamp stamp : {cs::ScanStamp::kStart, cs::ScanStamp::kEnd}) {
    for (bool deskew : {false, true}) {
      cs::LidarParams p;
      p.near_accuracy_m = p.far_accuracy_m = 0.0;
      p.stamp = stamp;
      p.deskew = deskew;
      const cs::SpinningLidar lidar(p);
      std::mt19937_64 rng(1);
      const cs::LidarScan s = lidar.scan(wall, start, end, rng);
      ASSERT_GT(s.size(), 1000u);
      const double t_stamp = stamp == cs::ScanStamp::kStart ? 0.0 : 0.1;
      for (std::size_t i = 0; i < s.size(); ++i) {
        const double t_fire = static_cast<double>(s.time_s[i]) + t_stamp;  // since the sweep start
        ASSERT_GE(t_fire, -1e-7);
        ASSERT_LT(t_fire, 0.1);
        const double expected_x = deskew ? 5.0 - t_stamp : 5.0 - t_fire;
        ASSERT_NEAR(s.x_m[i], expected_x, 2e-5) << "stamp " << static_cast<int>(stamp) << " deskew " << deskew;
      }
    }
  }
}

TEST(SimLidar, RotationDuringSweepIsInterpolated) {
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
  b.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  b.translation() = Eigen::Vector3d(1.0, 2.0, 3.0);
  const Eigen::Isometry3d m = cs::interpolate_pose(a, b, 0.25);
  EXPECT_NEAR(Eigen::AngleAxisd(m.linear()).angle(), 0.1, 1e-12);
  EXPECT_TRUE(m.translation().isApprox(Eigen::Vector3d(0.25, 0.5, 0.75)));
}

TEST(SimLidar, SameSeedSameScanDifferentSeedDifferentScan) {
  const cs::SpinningLidar lidar{cs::LidarParams{}};
  const AnalyticScene scene = cylinder_around(2.0);
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  auto scan = [&](uint64_t seed) {
    std::mt19937_64 rng(seed);
    return lidar.scan(scene, I, I, rng);
  };
  const cs::LidarScan a = scan(3), b = scan(3), c = scan(4);
  EXPECT_EQ(a.x_m, b.x_m);
  EXPECT_EQ(a.z_m, b.z_m);
  EXPECT_NE(a.x_m, c.x_m);
  EXPECT_EQ(a.ring, c.ring);
}

TEST(SimLidar, RejectsBadParameters) {
  auto expect_named = [](cs::LidarParams p, const char* name) {
    try {
      cs::SpinningLidar lidar(p);
      ADD_FAILURE() << "no throw for " << name;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  cs::LidarParams p;
  p.rotation_rate_hz = -10.0;
  expect_named(p, "rotation_rate_hz");
  p = cs::LidarParams{};
  p.horizontal_resolution_deg = 0.7;  // 514.28... columns
  expect_named(p, "horizontal_resolution_deg");
  p = cs::LidarParams{};
  p.vertical_fov_deg = 180.0;
  expect_named(p, "vertical_fov_deg");
  p = cs::LidarParams{};
  p.far_accuracy_m = -0.02;
  expect_named(p, "far_accuracy_m");
  p = cs::LidarParams{};
  p.max_range_m = 0.1;
  expect_named(p, "max_range_m");
}

// ================================================================================================
// Trajectory
// ================================================================================================

namespace {
/// Rotation vector of R (log map).
Eigen::Vector3d log_so3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}
}  // namespace

TEST(SimTrajectory, DerivativesMatchFiniteDifferences) {
  cs::TrajectoryParams p;
  p.roll_amplitude_deg = 3.0;
  p.pitch_amplitude_deg = 2.0;
  p.yaw_amplitude_deg = 4.0;
  p.heave_amplitude_m = 0.01;
  p.stop_x_m = {0.3};
  p.stop_dwell_s = {2.0};
  p.speed_mps = 0.3;
  const cs::Trajectory traj(p);
  const double h = 1e-4;
  // Away from the segment joints (0.5, 1.5, 3.5, 4.5 s), where the jerk jumps and central
  // differences lose an order.
  for (double t : {0.1, 0.45, 0.8, 1.3, 2.0, 3.9, 4.3, 7.0}) {  // cruise, ramps, dwell, cruise again
    const cs::BaseState s = traj.state(t);
    const cs::BaseState sm = traj.state(t - h), sp = traj.state(t + h);
    const Eigen::Vector3d v_fd = (sp.T_world_base.translation() - sm.T_world_base.translation()) / (2.0 * h);
    const Eigen::Vector3d a_fd = (sp.v_world_mps - sm.v_world_mps) / (2.0 * h);
    const Eigen::Vector3d w_fd =
        log_so3(sm.T_world_base.linear().transpose() * sp.T_world_base.linear()) / (2.0 * h);
    const Eigen::Vector3d dw_fd = (sp.omega_base_radps - sm.omega_base_radps) / (2.0 * h);
    EXPECT_LT((v_fd - s.v_world_mps).norm(), 1e-7) << "t " << t;
    EXPECT_LT((a_fd - s.a_world_mps2).norm(), 1e-6) << "t " << t;
    EXPECT_LT((w_fd - s.omega_base_radps).norm(), 1e-7) << "t " << t;
    EXPECT_LT((dw_fd - s.alpha_base_radps2).norm(), 1e-6) << "t " << t;
  }
}

TEST(SimTrajectory, StopsAtSitesAndWobbleIsBounded) {
  cs::TrajectoryParams p;
  p.start_x_m = -0.2;
  p.stop_x_m = {0.0, 0.4, 0.8};
  p.stop_dwell_s = {2.0, 3.0, 1.0};
  const cs::Trajectory traj(p);
  for (std::size_t i = 0; i < p.stop_x_m.size(); ++i) {
    const double t0 = traj.stop_arrival_s(i);
    for (double dt : {0.0, 0.5 * p.stop_dwell_s[i], p.stop_dwell_s[i]}) {
      const cs::BaseState s = traj.state(t0 + dt);
      EXPECT_NEAR(s.T_world_base.translation().x(), p.stop_x_m[i], 1e-12);
      EXPECT_NEAR(s.v_world_mps.norm(), 0.0, 1e-12);
      EXPECT_NEAR(s.omega_base_radps.norm(), 0.0, 1e-12);  // standing still: no wobble
    }
  }
  // Cruise speed between the sites, and the amplitude bounds hold over a long run.
  EXPECT_NEAR(traj.state(traj.stop_arrival_s(0) + 2.0 + 1.0 + 1.0).v_world_mps.x(), 0.1, 1e-12);
  double max_roll = 0.0;
  for (double t = 0.0; t < 200.0; t += 0.05) {
    const Eigen::Vector3d rpy = traj.T_world_base(t).linear().eulerAngles(2, 1, 0);  // yaw, pitch, roll
    max_roll = std::max(max_roll, std::fabs(std::remainder(rpy[2], kPi)));
  }
  EXPECT_LE(max_roll, deg(p.roll_amplitude_deg) + 1e-9);
  EXPECT_GT(max_roll, 0.3 * deg(p.roll_amplitude_deg));
}

TEST(SimTrajectory, SeedChangesTheWobbleOnly) {
  cs::TrajectoryParams p;
  const cs::Trajectory a(p), b(p);
  p.seed = 2;
  const cs::Trajectory c(p);
  EXPECT_TRUE(a.T_world_base(3.0).isApprox(b.T_world_base(3.0), 0.0));
  EXPECT_FALSE(a.T_world_base(3.0).linear().isApprox(c.T_world_base(3.0).linear(), 1e-9));
  EXPECT_NEAR(a.T_world_base(3.0).translation().x(), c.T_world_base(3.0).translation().x(), 1e-12);
}

TEST(SimTrajectory, RejectsBadParameters) {
  auto expect_named = [](const cs::TrajectoryParams& p, const char* name) {
    try {
      cs::Trajectory t(p);
      ADD_FAILURE() << "no throw for " << name;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  cs::TrajectoryParams p;
  p.speed_mps = -0.1;
  expect_named(p, "speed_mps");
  p = cs::TrajectoryParams{};
  p.stop_x_m = {0.4, 0.3};
  p.stop_dwell_s = {1.0, 1.0};
  expect_named(p, "stop_x_m");
  p = cs::TrajectoryParams{};
  p.stop_x_m = {0.4};
  expect_named(p, "stop_dwell_s");
  p = cs::TrajectoryParams{};
  p.ramp_time_s = 0.0;
  expect_named(p, "ramp_time_s");
}

// ================================================================================================
// IMU
// ================================================================================================

namespace {

/// Integrates the gyro of `n` samples with the trapezoid rule; returns the rotation imu(0) -> imu(T).
Eigen::Matrix3d integrate_gyro(const std::vector<cs::ImuSample>& s, double dt, bool subtract_initial_bias) {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d b0 = subtract_initial_bias ? s.front().gyro_bias_radps : Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k + 1 < s.size(); ++k) {
    const Eigen::Vector3d w = 0.5 * (s[k].angular_velocity_radps + s[k + 1].angular_velocity_radps) - b0;
    const double a = w.norm() * dt;
    if (a > 0.0) R = R * Eigen::AngleAxisd(a, w.normalized()).toRotationMatrix();
  }
  return R;
}

struct GyroRun {
  Eigen::Vector3d error_rad;  ///< log(R_true^T R_integrated)
};

GyroRun gyro_run(const cs::ImuParams& p, uint64_t seed, double T_s, bool subtract_initial_bias) {
  cs::TrajectoryParams tp;
  tp.roll_amplitude_deg = 2.0;
  tp.pitch_amplitude_deg = 2.0;
  tp.yaw_amplitude_deg = 2.0;
  tp.speed_mps = 0.3;
  const cs::Trajectory traj(tp);
  const cs::Extrinsics rig = cs::make_extrinsics(cs::RigParams{});
  cs::ImuModel imu(p, rig.T_base_imu, seed);
  const double dt = imu.period_s();
  const auto n = static_cast<std::size_t>(std::lround(T_s / dt)) + 1;
  std::vector<cs::ImuSample> samples;
  samples.reserve(n);
  for (std::size_t k = 0; k < n; ++k) samples.push_back(imu.measure(traj, static_cast<double>(k) * dt));
  const Eigen::Matrix3d R0 = traj.T_world_base(0.0).linear() * rig.T_base_imu.linear();
  const Eigen::Matrix3d R1 = traj.T_world_base(static_cast<double>(n - 1) * dt).linear() * rig.T_base_imu.linear();
  const Eigen::Matrix3d R_true = R0.transpose() * R1;
  return {log_so3(R_true.transpose() * integrate_gyro(samples, dt, subtract_initial_bias))};
}

}  // namespace

TEST(SimImu, NoiseFreeGyroIntegratesToTheTrueRotation) {
  cs::ImuParams p;
  p.gyro_noise_density_radps_rthz = p.gyro_bias_random_walk_radps2_rthz = p.gyro_initial_bias_sigma_radps = 0.0;
  // Trapezoid integration of a smooth rate: O(dt^2) error, well below the noisy budget.
  EXPECT_LT(gyro_run(p, 1, 10.0, false).error_rad.norm(), 1e-6);
}

// Integrated gyro over 10 s: per axis the error has sigma^2 = N^2 T + (sigma_b0 T)^2 + sigma_bw^2 T^3 / 3.
// One run must fall inside the 5-sigma budget (norm of 3 axes: chi-square 3 dof, P(>5.0 sigma) ~ 1e-5);
// over 200 seeds the measured per-axis variance must match the budget within 5 standard errors of a
// variance estimate (sqrt(2 / dof)).
TEST(SimImu, IntegratedGyroOver10sWithinNoiseAndBiasBudget) {
  const cs::ImuParams p;
  const double T = 10.0;
  const double N = p.gyro_noise_density_radps_rthz, b0 = p.gyro_initial_bias_sigma_radps,
               bw = p.gyro_bias_random_walk_radps2_rthz;
  const double var_full = N * N * T + b0 * b0 * T * T + bw * bw * T * T * T / 3.0;
  const double var_calibrated = N * N * T + bw * bw * T * T * T / 3.0;  // initial bias known and removed

  EXPECT_LT(gyro_run(p, 123, T, false).error_rad.norm(), 5.0 * std::sqrt(var_full));
  EXPECT_LT(gyro_run(p, 123, T, true).error_rad.norm(), 5.0 * std::sqrt(var_calibrated));

  for (bool calibrated : {false, true}) {
    const double predicted = calibrated ? var_calibrated : var_full;
    double sum_sq = 0.0;
    int dof = 0;
    for (uint64_t seed = 1; seed <= 200; ++seed) {
      const Eigen::Vector3d e = gyro_run(p, seed, T, calibrated).error_rad;
      sum_sq += e.squaredNorm();
      dof += 3;
    }
    const double measured = sum_sq / dof;
    EXPECT_NEAR(measured / predicted, 1.0, 5.0 * std::sqrt(2.0 / dof))
        << (calibrated ? "calibrated" : "full") << " measured " << std::sqrt(measured) << " rad, predicted "
        << std::sqrt(predicted);
  }
}

// At rest the accelerometer reads gravity in imu_link (+9.81 up when level); the noise std matches
// the noise density * sqrt(rate).
TEST(SimImu, AccelerometerAtRestReadsGravity) {
  cs::TrajectoryParams tp;
  tp.speed_mps = 0.0;  // standing on a tilted spot of the terrain
  tp.roll_amplitude_deg = 3.0;
  tp.pitch_amplitude_deg = 3.0;
  tp.seed = 4;
  const cs::Trajectory traj(tp);
  const cs::Extrinsics rig = cs::make_extrinsics(cs::RigParams{});
  cs::ImuParams p;
  p.accel_bias_random_walk_mps3_rthz = 0.0;
  cs::ImuModel imu(p, rig.T_base_imu, 99);
  std::vector<double> ex, ey, ez;
  Eigen::Vector3d truth = Eigen::Vector3d::Zero();
  for (int k = 0; k < 4000; ++k) {
    const cs::ImuSample s = imu.measure(traj, k * imu.period_s());
    const Eigen::Vector3d e = s.linear_acceleration_mps2 - s.truth.specific_force_mps2 - s.accel_bias_mps2;
    ex.push_back(e.x());
    ey.push_back(e.y());
    ez.push_back(e.z());
    truth = s.truth.specific_force_mps2;
    EXPECT_NEAR(s.truth.angular_velocity_radps.norm(), 0.0, 1e-15);
  }
  EXPECT_NEAR(truth.norm(), 9.80665, 1e-9);
  const Eigen::Matrix3d R_world_imu = traj.T_world_base(0.0).linear() * rig.T_base_imu.linear();
  EXPECT_TRUE(truth.isApprox(R_world_imu.transpose() * Eigen::Vector3d(0.0, 0.0, 9.80665), 1e-12));
  EXPECT_GT(std::fabs(truth.x()) + std::fabs(truth.y()), 0.05) << "the test needs a tilted IMU";
  const double sigma = p.accel_noise_density_mps2_rthz * std::sqrt(p.rate_hz);
  for (const auto* e : {&ex, &ey, &ez}) {
    const Moments m = moments(*e);
    EXPECT_NEAR(m.std(), sigma, 5.0 * m.se_std());
    EXPECT_NEAR(m.mean, 0.0, 5.0 * m.se_mean());
  }
}

// The specific force of a moving, wobbling robot equals R^T (a_imu - g) with a_imu from finite
// differences of the IMU's own position (checks the lever-arm terms).
TEST(SimImu, SpecificForceMatchesFiniteDifferencesWithLeverArm) {
  cs::TrajectoryParams tp;
  tp.roll_amplitude_deg = 5.0;
  tp.pitch_amplitude_deg = 5.0;
  tp.yaw_amplitude_deg = 5.0;
  tp.speed_mps = 0.5;
  tp.stop_x_m = {1.0};
  tp.stop_dwell_s = {1.0};
  const cs::Trajectory traj(tp);
  cs::RigParams rp;
  rp.imu_xyz_base_m = Eigen::Vector3d(0.2, -0.1, 0.4);
  rp.imu_yaw_deg = 90.0;
  const cs::Extrinsics rig = cs::make_extrinsics(rp);
  const Eigen::Vector3d g(0.0, 0.0, -9.80665);
  const double h = 2e-4;  // second differences: truncation ~h^2/12 p'''' ~ 2e-6, rounding ~1e-16 / h^2
  auto p_imu = [&](double t) { return (traj.T_world_base(t) * rig.T_base_imu).translation(); };
  for (double t : {0.3, 2.0, 3.0, 4.0, 5.5}) {  // away from the joints at 1.5, 2.5, 3.5, 4.5 s
    const cs::ImuTruth truth = cs::ideal_imu(traj.state(t), rig.T_base_imu, g);
    const Eigen::Vector3d a_fd = (p_imu(t + h) - 2.0 * p_imu(t) + p_imu(t - h)) / (h * h);
    const Eigen::Matrix3d R_world_imu = (traj.T_world_base(t) * rig.T_base_imu).linear();
    EXPECT_LT((truth.specific_force_mps2 - R_world_imu.transpose() * (a_fd - g)).norm(), 1e-5) << "t " << t;
    const Eigen::Vector3d w_fd =
        log_so3((traj.T_world_base(t - h) * rig.T_base_imu).linear().transpose() *
                (traj.T_world_base(t + h) * rig.T_base_imu).linear()) /
        (2.0 * h);
    EXPECT_LT((truth.angular_velocity_radps - w_fd).norm(), 1e-6) << "t " << t;
  }
}

TEST(SimImu, SameSeedSameSamplesDifferentSeedDifferent) {
  const cs::Trajectory traj{cs::TrajectoryParams{}};
  auto run = [&](uint64_t seed) {
    cs::ImuModel imu(cs::ImuParams{}, Eigen::Isometry3d::Identity(), seed);
    std::vector<double> out;
    for (int k = 0; k < 50; ++k) {
      const cs::ImuSample s = imu.measure(traj, k * imu.period_s());
      for (int i = 0; i < 3; ++i) {
        out.push_back(s.angular_velocity_radps[i]);
        out.push_back(s.linear_acceleration_mps2[i]);
      }
    }
    return out;
  };
  EXPECT_EQ(run(5), run(5));
  EXPECT_NE(run(5), run(6));
}

TEST(SimImu, RejectsBadParameters) {
  auto expect_named = [](const cs::ImuParams& p, const char* name) {
    try {
      cs::ImuModel imu(p, Eigen::Isometry3d::Identity(), 1);
      ADD_FAILURE() << "no throw for " << name;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  cs::ImuParams p;
  p.rate_hz = -200.0;
  expect_named(p, "rate_hz");
  p = cs::ImuParams{};
  p.gyro_noise_density_radps_rthz = -1.0;
  expect_named(p, "gyro_noise_density_radps_rthz");
  p = cs::ImuParams{};
  p.accel_bias_random_walk_mps3_rthz = std::nan("");
  expect_named(p, "accel_bias_random_walk_mps3_rthz");
}
