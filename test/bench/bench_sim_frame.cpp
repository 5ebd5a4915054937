// Whole simulated frames over the default corn field on one thread: the RGB-D camera through Embree
// rays (the baseline) and through the fast path (rasterised visibility, sun shadow map), the shadows
// alone both ways, the LiDAR sweep and a second of IMU samples; then what the rig (camera 30 Hz,
// LiDAR 10 Hz, IMU 200 Hz) costs per simulated second. The target: >= 1.5 x real time on one
// core, i.e. <= 667 ms of CPU per simulated second.
//
// Thread CPU time (CLOCK_THREAD_CPUTIME_ID), medians (and minima) over `rounds` x 12 poses along the
// default trajectory. On a shared VM the steal time counts as the thread's CPU time: the minima are
// closer to an idle machine, the medians are what the run gave; compare ratios within one run.
// The scene has the simulator's camera stand-ins (mesh_field_stand_ins(); the raster paths draw them far off).
// Usage: bench_sim_frame [rounds (default 3)] [--no-stand-ins] [--leaf-points N] [--leaf-half-samples N]
//        [--soil-cell M] [--stalk-sides N] [--rows-per-side N] [--edge-margin X] [--checksum]
// --no-stand-ins: the scene without them (what a frame cost before them).
// --checksum prints a hash (FNV-1a) of each camera path's images at every pose of the first round: two builds
// (SSE2 and CORNFUSION_SIM_NO_SIMD, say) that print the same checksums rendered the same frames bit for bit.
// The options are experiments, not the simulator's defaults: coarser meshes everywhere (FieldParams::
// leaf_centreline_points, MeshParams::leaf_half_samples, FieldParams::soil_cell_m, MeshParams::stalk_sides;
// an upper bound of what a level of detail in the camera raster could save), fewer rows (FieldParams::
// rows_per_side) or the shadow map's edge_margin (ShadowMapParams: fewer fallback shadow rays, lower
// agreement with the rays). See docs/simulator.md, "Speed".
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "cornfusion/sim/camera.hpp"
#include "cornfusion/sim/field.hpp"
#include "cornfusion/sim/imu.hpp"
#include "cornfusion/sim/lidar.hpp"
#include "cornfusion/sim/mesh.hpp"
#include "cornfusion/sim/rig.hpp"
#include "cornfusion/sim/scene.hpp"
#include "cornfusion/sim/trajectory.hpp"

#include "bench_machine.hpp"
#include "frame_checksum.hpp"

namespace cs = cornfusion::sim;

namespace {

using cornfusion::bench::cpu_model;
using cornfusion::bench::load_average;
using cornfusion::bench::thread_cpu_ms;



struct Stat {
  double median = 0.0;
  double min = 0.0;
};

Stat stat_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  if (n == 0) return {};
  return {n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]), v.front()};
}



void print_row(const char* what, const Stat& s, double baseline_median) {
  std::printf("  %-44s %8.2f ms  (min %7.2f)  x%.2f\n", what, s.median, s.min,
              s.median > 0.0 ? baseline_median / s.median : 0.0);
}

cs::PinholeView view_of(const cs::RgbdCamera& cam, const Eigen::Isometry3d& T) {
  return cs::pinhole_view(cam.intrinsics(), T);
}

}  // namespace

