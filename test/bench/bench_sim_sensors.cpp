// Per-frame cost of the simulator's sensor models (cornfusion_sim_sensors) with a trivial analytic
// RayCaster, so the figures are the models' own cost: the baseline BM_CastOnly* casts the same rays
// through the same scene and does nothing else; the difference is the noise / shading model.
// Budget for context: one rig (camera 30 Hz + LiDAR 10 Hz + IMU 200 Hz) at >= 1.5 x real time on
// one core leaves ~22 ms per camera frame including the Embree casts.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "analytic_scene.hpp"
#include "cornfusion/sim/camera.hpp"
#include "cornfusion/sim/imu.hpp"
#include "cornfusion/sim/lidar.hpp"
#include "cornfusion/sim/rig.hpp"
#include "cornfusion/sim/trajectory.hpp"

namespace cs = cornfusion::sim;

namespace {

/// A wall 1.5 m ahead with a leaf plate in front of it (so depth edges exist), lit from behind the
/// camera (camera at the origin, optical frame = world).
cs::test::AnalyticScene camera_scene() {
  cs::test::AnalyticScene s;
  s.shapes.push_back(cs::test::plane({0.0, 0.0, 1.5}, {0.0, 0.0, -1.0}, 1, 0));
  s.shapes.push_back(cs::test::plate({0.0, 0.0, 0.8}, {0.0, 0.0, -1.0}, {1.0, 0.0, 0.0}, 0.2, 0.15, 2, 1));
  return s;
}

cs::Illumination light(bool shadows) {
  cs::Illumination l;
  l.sun_direction_world = Eigen::Vector3d(0.2, -0.3, -1.0);
  l.cast_shadows = shadows;
  return l;
}

void BM_CastOnlyCameraRays(benchmark::State& state) {
  const cs::test::AnalyticScene scene = camera_scene();
  const cs::RgbdCamera cam{cs::CameraParams{}};
  const std::size_t n = static_cast<std::size_t>(cam.intrinsics().width) * static_cast<std::size_t>(cam.intrinsics().height);
  std::vector<Eigen::Vector3f> o(n, Eigen::Vector3f::Zero()), d(n);
  const cs::PinholeIntrinsics& k = cam.intrinsics();
  for (std::size_t i = 0; i < n; ++i) {
    const auto u = static_cast<double>(i % static_cast<std::size_t>(k.width));
    const auto v = static_cast<double>(i / static_cast<std::size_t>(k.width));
    d[i] = Eigen::Vector3d((u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0).normalized().cast<float>();
  }
  std::vector<cs::RayHit> hits(n);
  for (auto _ : state) {
    scene.cast(o.data(), d.data(), n, 50.0f, hits.data());
    benchmark::DoNotOptimize(hits.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(n));
}
BENCHMARK(BM_CastOnlyCameraRays)->Unit(benchmark::kMillisecond);

// Arg: 0 = defaults without shadows, 1 = with shadow rays, 2 = depth model only (no soil texture,
// no colour noise), 3 = as 2 with depth noise, holes and flying pixels off (shading + truth images).
void BM_RgbdFrame(benchmark::State& state) {
  const cs::test::AnalyticScene scene = camera_scene();
  cs::CameraParams p;
  const int mode = static_cast<int>(state.range(0));
  if (mode >= 2) {
    p.soil_texture_contrast = 0.0;
    p.color_noise_std = 0.0;
  }
  if (mode == 3) {
    p.depth.rms_k_per_m = 0.0;
    p.depth.dropout_base = p.depth.dropout_per_m2 = 0.0;
    p.depth.flying_pixel_probability = p.depth.edge_dropout_probability = 0.0;
  }
  const cs::RgbdCamera cam(p);
  const cs::Illumination l = light(mode == 1);
  std::mt19937_64 rng(1);
  for (auto _ : state) {
    cs::RgbdFrame f = cam.render(scene, Eigen::Isometry3d::Identity(), l, rng);
    benchmark::DoNotOptimize(f.depth_mm.data);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * 640 * 480);
  const char* labels[] = {"640x480, no shadows", "640x480, shadow rays", "depth model only", "no noise (shading, truth)"};
  state.SetLabel(labels[mode]);
}
BENCHMARK(BM_RgbdFrame)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

void BM_CastOnlyLidarRays(benchmark::State& state) {
  cs::test::AnalyticScene scene;
  scene.shapes.push_back(cs::test::cylinder(0.0, 0.0, 3.0, -1e9, 1e9, 1, 2));
  const cs::SpinningLidar lidar{cs::LidarParams{}};
  const std::size_t n = static_cast<std::size_t>(lidar.columns()) * 16;
  std::vector<Eigen::Vector3f> o(n, Eigen::Vector3f::Zero()), d(n);
  for (int c = 0; c < lidar.columns(); ++c) {
    for (int r = 0; r < 16; ++r) {
      const double az = lidar.column_azimuth_rad(c), el = lidar.ring_elevation_rad(r);
      d[static_cast<std::size_t>(c * 16 + r)] =
          Eigen::Vector3f(static_cast<float>(std::cos(el) * std::cos(az)), static_cast<float>(std::cos(el) * std::sin(az)),
                          static_cast<float>(std::sin(el)));
    }
  }
  std::vector<cs::RayHit> hits(n);
  for (auto _ : state) {
    scene.cast(o.data(), d.data(), n, 150.0f, hits.data());
    benchmark::DoNotOptimize(hits.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(n));
}
BENCHMARK(BM_CastOnlyLidarRays)->Unit(benchmark::kMillisecond);

void BM_LidarSweep(benchmark::State& state) {
  cs::test::AnalyticScene scene;
  scene.shapes.push_back(cs::test::cylinder(0.0, 0.0, 3.0, -1e9, 1e9, 1, 2));
  cs::LidarParams p;
  p.deskew = state.range(0) != 0;
  const cs::SpinningLidar lidar(p);
  Eigen::Isometry3d end = Eigen::Isometry3d::Identity();
  end.translation().x() = 0.01;
  end.linear() = Eigen::AngleAxisd(0.002, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::mt19937_64 rng(1);
  for (auto _ : state) {
    cs::LidarScan s = lidar.scan(scene, Eigen::Isometry3d::Identity(), end, rng);
    benchmark::DoNotOptimize(s.x_m.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * lidar.columns() * 16);
  state.SetLabel(p.deskew ? "28800 beams, deskew" : "28800 beams, raw");
}
BENCHMARK(BM_LidarSweep)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// One second of IMU data (200 samples) from the default trajectory.
void BM_ImuOneSecond(benchmark::State& state) {
  const cs::Trajectory traj{cs::TrajectoryParams{}};
  const cs::Extrinsics rig = cs::make_extrinsics(cs::RigParams{});
  cs::ImuModel imu(cs::ImuParams{}, rig.T_base_imu, 1);
  double t = 0.0;
  for (auto _ : state) {
    for (int k = 0; k < 200; ++k) {
      cs::ImuSample s = imu.measure(traj, t);
      benchmark::DoNotOptimize(s.angular_velocity_radps.data());
      t += imu.period_s();
    }
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * 200);
}
BENCHMARK(BM_ImuOneSecond)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
