// Ray casting the default corn field with Embree, one thread: rays per second for a camera frame
// (640×480, the D435 colour FOV 69°×42°) and a LiDAR sweep (16 rings × 1800; in firing order and ring
// by ring), per trace mode, one geometry per object vs all merged; the camera frame also through the
// raster (rasterize + resolve); plus field generation, meshing, BVH build and one-leaf update.
// The budget: camera 30 Hz + LiDAR 10 Hz at ≥ 1.5× real time on one core
// → ≥ 1.5 · (30 · 307200 + 10 · 28800) ≈ 14.3 M rays/s, before shading and noise.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "cornfusion/sim/field.hpp"
#include "cornfusion/sim/mesh.hpp"
#include "cornfusion/sim/scene.hpp"

namespace {

using namespace cornfusion::sim;
constexpr double kPi = 3.14159265358979323846;

const Field& default_field() {
  static const Field field = generate_field(FieldParams{});
  return field;
}

const std::vector<TriangleMesh>& default_meshes() {
  static const std::vector<TriangleMesh> meshes = mesh_field(default_field());
  return meshes;
}

struct Rays {
  std::vector<Eigen::Vector3f> origins, directions;
};

/// A pinhole camera in the inter-row 1 m into the field, 0.30 m up, pitched down 10°; pixels row by row,
/// or (tiled) in 4×4 tiles, so that a 16-ray packet is a square patch.
Rays make_camera_rays(bool tiled) {
    Rays r;
    const int w = 640, h = 480;
    const double fx = (w / 2.0) / std::tan(69.0 / 2.0 * kPi / 180.0);
    const double fy = (h / 2.0) / std::tan(42.0 / 2.0 * kPi / 180.0);
    const Eigen::Matrix3d R_world_cam =
        (Eigen::AngleAxisd(10.0 * kPi / 180.0, Eigen::Vector3d::UnitY()) *
         (Eigen::Matrix3d() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished());  // optical (z fwd, x right, y down) → world
    const Eigen::Vector3f o(1.0f, 0.0f, 0.30f);
    auto add = [&](int u, int v) {
      const Eigen::Vector3d d_cam((u + 0.5 - w / 2.0) / fx, (v + 0.5 - h / 2.0) / fy, 1.0);
      r.origins.push_back(o);
      r.directions.push_back((R_world_cam * d_cam.normalized()).cast<float>());
    };
    if (!tiled) {
      for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u) add(u, v);
    } else {
      for (int ty = 0; ty < h; ty += 4)
        for (int tx = 0; tx < w; tx += 4)
          for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 4; ++x) add(tx + x, ty + y);
    }
    return r;
}

const Rays& camera_rays() {
  static const Rays rays = make_camera_rays(false);
  return rays;
}

const Rays& camera_rays_tiled() {
  static const Rays rays = make_camera_rays(true);
  return rays;
}

/// A 16-ring LiDAR (±15°) at 0.45 m, 1800 azimuth steps; ring by ring within each azimuth column, as it fires.
const Rays& lidar_rays() {
  static const Rays rays = [] {
    Rays r;
    const Eigen::Vector3f o(1.0f, 0.0f, 0.45f);
    for (int a = 0; a < 1800; ++a) {
      const double az = 2.0 * kPi * a / 1800.0;
      for (int ring = 0; ring < 16; ++ring) {
        const double el = (-15.0 + 2.0 * ring) * kPi / 180.0;
        r.origins.push_back(o);
        r.directions.push_back(
            Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)).cast<float>());
      }
    }
    return r;
  }();
  return rays;
}