int main(int argc, char** argv) {
  int rounds = 3;
  cs::FieldParams fp;
  cs::MeshParams mp;
  cs::EmbreeSceneOptions so;
  so.build_threads = 1;
  std::string variant;
  bool checksum = false;
  bool stand_ins = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--leaf-points" && has_value) {
      fp.leaf_centreline_points = std::atoi(argv[++i]);
    } else if (a == "--leaf-half-samples" && has_value) {
      mp.leaf_half_samples = std::atoi(argv[++i]);
    } else if (a == "--soil-cell" && has_value) {
      fp.soil_cell_m = std::atof(argv[++i]);
    } else if (a == "--stalk-sides" && has_value) {
      mp.stalk_sides = std::atoi(argv[++i]);
    } else if (a == "--rows-per-side" && has_value) {
      fp.rows_per_side = std::atoi(argv[++i]);
    } else if (a == "--edge-margin" && has_value) {
      so.shadow_map.edge_margin = static_cast<float>(std::atof(argv[++i]));
    } else if (a == "--checksum") {
      checksum = true;
      continue;
    } else if (a == "--no-stand-ins") {
      stand_ins = false;
      variant += " " + a;
      continue;
    } else if (!a.empty() && a[0] != '-') {
      rounds = std::max(1, std::atoi(a.c_str()));
      continue;
    } else {
      std::fprintf(stderr, "bench_sim_frame: unknown option '%s' (see the file comment)\n", a.c_str());
      return 2;
    }
    variant += " " + a + " " + argv[i];
  }
  try {
    cs::validate(fp);
    cs::validate(mp);
    if (!(so.shadow_map.edge_margin >= 0.0f && so.shadow_map.edge_margin <= 0.5f))
      throw std::invalid_argument("--edge-margin must be in [0, 0.5]");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_sim_frame: %s\n", e.what());
    return 2;
  }
  std::printf("bench_sim_frame: one thread, thread CPU time, medians (min) over %d x 12 poses%s%s\n", rounds,
              variant.empty() ? "" : "; experiment:", variant.c_str());
  std::printf("machine: %s, load average %s\n", cpu_model().c_str(), load_average().c_str());

  double t0 = thread_cpu_ms();
  const cs::Field field = cs::generate_field(fp);
  const std::vector<cs::TriangleMesh> meshes = cs::mesh_field(field, mp);
  const double t1 = thread_cpu_ms();
  cs::EmbreeScene scene(meshes, so, stand_ins ? cs::mesh_field_stand_ins(field, mp) : std::vector<std::vector<cs::StandIn>>{});
  const double t2 = thread_cpu_ms();
  const Eigen::Vector3f sun = cs::Illumination{}.sun_direction_world.normalized().cast<float>();
  scene.prepare_shadow_map(sun);
  const double t3 = thread_cpu_ms();
  std::printf("field: %zu geometries, %zu triangles; field + meshes %.0f ms, scene (BVH + raster) %.0f ms, "
              "sun shadow map (%.0f mm texels) %.0f ms\n",
              scene.geometry_count(), scene.triangle_count(), t1 - t0, t2 - t1, 1e3 * static_cast<double>(so.shadow_map.texel_m),
              t3 - t2);
  std::printf("camera stand-ins: %zu (largest error %.2f mm)\n", scene.stand_in_count(), 1e3 * scene.stand_in_max_error_m());

  const cs::Extrinsics rig = cs::make_extrinsics(cs::RigParams{});
  cs::TrajectoryParams tp;
  tp.start_x_m = -0.3;  // the simulator component's default: the robot drives from x = -0.3 m into the field
  const cs::Trajectory traj(tp);
  std::vector<double> times;
  for (int k = 0; k < 12; ++k) times.push_back(2.0 * k);

  // ---- camera frames ------------------------------------------------------------------------------
  auto camera = [&](cs::CameraVisibility vis, cs::ShadowMethod sm, bool shadows, const char* path) {
    cs::CameraParams cp;
    cp.visibility = vis;
    cp.shadow_method = sm;
    const cs::RgbdCamera cam(cp);
    cs::Illumination light;
    light.cast_shadows = shadows;
    std::mt19937_64 rng(3);
    std::vector<double> ms;
    for (int r = 0; r < rounds; ++r) {
      for (double t : times) {
        const Eigen::Isometry3d T = traj.T_world_base(t) * rig.T_base_camera_optical;
        const double a = thread_cpu_ms();
        const cs::RgbdFrame f = cam.render(scene, T, light, rng);
        ms.push_back(thread_cpu_ms() - a);
        if (checksum && r == 0)
          std::printf("  %s, pose t = %4.1f s: checksum %016llx\n", path, t,
                      static_cast<unsigned long long>(cornfusion::bench::frame_checksum(f)));
      }
    }
    return stat_of(ms);
  };
  using V = cs::CameraVisibility;
  using S = cs::ShadowMethod;
  const Stat cam_base = camera(V::kRays, S::kRays, true, "rays + shadow rays");
  const Stat cam_rays_noshadow = camera(V::kRays, S::kRays, false, "rays, no shadows");
  const Stat cam_raster_rays = camera(V::kRaster, S::kRays, true, "raster + shadow rays");
  const Stat cam_raster_noshadow = camera(V::kRaster, S::kRays, false, "raster, no shadows");
  const Stat cam_fast = camera(V::kRaster, S::kShadowMap, true, "raster + shadow map");
  std::printf("camera 640x480 frame (ratio: baseline / this)\n");
  print_row("Embree rays + shadow rays (baseline)", cam_base, cam_base.median);
  print_row("Embree rays, no shadows", cam_rays_noshadow, cam_base.median);
  print_row("raster + shadow rays", cam_raster_rays, cam_base.median);
  print_row("raster, no shadows", cam_raster_noshadow, cam_base.median);
  print_row("raster + shadow map (fast path, default)", cam_fast, cam_base.median);

  // ---- the parts: primary visibility and shadows on their own, with agreement ---------------------
  {
    const cs::RgbdCamera cam{cs::CameraParams{}};
    const std::size_t n = static_cast<std::size_t>(cam.intrinsics().width) * static_cast<std::size_t>(cam.intrinsics().height);
    std::vector<uint32_t> keys(n);
    std::vector<cs::RayHit> by_raster(n), by_rays(n);
    std::vector<double> ms_raster, ms_resolve, ms_cast, ms_sh_rays, ms_sh_map;
    std::size_t px = 0, same_id = 0, shadow_rays = 0, same_shadow = 0;
    for (double t : times) {
      const Eigen::Isometry3d T = traj.T_world_base(t) * rig.T_base_camera_optical;
      const cs::PinholeView view = view_of(cam, T);
      std::vector<Eigen::Vector3f> o(n, T.translation().cast<float>()), d;
      d.reserve(n);
      for (int y = 0; y < view.height; ++y) {
        for (int x = 0; x < view.width; ++x) {
          const Eigen::Vector3d r((x - view.cx_px) / view.fx_px, (y - view.cy_px) / view.fy_px, 1.0);
          d.push_back(T.linear().cast<float>() * r.normalized().cast<float>());
        }
      }
      constexpr std::size_t kBand = 640 * 16;
      double a = thread_cpu_ms();
      scene.rasterize(view, 50.0f, keys.data());
      ms_raster.push_back(thread_cpu_ms() - a);
      a = thread_cpu_ms();
      for (std::size_t i0 = 0; i0 < n; i0 += kBand)
        scene.resolve(o.data() + i0, d.data() + i0, keys.data() + i0, std::min(kBand, n - i0), 50.0f, by_raster.data() + i0);
      ms_resolve.push_back(thread_cpu_ms() - a);
      a = thread_cpu_ms();
      for (std::size_t i0 = 0; i0 < n; i0 += kBand)
        scene.cast(o.data() + i0, d.data() + i0, std::min(kBand, n - i0), 50.0f, by_rays.data() + i0);
      ms_cast.push_back(thread_cpu_ms() - a);
      for (std::size_t i = 0; i < n; ++i) same_id += by_raster[i].instance_id == by_rays[i].instance_id;
      px += n;
      if (checksum) {
        std::printf("  rasterize(), pose t = %4.1f s: keys %016llx, resolve() hits %016llx\n", t,
                    static_cast<unsigned long long>(cornfusion::bench::fnv1a(keys.data(), keys.size() * sizeof(keys[0]))),
                    static_cast<unsigned long long>(cornfusion::bench::hits_checksum(by_raster.data(), by_raster.size())));
      }
      // The camera's shadow rays of this view (lit side of every hit), through rays and the map.
      std::vector<Eigen::Vector3f> so_, m_;
      for (std::size_t i = 0; i < n; ++i) {
        const cs::RayHit& h = by_rays[i];
        if (!h.hit) continue;
        const float c = h.normal_world.dot(sun);
        if (!(c > 0.0f || (c < 0.0f && h.object_class == 1))) continue;
        const float side = c > 0.0f ? 1.0f : -1.0f;
        const float eps = 2e-3f + 1e-4f * h.distance_m;
        so_.push_back(o[i] + d[i] * h.distance_m + h.normal_world * (side * eps) + sun * eps);
        m_.push_back(h.normal_world * side);
      }
      const std::vector<Eigen::Vector3f> sd(so_.size(), sun);
      std::vector<uint8_t> b_rays(so_.size()), b_map(so_.size());
      a = thread_cpu_ms();
      for (std::size_t i0 = 0; i0 < so_.size(); i0 += kBand)
        scene.occluded(so_.data() + i0, sd.data() + i0, std::min(kBand, so_.size() - i0), 1000.0f, b_rays.data() + i0);
      ms_sh_rays.push_back(thread_cpu_ms() - a);
      a = thread_cpu_ms();
      for (std::size_t i0 = 0; i0 < so_.size(); i0 += kBand)
        scene.occluded_parallel(sun, so_.data() + i0, m_.data() + i0, std::min(kBand, so_.size() - i0), 1000.0f, b_map.data() + i0);
      ms_sh_map.push_back(thread_cpu_ms() - a);
      for (std::size_t i = 0; i < so_.size(); ++i) same_shadow += b_rays[i] == b_map[i];
      shadow_rays += so_.size();
    }
    const Stat cast = stat_of(ms_cast), sh_rays = stat_of(ms_sh_rays);
    std::printf("primary visibility of all 307200 pixels (12 poses; instance ids agree on %.3f %% of pixels)\n",
                100.0 * static_cast<double>(same_id) / static_cast<double>(px));
    print_row("Embree cast(), 16-row bands", cast, cast.median);
    print_row("rasterize()", stat_of(ms_raster), cast.median);
    print_row("resolve()", stat_of(ms_resolve), cast.median);
    std::printf("shadows of the lit pixels (~%zu rays per frame; map and rays agree on %.3f %%)\n",
                shadow_rays / times.size(), 100.0 * static_cast<double>(same_shadow) / static_cast<double>(shadow_rays));
    print_row("shadow rays, occluded()", sh_rays, sh_rays.median);
    print_row("shadow map, occluded_parallel()", stat_of(ms_sh_map), sh_rays.median);
  }

  // ---- LiDAR sweep, IMU ---------------------------------------------------------------------------
  const cs::SpinningLidar lidar{cs::LidarParams{}};
  std::vector<double> lms;
  {
    std::mt19937_64 rng(5);
    for (int r = 0; r < rounds; ++r) {
      for (double t : times) {
        const Eigen::Isometry3d A = traj.T_world_base(t) * rig.T_base_lidar;
        const Eigen::Isometry3d B = traj.T_world_base(t + lidar.period_s()) * rig.T_base_lidar;
        const double a = thread_cpu_ms();
        const cs::LidarScan s = lidar.scan(scene, A, B, rng);
        lms.push_back(thread_cpu_ms() - a);
      }
    }
  }
  std::vector<double> ims;
  {
    cs::ImuModel imu(cs::ImuParams{}, rig.T_base_imu, 1);
    double t = 0.0;
    for (int r = 0; r < 10 * rounds; ++r) {
      const double a = thread_cpu_ms();
      for (int k = 0; k < 200; ++k) {
        const cs::ImuSample s = imu.measure(traj, t);
        (void)s;
        t += imu.period_s();
      }
      ims.push_back(thread_cpu_ms() - a);
    }
  }
  const Stat lidar_ms = stat_of(lms), imu_ms = stat_of(ims);
  std::printf("LiDAR sweep 16 x 1800 (ring-ordered casts)     %8.2f ms  (min %7.2f)\n", lidar_ms.median, lidar_ms.min);
  std::printf("IMU, one second (200 samples)                   %8.2f ms  (min %7.2f)\n", imu_ms.median, imu_ms.min);

  // ---- simulated seconds per CPU second -------------------------------------------------------------
  auto rig_line = [&](const char* what, double cam_ms, double lidar_frame_ms, double imu_s_ms) {
    const double per_s = 30.0 * cam_ms + 10.0 * lidar_frame_ms + imu_s_ms;
    std::printf("  %-26s camera %5.2f x, LiDAR %6.2f x, IMU %7.1f x; rig %6.0f ms CPU per sim s = %.2f x real time%s\n",
                what, 1000.0 / (30.0 * cam_ms), 1000.0 / (10.0 * lidar_frame_ms), 1000.0 / imu_s_ms, per_s, 1000.0 / per_s,
                per_s <= 1000.0 / 1.5 ? " (>= 1.5 x: met)" : " (< 1.5 x)");
  };
  std::printf("simulated seconds per CPU second (camera 30 Hz, LiDAR 10 Hz, IMU 200 Hz; one core)\n");
  rig_line("baseline, medians", cam_base.median, lidar_ms.median, imu_ms.median);
  rig_line("fast path, medians", cam_fast.median, lidar_ms.median, imu_ms.median);
  rig_line("fast path, minima", cam_fast.min, lidar_ms.min, imu_ms.min);
  return 0;
}