/// The pinhole view of make_camera_rays() (for the raster).
PinholeView camera_view() {
  const int w = 640, h = 480;
  PinholeView v;
  v.width = w;
  v.height = h;
  v.fx_px = (w / 2.0) / std::tan(69.0 / 2.0 * kPi / 180.0);
  v.fy_px = (h / 2.0) / std::tan(42.0 / 2.0 * kPi / 180.0);
  v.cx_px = w / 2.0 - 0.5;
  v.cy_px = h / 2.0 - 0.5;
  v.R_world_optical = Eigen::AngleAxisd(10.0 * kPi / 180.0, Eigen::Vector3d::UnitY()) *
                      (Eigen::Matrix3d() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished();
  v.origin_world = Eigen::Vector3d(1.0, 0.0, 0.30);
  return v;
}

/// The LiDAR rays ring by ring (1800 consecutive azimuths of one ring), as SpinningLidar casts them.
const Rays& lidar_rays_by_ring() {
  static const Rays rays = [] {
    const Rays& fired = lidar_rays();
    Rays r;
    for (std::size_t ring = 0; ring < 16; ++ring) {
      for (std::size_t a = 0; a < 1800; ++a) {
        r.origins.push_back(fired.origins[a * 16 + ring]);
        r.directions.push_back(fired.directions[a * 16 + ring]);
      }
    }
    return r;
  }();
  return rays;
}

const EmbreeScene& scene(TraceMode mode, bool merged, bool coherent) {
  static std::unique_ptr<EmbreeScene> scenes[5][2][2];
  auto& s = scenes[static_cast<int>(mode)][merged ? 1 : 0][coherent ? 1 : 0];
  if (!s) {
    EmbreeSceneOptions opt;
    opt.trace = mode;
    opt.coherent = coherent;
    s = merged ? std::make_unique<EmbreeScene>(std::vector<TriangleMesh>{merge(default_meshes())}, opt)
               : std::make_unique<EmbreeScene>(default_meshes(), opt);
  }
  return *s;
}

void run_rays(benchmark::State& state, const Rays& rays, float max_range) {
  const auto mode = static_cast<TraceMode>(state.range(0));
  const bool merged = state.range(1) != 0;
  const bool coherent = state.range(2) != 0;
  const EmbreeScene& s = scene(mode, merged, coherent);
  std::vector<RayHit> hits(rays.origins.size());
  for (auto _ : state) {
    s.cast(rays.origins.data(), rays.directions.data(), rays.origins.size(), max_range, hits.data());
    benchmark::DoNotOptimize(hits.data());
  }
  std::size_t n_hit = 0;
  for (const auto& h : hits) n_hit += h.hit;
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(rays.origins.size()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["hit_fraction"] = static_cast<double>(n_hit) / static_cast<double>(hits.size());
  state.counters["triangles"] = static_cast<double>(s.triangle_count());
  state.counters["geometries"] = static_cast<double>(s.geometry_count());
}

void BM_CameraFrame(benchmark::State& state) { run_rays(state, camera_rays(), 10.0f); }
void BM_LidarSweepByRing(benchmark::State& state) { run_rays(state, lidar_rays_by_ring(), 150.0f); }

/// The same camera rays answered by rasterize() + resolve() (row-major pixels, 16-row bands as
/// RgbdCamera resolves them); the counter `agree` is the fraction of rays with Embree's instance id.
void BM_CameraFrameRaster(benchmark::State& state) {
  const EmbreeScene& s = scene(TraceMode::kAuto, false, true);
  const Rays& rays = camera_rays();
  const PinholeView view = camera_view();
  std::vector<uint32_t> keys(rays.origins.size());
  std::vector<RayHit> hits(rays.origins.size());
  constexpr std::size_t kBand = 640 * 16;
  for (auto _ : state) {
    s.rasterize(view, 10.0f, keys.data());
    for (std::size_t i0 = 0; i0 < keys.size(); i0 += kBand) {
      s.resolve(rays.origins.data() + i0, rays.directions.data() + i0, keys.data() + i0, kBand, 10.0f, hits.data() + i0);
    }
    benchmark::DoNotOptimize(hits.data());
  }
  std::vector<RayHit> ref(rays.origins.size());
  s.cast(rays.origins.data(), rays.directions.data(), rays.origins.size(), 10.0f, ref.data());
  std::size_t same = 0;
  for (std::size_t i = 0; i < ref.size(); ++i) same += ref[i].instance_id == hits[i].instance_id;
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(rays.origins.size()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["agree"] = static_cast<double>(same) / static_cast<double>(ref.size());
}
BENCHMARK(BM_CameraFrameRaster)->Unit(benchmark::kMillisecond);
void BM_CameraFrameTiled(benchmark::State& state) { run_rays(state, camera_rays_tiled(), 10.0f); }
void BM_LidarSweep(benchmark::State& state) { run_rays(state, lidar_rays(), 150.0f); }

// Args: trace mode (1 single, 2 packet4, 3 packet8, 4 packet16), merged, coherent.
void modes(benchmark::internal::Benchmark* b) {
  for (int mode = 1; mode <= 4; ++mode) b->Args({mode, 0, 1});
  b->Args({1, 0, 0});
  b->Args({4, 0, 0});
  b->Args({4, 1, 1});
  b->Args({1, 1, 1});
  b->Unit(benchmark::kMillisecond);
}
BENCHMARK(BM_CameraFrame)->Apply(modes);
BENCHMARK(BM_CameraFrameTiled)->Args({3, 0, 1})->Args({4, 0, 1})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LidarSweep)->Apply(modes);
BENCHMARK(BM_LidarSweepByRing)->Args({4, 0, 1})->Args({1, 0, 1})->Unit(benchmark::kMillisecond);

void BM_GenerateField(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(generate_field(FieldParams{}));
}
BENCHMARK(BM_GenerateField)->Unit(benchmark::kMillisecond);

void BM_MeshField(benchmark::State& state) {
  const Field& f = default_field();
  for (auto _ : state) benchmark::DoNotOptimize(mesh_field(f));
}
BENCHMARK(BM_MeshField)->Unit(benchmark::kMillisecond);

// Arg: build quality 0 low, 1 medium, 2 high.
void BM_BuildScene(benchmark::State& state) {
  static const char* quality[] = {"low", "medium", "high"};
  EmbreeSceneOptions opt;
  opt.build_quality = quality[state.range(0)];
  for (auto _ : state) {
    EmbreeScene s(default_meshes(), opt);
    benchmark::DoNotOptimize(s.triangle_count());
  }
}
BENCHMARK(BM_BuildScene)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

void BM_CameraFrameByQuality(benchmark::State& state) {
  static const char* quality[] = {"low", "medium", "high"};
  EmbreeSceneOptions opt;
  opt.build_quality = quality[state.range(0)];
  const EmbreeScene s(default_meshes(), opt);
  const Rays& rays = camera_rays();
  std::vector<RayHit> hits(rays.origins.size());
  for (auto _ : state) {
    s.cast(rays.origins.data(), rays.directions.data(), rays.origins.size(), 10.0f, hits.data());
    benchmark::DoNotOptimize(hits.data());
  }
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(rays.origins.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_CameraFrameByQuality)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

/// One leaf re-meshed after a (simulated) gripper move: update_object + scene recommit.
/// Arg: 0 static scene (full rebuild), 1 dynamic scene (two-level BVH).
void BM_UpdateLeaf(benchmark::State& state) {
  EmbreeSceneOptions opt;
  opt.dynamic = state.range(0) != 0;
  EmbreeScene s(default_meshes(), opt);
  const Plant& pl = default_field().plants[3];
  const Leaf& leaf = pl.leaves[2];
  TriangleMesh a = mesh_leaf(leaf, pl.plant_id);
  TriangleMesh b = a;
  for (auto& v : b.vertices_world) v.z() += 0.01f;
  bool flip = false;
  for (auto _ : state) {
    s.update_object(leaf.instance_id, flip ? a : b);
    flip = !flip;
  }
}
BENCHMARK(BM_UpdateLeaf)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

/// The camera frame on a dynamic (two-level) scene, packets of 16: the price of cheap updates.
void BM_CameraFrameDynamic(benchmark::State& state) {
  EmbreeSceneOptions opt;
  opt.dynamic = true;
  const EmbreeScene s(default_meshes(), opt);
  const Rays& rays = camera_rays();
  std::vector<RayHit> hits(rays.origins.size());
  for (auto _ : state) {
    s.cast(rays.origins.data(), rays.directions.data(), rays.origins.size(), 10.0f, hits.data());
    benchmark::DoNotOptimize(hits.data());
  }
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(rays.origins.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_CameraFrameDynamic)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
