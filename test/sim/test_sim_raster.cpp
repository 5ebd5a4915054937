// The camera's fast path (raster_caster.hpp): rasterised primary visibility and the sun shadow map
// against Embree rays over the default field; near-plane handling, watertight edges, updates.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <cstdio>
#include <cmath>
#include <memory>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "cornfusion/sim/camera.hpp"
#include "cornfusion/sim/field.hpp"
#include "cornfusion/sim/mesh.hpp"
#include "cornfusion/sim/raster.hpp"
#include "cornfusion/sim/rig.hpp"
#include "cornfusion/sim/scene.hpp"
#include "cornfusion/sim/shadow_map.hpp"
#include "cornfusion/sim/trajectory.hpp"

namespace cornfusion::sim {
namespace {

const Field& default_field() {
  static const Field field = generate_field(FieldParams{});
  return field;
}

/// The default field's scene (one per test binary; the shadow-map tests build its map).
EmbreeScene& default_scene() {
  static EmbreeScene scene(mesh_field(default_field()));
  return scene;
}

/// The rig's colour camera along the default trajectory (start x = -0.3 m, 0.1 m/s) at `t_s`.
Eigen::Isometry3d camera_pose(double t_s) {
  TrajectoryParams tp;
  tp.start_x_m = -0.3;
  const Trajectory traj(tp);
  return traj.T_world_base(t_s) * make_extrinsics(RigParams{}).T_base_camera_optical;
}

/// Noise-free camera (the truth images and the colour are then functions of the hits alone).
CameraParams quiet(CameraVisibility visibility, ShadowMethod shadows) {
  CameraParams p;
  p.color_noise_std = 0.0;
  p.visibility = visibility;
  p.shadow_method = shadows;
  return p;
}

PinholeView view_of(const RgbdCamera& cam, const Eigen::Isometry3d& T_world_optical) {
  return pinhole_view(cam.intrinsics(), T_world_optical);
}

/// Pixel rays of a view, row-major, as RgbdCamera makes them.
void pixel_rays(const PinholeView& v, std::vector<Eigen::Vector3f>* o, std::vector<Eigen::Vector3f>* d) {
  o->assign(static_cast<std::size_t>(v.width) * static_cast<std::size_t>(v.height), v.origin_world.cast<float>());
  d->clear();
  const Eigen::Matrix3f R = v.R_world_optical.cast<float>();
  for (int y = 0; y < v.height; ++y) {
    for (int x = 0; x < v.width; ++x) {
      const Eigen::Vector3d r((x - v.cx_px) / v.fx_px, (y - v.cy_px) / v.fy_px, 1.0);
      d->push_back(R * r.normalized().cast<float>());
    }
  }
}

/// How two sets of hits of the same rays compare. Pixel centres on a triangle edge may go to either
/// triangle (the raster is watertight, Embree's float test occasionally lets such a ray through to
/// what lies behind), so the depth and normal checks count pixels instead of taking the worst one.
struct Agreement {
  double ids = 0.0;             ///< fraction of rays with the same instance id
  double depth_off = 0.0;       ///< fraction of rays with the same id but distances > 1 mm apart
  double normal_off = 0.0;      ///< fraction of rays with the same id but normals > 2.6 deg apart
  bool labels_equal = true;     ///< class and plant id equal wherever the ids agree
};

Agreement compare(const std::vector<RayHit>& a, const std::vector<RayHit>& b) {
  Agreement r;
  std::size_t same = 0, depth_off = 0, normal_off = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].instance_id != b[i].instance_id) continue;
    ++same;
    if (!a[i].hit) continue;
    depth_off += std::fabs(a[i].distance_m - b[i].distance_m) > 1e-3f;
    normal_off += a[i].normal_world.dot(b[i].normal_world) < 0.999f;
    r.labels_equal = r.labels_equal && a[i].object_class == b[i].object_class && a[i].plant_id == b[i].plant_id;
  }
  const auto total = static_cast<double>(a.size());
  r.ids = static_cast<double>(same) / total;
  r.depth_off = static_cast<double>(depth_off) / total;
  r.normal_off = static_cast<double>(normal_off) / total;
  return r;
}

/// rasterize() + resolve() vs cast() over one view.
Agreement raster_vs_rays(const EmbreeScene& scene, const PinholeView& view, float max_range_m = 50.0f) {
  std::vector<Eigen::Vector3f> o, d;
  pixel_rays(view, &o, &d);
  std::vector<uint32_t> keys(o.size());
  EXPECT_TRUE(scene.rasterize(view, max_range_m, keys.data()));
  std::vector<RayHit> fast(o.size()), rays(o.size());
  scene.resolve(o.data(), d.data(), keys.data(), o.size(), max_range_m, fast.data());
  scene.cast(o.data(), d.data(), o.size(), max_range_m, rays.data());
  return compare(fast, rays);
}

// ---- primary visibility ---------------------------------------------------------------------------

TEST(SimRaster, ResolvedHitsMatchEmbreeRaysOnTheDefaultField) {
  const RgbdCamera cam{CameraParams{}};
  for (double t : {0.0, 7.0, 15.0, 22.0}) {
    const Agreement a = raster_vs_rays(default_scene(), view_of(cam, camera_pose(t)));
    EXPECT_GE(a.ids, 0.995) << "t " << t;
    EXPECT_LE(a.depth_off, 1e-4) << "t " << t;  // 30 of 307200 pixels: edge ties within one object
    EXPECT_LE(a.normal_off, 1e-3) << "t " << t;
    EXPECT_TRUE(a.labels_equal) << "t " << t;
  }
}

// resolve() takes four pixels a step where it can (SSE2) and single pixels elsewhere: the same keys give the
// same hits and sun answers bit for bit whether resolved as one batch or one pixel at a time.
TEST(SimRaster, ResolveGivesTheSameHitsInOneBatchAsOneByOne) {
  const RgbdCamera cam{CameraParams{}};
  const EmbreeScene& scene = default_scene();
  const Eigen::Vector3f sun = Illumination{}.sun_direction_world.normalized().cast<float>();
  const PinholeView view = view_of(cam, camera_pose(7.0));
  std::vector<Eigen::Vector3f> o, d;
  pixel_rays(view, &o, &d);
  std::vector<uint32_t> keys(o.size());
  ASSERT_TRUE(scene.rasterize(view, 50.0f, keys.data()));
  std::vector<RayHit> batch(o.size()), single(o.size());
  std::vector<uint8_t> batch_sun(o.size()), single_sun(o.size());
  scene.resolve(o.data(), d.data(), keys.data(), o.size(), 50.0f, batch.data(), &sun, batch_sun.data());
  std::size_t hits = 0, known = 0;
  for (std::size_t i = 0; i < o.size(); ++i) {
    scene.resolve(&o[i], &d[i], &keys[i], 1, 50.0f, &single[i], &sun, &single_sun[i]);
    const RayHit& a = batch[i];
    const RayHit& b = single[i];
    hits += a.hit;
    known += batch_sun[i] != RasterCaster::kSunAsk;
    ASSERT_TRUE(a.hit == b.hit && a.distance_m == b.distance_m && a.normal_world == b.normal_world &&
                a.instance_id == b.instance_id && a.object_class == b.object_class && a.plant_id == b.plant_id)
        << "pixel " << i;
    ASSERT_EQ(batch_sun[i], single_sun[i]) << "pixel " << i;
  }
  EXPECT_GT(hits, o.size() / 2);
  EXPECT_GT(known, hits * 9 / 10);
}

TEST(SimRaster, CameraImagesMatchTheRayCastCamera) {
  const RgbdCamera rays(quiet(CameraVisibility::kRays, ShadowMethod::kRays));
  const RgbdCamera fast(quiet(CameraVisibility::kRaster, ShadowMethod::kRays));
  Illumination light;
  light.cast_shadows = false;
  for (double t : {3.0, 18.0}) {
    std::mt19937_64 rng_a(5), rng_b(5);
    const RgbdFrame a = rays.render(default_scene(), camera_pose(t), light, rng_a);
    const RgbdFrame b = fast.render(default_scene(), camera_pose(t), light, rng_b);
    const cv::Mat same = a.instance_id == b.instance_id;
    EXPECT_GE(cv::countNonZero(same), static_cast<int>(0.995 * static_cast<double>(a.instance_id.total()))) << "t " << t;
    cv::Mat dz;
    cv::absdiff(a.true_depth_m, b.true_depth_m, dz);
    EXPECT_LE(cv::countNonZero((dz > 1e-3) & same), 30) << "t " << t;  // edge ties (see Agreement)
    EXPECT_EQ(cv::countNonZero((a.object_class != b.object_class) & same), 0) << "t " << t;
    // Colour: same up to rounding of the normals (one digital number) where the ids agree.
    cv::Mat drgb;
    cv::absdiff(a.rgb8, b.rgb8, drgb);
    const cv::Mat off = (drgb.reshape(1, drgb.rows * drgb.cols) > 1);
    EXPECT_LE(cv::countNonZero(off), static_cast<int>(0.01 * static_cast<double>(a.instance_id.total()))) << "t " << t;
  }
}

TEST(SimRaster, SameSeedGivesBitIdenticalFastFrames) {
  const RgbdCamera cam{CameraParams{}};  // defaults: raster + shadow map, with noise
  auto render = [&](uint64_t seed) {
    std::mt19937_64 rng(seed);
    return cam.render(default_scene(), camera_pose(5.0), Illumination{}, rng);
  };
  const RgbdFrame a = render(11), b = render(11), c = render(12);
  EXPECT_EQ(cv::norm(a.rgb8, b.rgb8, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.depth_mm, b.depth_mm, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.instance_id, b.instance_id, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a.rgb8, c.rgb8, cv::NORM_L1), 0.0);
}

// ---- near plane, edges, give-up ---------------------------------------------------------------------

/// One labelled mesh (instance `id`, soil class) from triangles.
TriangleMesh mesh_of(const std::vector<Eigen::Vector3f>& v, const std::vector<std::array<uint32_t, 3>>& t, uint32_t id) {
  TriangleMesh m;
  m.vertices_world = v;
  m.triangles = t;
  m.instance_ids.assign(t.size(), id);
  m.object_classes.assign(t.size(), 0);
  m.plant_ids.assign(t.size(), 0);
  return m;
}

PinholeView small_view(const Eigen::Isometry3d& T_world_optical, int width = 160, int height = 120) {
  return pinhole_view(pinhole_from_fov(width, height, 69.4, 42.5), T_world_optical);
}

TEST(SimRaster, TrianglesCrossingOrBehindTheCameraMatchRays) {
  // Optical frame = world. A floor triangle reaching 2 m behind the camera (crosses z = 0), one wholly
  // behind it, and a wall triangle in front.
  const EmbreeScene scene({mesh_of({{-3, 0.3f, -2}, {3, 0.3f, -2}, {0, 0.3f, 6}}, {{0, 1, 2}}, 1),
                           mesh_of({{-1, -1, -0.5f}, {1, -1, -0.5f}, {0, 1, -0.2f}}, {{0, 1, 2}}, 2),
                           mesh_of({{-2, -2, 3}, {2, -2, 3}, {0, 2, 3}}, {{0, 1, 2}}, 3)});
  for (double yaw_deg : {0.0, 40.0, 80.0}) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw_deg * 3.14159265358979 / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Agreement a = raster_vs_rays(scene, small_view(T));
    EXPECT_GE(a.ids, 0.99) << "yaw " << yaw_deg;  // only pixels on triangle edges may differ
    EXPECT_EQ(a.depth_off, 0.0) << "yaw " << yaw_deg;
  }
}

TEST(SimRaster, ATriangleThroughTheOpticalCentreFallsBackToRays) {
  const EmbreeScene scene({mesh_of({{-1, 0, -1}, {1, 0, -1}, {0, 0, 1}}, {{0, 1, 2}}, 1),  // contains the origin
                           mesh_of({{-2, -2, 3}, {2, -2, 3}, {0, 2, 3}}, {{0, 1, 2}}, 2)});
  const PinholeView view = small_view(Eigen::Isometry3d::Identity());
  std::vector<uint32_t> keys(static_cast<std::size_t>(view.width * view.height));
  EXPECT_FALSE(scene.rasterize(view, 50.0f, keys.data()));
  // The camera then casts rays: the same frame as with visibility = kRays.
  CameraParams p = quiet(CameraVisibility::kRaster, ShadowMethod::kRays);
  p.width = 160;
  p.height = 120;
  const RgbdCamera fast(p);
  p.visibility = CameraVisibility::kRays;
  const RgbdCamera rays(p);
  std::mt19937_64 ra(1), rb(1);
  const RgbdFrame a = fast.render(scene, Eigen::Isometry3d::Identity(), Illumination{}, ra);
  const RgbdFrame b = rays.render(scene, Eigen::Isometry3d::Identity(), Illumination{}, rb);
  EXPECT_EQ(cv::norm(a.instance_id, b.instance_id, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.depth_mm, b.depth_mm, cv::NORM_INF), 0.0);
}

TEST(SimRaster, SharedEdgesLeaveNoCracks) {
  // A fan of 64 thin triangles around (0, 0, 2) covering the whole view, and a far wall behind it: no
  // pixel may see the wall through a crack between two fan triangles.
  std::vector<Eigen::Vector3f> v{{0.0f, 0.0f, 2.0f}};
  std::vector<std::array<uint32_t, 3>> t;
  for (uint32_t k = 0; k < 64; ++k) {
    const double a = 2.0 * 3.14159265358979 * k / 64.0;
    v.emplace_back(static_cast<float>(10.0 * std::cos(a)), static_cast<float>(10.0 * std::sin(a)), 2.0f + 0.01f * static_cast<float>(k));
    t.push_back({0u, 1u + k, 1u + (k + 1) % 64});
  }
  const EmbreeScene scene({mesh_of(v, t, 1), mesh_of({{-50, -50, 20}, {50, -50, 20}, {0, 50, 20}}, {{0, 1, 2}}, 2)});
  const PinholeView view = small_view(Eigen::Isometry3d::Identity());
  std::vector<uint32_t> keys(static_cast<std::size_t>(view.width * view.height));
  ASSERT_TRUE(scene.rasterize(view, 50.0f, keys.data()));
  std::vector<Eigen::Vector3f> o, d;
  pixel_rays(view, &o, &d);
  std::vector<RayHit> hits(o.size());
  scene.resolve(o.data(), d.data(), keys.data(), o.size(), 50.0f, hits.data());
  for (std::size_t i = 0; i < hits.size(); ++i) ASSERT_EQ(hits[i].instance_id, 1u) << "pixel " << i;
}

/// A closed box of half size h around c, its 12 triangles wound outward.
void closed_box(const Eigen::Vector3f& c, float h, std::vector<Eigen::Vector3f>* v, std::vector<std::array<uint32_t, 3>>* t) {
  for (int k = 0; k < 8; ++k)
    v->push_back(c + h * Eigen::Vector3f((k & 1) != 0 ? 1.0f : -1.0f, (k & 2) != 0 ? 1.0f : -1.0f, (k & 4) != 0 ? 1.0f : -1.0f));
  // Per face its corners in order round the face; the winding is fixed below.
  const uint32_t faces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    for (const std::array<uint32_t, 3>& tri : {std::array<uint32_t, 3>{f[0], f[1], f[2]}, std::array<uint32_t, 3>{f[0], f[2], f[3]}}) {
      const Eigen::Vector3f a = (*v)[tri[0]], b = (*v)[tri[1]], d = (*v)[tri[2]];
      const bool outward = (b - a).cross(d - a).dot((a + b + d) / 3.0f - c) > 0.0f;
      t->push_back(outward ? tri : std::array<uint32_t, 3>{tri[0], tri[2], tri[1]});
    }
  }
}

TEST(SimRaster, ClosedMeshesSkipOnlyTheirBackFaces) {
  // A closed box 3 m in front of the camera and a wall behind it.
  std::vector<Eigen::Vector3f> box_v;
  std::vector<std::array<uint32_t, 3>> box_t;
  closed_box({0.2f, -0.1f, 3.0f}, 0.5f, &box_v, &box_t);
  std::vector<std::array<uint32_t, 3>> inward = box_t;
  for (auto& t : inward) std::swap(t[1], t[2]);
  const std::vector<Eigen::Vector3f> wall_v{{-50, -50, 10}, {50, -50, 10}, {0, 50, 10}};
  const std::vector<std::array<uint32_t, 3>> wall_t{{0, 1, 2}};
  // Per pixel: 100 x object + triangle, or -1.
  auto seen = [&](const std::vector<std::array<uint32_t, 3>>& box, bool closed) {
    TriangleRaster r;
    r.set_object(0, box_v, box, closed);
    r.set_object(1, wall_v, wall_t);
    r.commit();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, 2, 0).normalized()).toRotationMatrix();
    const PinholeView view = small_view(T);
    std::vector<uint32_t> keys(static_cast<std::size_t>(view.width * view.height));
    EXPECT_TRUE(r.render(view, 50.0f, keys.data()));
    std::vector<int> out;
    for (uint32_t k : keys) out.push_back(k == TriangleRaster::kNoKey ? -1 : static_cast<int>(100 * r.slot(k).object + r.slot(k).triangle));
    return out;
  };
  // Wound outward and seen from outside: the same triangle at every pixel with and without culling.
  const std::vector<int> all = seen(box_t, false);
  EXPECT_EQ(seen(box_t, true), all);
  const auto box_px = std::count_if(all.begin(), all.end(), [](int k) { return k >= 0 && k < 100; });
  EXPECT_GT(box_px, 1000);
  EXPECT_GT(std::count(all.begin(), all.end(), 100), 1000);  // the wall
  // Wound inward (against the contract) the near faces count as back faces and are skipped: the box's
  // pixels show its far faces, so the culling is really on.
  const std::vector<int> culled = seen(inward, true);
  EXPECT_EQ(seen(inward, false), all);
  std::ptrdiff_t moved = 0;
  for (std::size_t i = 0; i < all.size(); ++i) moved += all[i] >= 0 && all[i] < 100 && culled[i] != all[i];
  EXPECT_GT(moved, box_px * 9 / 10);
}

TEST(SimRaster, OddImageSizesMatchRays) {
  // Rows that are not a multiple of 4 pixels (the raster pads them) and tiny images, on the default field.
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{157, 101}, {3, 2}, {1, 1}, {642, 5}}) {
    const Agreement a = raster_vs_rays(default_scene(), small_view(camera_pose(4.0), w, h));
    EXPECT_GE(a.ids, w * h > 100 ? 0.99 : 1.0) << w << " x " << h;
    EXPECT_EQ(a.depth_off, 0.0) << w << " x " << h;
  }
}

TEST(SimRaster, MaxRangeCutsFarTriangles) {
  const EmbreeScene scene({mesh_of({{-2, -2, 3}, {2, -2, 3}, {0, 2, 3}}, {{0, 1, 2}}, 1)});
  const PinholeView view = small_view(Eigen::Isometry3d::Identity());
  std::vector<uint32_t> keys(static_cast<std::size_t>(view.width * view.height));
  ASSERT_TRUE(scene.rasterize(view, 2.5f, keys.data()));
  for (uint32_t k : keys) ASSERT_EQ(k, RasterCaster::kMissKey);
}

TEST(SimRaster, RasterOffMeansNoRasterize) {
  EmbreeSceneOptions opt;
  opt.raster = false;
  const EmbreeScene scene({mesh_of({{-2, -2, 3}, {2, -2, 3}, {0, 2, 3}}, {{0, 1, 2}}, 1)}, opt);
  const PinholeView view = small_view(Eigen::Isometry3d::Identity());
  std::vector<uint32_t> keys(static_cast<std::size_t>(view.width * view.height));
  EXPECT_FALSE(scene.rasterize(view, 50.0f, keys.data()));
}

TEST(SimRaster, RejectsOutOfRangeIndices) {
  TriangleRaster r;
  EXPECT_THROW(r.set_object(0, {{0, 0, 0}, {1, 0, 0}}, {{0, 1, 2}}), std::invalid_argument);
  EXPECT_THROW(r.set_object(0x80000000u, {}, {}), std::invalid_argument);
}

// ---- shadows ---------------------------------------------------------------------------------------

/// The shadow ray of one hit as RgbdCamera makes it (origin lifted off the lit side, the receiver normal on
/// that side); false for a hit that needs none (a miss, or facing away from the sun unless a leaf).
bool shadow_ray_of(const RayHit& h, const Eigen::Vector3f& o, const Eigen::Vector3f& d, const Eigen::Vector3f& sun,
                   Eigen::Vector3f* origin, Eigen::Vector3f* normal) {
  if (!h.hit) return false;
  const float c = h.normal_world.dot(sun);
  if (!(c > 0.0f || (c < 0.0f && h.object_class == 1))) return false;
  const float side = c > 0.0f ? 1.0f : -1.0f;
  const float eps = 2e-3f + 1e-4f * h.distance_m;
  *origin = o + d * h.distance_m + h.normal_world * (side * eps) + sun * eps;
  *normal = h.normal_world * side;
  return true;
}

/// Shadow-ray origins and receiver normals of a view's lit hits, as RgbdCamera makes them.
void shadow_rays(const EmbreeScene& scene, const PinholeView& view, const Eigen::Vector3f& sun,
                 std::vector<Eigen::Vector3f>* so, std::vector<Eigen::Vector3f>* normals) {
  std::vector<Eigen::Vector3f> o, d;
  pixel_rays(view, &o, &d);
  std::vector<RayHit> hits(o.size());
  scene.cast(o.data(), d.data(), o.size(), 50.0f, hits.data());
  so->clear();
  normals->clear();
  Eigen::Vector3f origin, normal;
  for (std::size_t i = 0; i < hits.size(); ++i) {
    if (!shadow_ray_of(hits[i], o[i], d[i], sun, &origin, &normal)) continue;
    so->push_back(origin);
    normals->push_back(normal);
  }
}

/// Fraction of shadow rays where occluded_parallel() (the map) and occluded() (rays) agree; with
/// `at_edge`, also the fraction of the disagreeing rays that lie at a shadow edge: a ray from a point
/// 1.5 texels (6 mm) beside the origin, across the sun, gives the map's answer.
double shadow_agreement(const EmbreeScene& scene, const PinholeView& view, const Eigen::Vector3f& sun,
                        double* at_edge = nullptr) {
  std::vector<Eigen::Vector3f> so, normals;
  shadow_rays(scene, view, sun, &so, &normals);
  std::vector<uint8_t> by_map(so.size()), by_rays(so.size());
  scene.occluded_parallel(sun, so.data(), normals.data(), so.size(), 1000.0f, by_map.data());
  const std::vector<Eigen::Vector3f> dirs(so.size(), sun);
  scene.occluded(so.data(), dirs.data(), so.size(), 1000.0f, by_rays.data());
  std::size_t same = 0;
  for (std::size_t i = 0; i < so.size(); ++i) same += by_map[i] == by_rays[i];
  if (at_edge != nullptr) {
    const Eigen::Vector3f e1 = sun.unitOrthogonal(), e2 = sun.cross(e1);
    std::size_t off = 0, edge = 0;
    for (std::size_t i = 0; i < so.size(); ++i) {
      if (by_map[i] == by_rays[i]) continue;
      ++off;
      const Eigen::Vector3f o[4] = {so[i] + 0.006f * e1, so[i] - 0.006f * e1, so[i] + 0.006f * e2, so[i] - 0.006f * e2};
      const Eigen::Vector3f d[4] = {sun, sun, sun, sun};
      uint8_t b[4];
      scene.occluded(o, d, 4, 1000.0f, b);
      edge += b[0] == by_map[i] || b[1] == by_map[i] || b[2] == by_map[i] || b[3] == by_map[i];
    }
    *at_edge = off == 0 ? 1.0 : static_cast<double>(edge) / static_cast<double>(off);
  }
  return so.empty() ? 1.0 : static_cast<double>(same) / static_cast<double>(so.size());
}

TEST(SimShadowMap, AgreesWithShadowRaysOnTheDefaultField) {
  const Eigen::Vector3f sun = Illumination{}.sun_direction_world.normalized().cast<float>();
  const RgbdCamera cam{CameraParams{}};
  // The default edge_margin 0.5: the map answers every ray it can (an edge lies within half a texel, 2 mm,
  // of where rays put it: less than the sun's penumbra, 0.53 deg, which the simulator does not model, for
  // occluders more than 0.2 m above); so the rays that disagree lie at shadow edges (~95 % within 6 mm of
  // one; the rest mostly at occluders thinner than a texel, which slip between the map's lines).
  for (double t : {0.0, 11.0, 21.0}) {
    double at_edge = 0.0;
    const double same = shadow_agreement(default_scene(), view_of(cam, camera_pose(t)), sun, &at_edge);
    std::printf("t %.0f s: map and rays agree on %.3f %% of the shadow rays, %.2f %% of the others at an edge\n", t,
                100.0 * same, 100.0 * at_edge);
    EXPECT_GE(same, 0.975) << "t " << t;
    EXPECT_GE(at_edge, 0.9) << "t " << t;
  }
  Eigen::Vector3f built = Eigen::Vector3f::Zero();
  ASSERT_TRUE(default_scene().shadow_map_direction(&built));
  EXPECT_EQ(built, sun);
  // Another sun direction: no map for it, so the rays answer (exactly).
  const Eigen::Vector3f other = Eigen::Vector3f(-0.5f, 0.2f, 0.8f).normalized();
  EXPECT_EQ(shadow_agreement(default_scene(), view_of(cam, camera_pose(5.0)), other), 1.0);
  // edge_margin 0.25: rays for the band around the edges, so (but for occluders thinner than a texel) the
  // rays' answers.
  EmbreeSceneOptions exact;
  exact.shadow_map.edge_margin = 0.25f;
  const EmbreeScene scene(mesh_field(default_field()), exact);
  for (double t : {0.0, 21.0}) EXPECT_GE(shadow_agreement(scene, view_of(cam, camera_pose(t)), sun), 0.99) << "t " << t;
}

/// A view's pixel rays, rasterised and resolved with the sun's answers (RgbdCamera's path).
struct SunView {
  std::vector<Eigen::Vector3f> o, d;
  std::vector<uint32_t> keys;
  std::vector<RayHit> hits;
  std::vector<uint8_t> answers;  ///< resolve()'s sun answers
  bool rasterized = false;       ///< rasterize() succeeded (else the rest is unspecified)
};

SunView resolve_with_sun(const EmbreeScene& scene, const PinholeView& view, const Eigen::Vector3f& sun) {
  SunView v;
  pixel_rays(view, &v.o, &v.d);
  v.keys.resize(v.o.size());
  v.hits.resize(v.o.size());
  v.answers.resize(v.o.size());
  v.rasterized = scene.rasterize(view, 50.0f, v.keys.data());
  scene.resolve(v.o.data(), v.d.data(), v.keys.data(), v.o.size(), 50.0f, v.hits.data(), &sun, v.answers.data());
  return v;
}

/// The camera's shadow answers for a view's lit hits (RgbdCamera's path: resolve()'s sun answers where the
/// scene knows them from the hit's triangle, occluded_parallel() for the rest) against shadow rays.
struct SunAgreement {
  std::size_t receivers = 0;   ///< hits that need a shadow answer
  std::size_t known = 0;       ///< of them, answered by resolve() (lit or shadowed triangle, or its lattice)
  std::size_t known_same = 0;  ///< of those, the same answer as the ray's
  std::size_t known_map = 0;   ///< of those, the same answer as the map's query() for the point
  std::size_t same = 0;        ///< of all receivers, the same answer as the ray's
};

SunAgreement sun_agreement(const EmbreeScene& scene, const PinholeView& view, const Eigen::Vector3f& sun) {
  const SunView v = resolve_with_sun(scene, view, sun);
  EXPECT_TRUE(v.rasterized);
  const std::vector<Eigen::Vector3f>& o = v.o;
  const std::vector<Eigen::Vector3f>& d = v.d;
  const std::vector<RayHit>& hits = v.hits;
  const std::vector<uint8_t>& known = v.answers;
  std::vector<Eigen::Vector3f> so, normals;
  std::vector<uint8_t> answer_known;
  Eigen::Vector3f origin, normal;
  for (std::size_t i = 0; i < hits.size(); ++i) {
    if (!shadow_ray_of(hits[i], o[i], d[i], sun, &origin, &normal)) continue;
    so.push_back(origin);
    normals.push_back(normal);
    answer_known.push_back(known[i]);
  }
  std::vector<uint8_t> by_map(so.size()), by_rays(so.size());
  scene.occluded_parallel(sun, so.data(), normals.data(), so.size(), 1000.0f, by_map.data());
  const std::vector<Eigen::Vector3f> dirs(so.size(), sun);
  scene.occluded(so.data(), dirs.data(), so.size(), 1000.0f, by_rays.data());
  SunAgreement r;
  r.receivers = so.size();
  for (std::size_t i = 0; i < so.size(); ++i) {
    const bool is_known = answer_known[i] != RasterCaster::kSunAsk;
    const uint8_t answer = is_known ? (answer_known[i] == RasterCaster::kSunShadowed ? 1 : 0) : by_map[i];
    r.known += is_known;
    r.known_same += is_known && answer == by_rays[i];
    r.known_map += is_known && answer == by_map[i];
    r.same += answer == by_rays[i];
  }
  return r;
}

TEST(SimShadowMap, TrianglesTheMapKnowsAgreeWithShadowRays) {
  const Eigen::Vector3f sun = Illumination{}.sun_direction_world.normalized().cast<float>();
  const RgbdCamera cam{CameraParams{}};
  SunAgreement all;
  for (double t : {0.0, 11.0, 21.0}) {
    const SunAgreement a = sun_agreement(default_scene(), view_of(cam, camera_pose(t)), sun);
    all.receivers += a.receivers;
    all.known += a.known;
    all.known_same += a.known_same;
    all.known_map += a.known_map;
    all.same += a.same;
  }
  ASSERT_GT(all.receivers, 100000u);
  const double known = static_cast<double>(all.known) / static_cast<double>(all.receivers);
  const double known_same = static_cast<double>(all.known_same) / static_cast<double>(all.known);
  const double known_map = static_cast<double>(all.known_map) / static_cast<double>(all.known);
  const double same = static_cast<double>(all.same) / static_cast<double>(all.receivers);
  std::printf("shadow answers: %zu receivers, %.1f %% from their triangle (agree with rays on %.3f %%, with the map's "
              "point queries on %.3f %%), all %.3f %%\n",
              all.receivers, 100.0 * known, 100.0 * known_same, 100.0 * known_map, 100.0 * same);
  // Measured: 98.9 % known; 98.12 % agree with the rays (the map's own point queries: 98.33 %,
  // AgreesWithShadowRaysOnTheDefaultField), 98.98 % with those queries (a lattice point is up to 1.4 mm from
  // the pixel's point, the lift differs by under 1 mm, and a whole triangle's answer by the tolerances of
  // SunShadowMap::triangle()).
  EXPECT_GE(known, 0.95);  // what the triangles save: nearly no receiver needs a shadow ray or a map query
  EXPECT_GE(known_map, 0.985);
  EXPECT_GE(known_same, 0.975);
  EXPECT_GE(same, 0.975);
}

/// The default field's bounding box and its meshes in a TriangleRaster (object k = mesh k).
Eigen::AlignedBox3f field_box() {
  Eigen::AlignedBox3f box;
  box.setEmpty();
  for (const TriangleMesh& m : mesh_field(default_field()))
    for (const auto& p : m.vertices_world) box.extend(p);
  return box;
}

const TriangleRaster& default_raster() {
  static const TriangleRaster raster = [] {
    TriangleRaster r;
    const std::vector<TriangleMesh> meshes = mesh_field(default_field());
    for (std::size_t k = 0; k < meshes.size(); ++k)
      r.set_object(static_cast<uint32_t>(k), meshes[k].vertices_world, meshes[k].triangles);
    r.commit();
    return r;
  }();
  return raster;
}

TEST(SimShadowMap, RasterisedMapHasTheRayCastFirstHits) {
  const Eigen::Vector3f sun = Illumination{}.sun_direction_world.normalized().cast<float>();
  const Eigen::AlignedBox3f box = field_box();
  const SunShadowMap by_rays(default_scene(), sun, box);
  const SunShadowMap by_raster(default_raster(), sun, box);
  ASSERT_EQ(by_raster.width(), by_rays.width());
  ASSERT_EQ(by_raster.height(), by_rays.height());
  std::size_t texels = 0, hit_differs = 0, both = 0, off_10um = 0, off_1mm = 0;
  for (int j = 0; j < by_rays.height(); ++j) {
    for (int i = 0; i < by_rays.width(); ++i) {
      const float a = by_rays.first_hit(i, j), b = by_raster.first_hit(i, j);
      ++texels;
      const bool ha = std::isfinite(a), hb = std::isfinite(b);
      if (ha != hb) {
        ++hit_differs;
        continue;
      }
      if (!ha) continue;
      ++both;
      off_10um += std::fabs(a - b) > 1e-5f;
      off_1mm += std::fabs(a - b) > 1e-3f;
    }
  }
  // Measured over the default field: 2 of 5.7M texels hit on one side only (lines through a
  // vertex or edge), 2182 of 1.66M hits more than 10 um apart and 32 more than 1 mm (lines on or next
  // to an edge between two triangles at different heights: Embree and the raster pick different ones).
  EXPECT_GT(both, texels / 5);
  EXPECT_LE(hit_differs, texels / 100000);
  EXPECT_LE(off_1mm, both / 10000);
  EXPECT_LE(off_10um, both / 250);
  // The camera's shadow rays get the same answers from both maps.
  const RgbdCamera cam{CameraParams{}};
  std::size_t rays = 0, same = 0;
  for (double t : {0.0, 11.0, 21.0}) {
    std::vector<Eigen::Vector3f> so, normals;
    shadow_rays(default_scene(), view_of(cam, camera_pose(t)), sun, &so, &normals);
    std::vector<SunShadowMap::Answer> a(so.size()), b(so.size());
    by_rays.query(so.data(), normals.data(), so.size(), 1000.0f, a.data());
    by_raster.query(so.data(), normals.data(), so.size(), 1000.0f, b.data());
    for (std::size_t i = 0; i < so.size(); ++i) same += a[i] == b[i];
    rays += so.size();
  }
  // Measured: 711500 of 711506.
  EXPECT_GE(static_cast<double>(same), 0.9999 * static_cast<double>(rays));
}

/// A floor at z = 0 over [-1, 1]^2 in 2 cm cells (instance 1) and a 20 cm square plate at z = 0.3 over
/// [0, 0.2] x [y0, y0 + 0.2] (instance 2, two triangles).
std::vector<TriangleMesh> floor_and_plate(float y0) {
  std::vector<Eigen::Vector3f> v;
  std::vector<std::array<uint32_t, 3>> t;
  constexpr int kN = 100;
  for (int j = 0; j <= kN; ++j)
    for (int i = 0; i <= kN; ++i) v.emplace_back(-1.0f + 0.02f * static_cast<float>(i), -1.0f + 0.02f * static_cast<float>(j), 0.0f);
  for (int j = 0; j < kN; ++j) {
    for (int i = 0; i < kN; ++i) {
      const auto a = static_cast<uint32_t>(j * (kN + 1) + i);
      t.push_back({a, a + 1, a + kN + 2});
      t.push_back({a, a + kN + 2, a + kN + 1});
    }
  }
  return {mesh_of(v, t, 1),
          mesh_of({{0.0f, y0, 0.3f}, {0.2f, y0, 0.3f}, {0.2f, y0 + 0.2f, 0.3f}, {0.0f, y0 + 0.2f, 0.3f}}, {{0, 1, 2}, {0, 2, 3}}, 2)};
}

TEST(SimShadowMap, ATriangleIsShadowedUnderAnOccluderLitAwayFromItAndAskedAtItsEdge) {
  const std::vector<TriangleMesh> meshes = floor_and_plate(0.0f);
  TriangleRaster raster;
  Eigen::AlignedBox3f box;
  box.setEmpty();
  for (uint32_t k = 0; k < meshes.size(); ++k) {
    raster.set_object(k, meshes[k].vertices_world, meshes[k].triangles);
    for (const auto& p : meshes[k].vertices_world) box.extend(p);
  }
  raster.commit();
  // The sun at 45 deg from +x: the plate's shadow falls on [-0.3, -0.1] x [0, 0.2].
  const SunShadowMap map(raster, Eigen::Vector3f(1.0f, 0.0f, 1.0f).normalized(), box);
  using A = SunShadowMap::Answer;
  auto floor_triangle = [&](float x, float y) {  // a 1 cm triangle on the floor at (x, y)
    return map.triangle({x, y, 0.0f}, {x + 0.01f, y, 0.0f}, {x, y + 0.01f, 0.0f});
  };
  EXPECT_EQ(floor_triangle(-0.2f, 0.1f), A::kBlocked);   // in the middle of the shadow
  EXPECT_EQ(floor_triangle(0.5f, 0.5f), A::kFree);       // far from it
  EXPECT_EQ(floor_triangle(-0.105f, 0.1f), A::kUnknown); // across the shadow's edge at x = -0.1
  EXPECT_EQ(floor_triangle(-0.2f, 0.195f), A::kUnknown); // across its edge at y = 0.2
  EXPECT_EQ(floor_triangle(-0.2f, 0.202f), A::kUnknown); // 2 mm beside it: within the lines that decide
  EXPECT_EQ(floor_triangle(-0.2f, 0.23f), A::kFree);     // 3 cm beside it
  // The plate's own top (the first hit of its lines): lit.
  EXPECT_EQ(map.triangle({0.05f, 0.05f, 0.3f}, {0.1f, 0.05f, 0.3f}, {0.05f, 0.1f, 0.3f}), A::kFree);
  // Parallel to the sun (too oblique for the map), degenerate: asked.
  EXPECT_EQ(map.triangle({0.5f, 0.5f, 0.0f}, {0.51f, 0.5f, 0.01f}, {0.5f, 0.51f, 0.0f}), A::kUnknown);
  EXPECT_EQ(map.triangle({0.5f, 0.5f, 0.0f}, {0.51f, 0.5f, 0.0f}, {0.52f, 0.5f, 0.0f}), A::kUnknown);
}

TEST(SimShadowMap, SunAnswersFollowTheSceneAndAskWhereTheyCannotKnow) {
  // A camera 1 m above the floor looking straight down at (-0.2, 0.1): the plate's shadow.
  EmbreeScene scene(floor_and_plate(0.0f));
  const Eigen::Vector3f sun = Eigen::Vector3f(1.0f, 0.0f, 1.0f).normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();  // optical z down
  T.translation() = Eigen::Vector3d(-0.2, 0.1, 1.0);
  const PinholeView view = small_view(T, 16, 12);
  std::vector<Eigen::Vector3f> o, d;
  pixel_rays(view, &o, &d);
  const std::size_t centre = 6 * 16 + 8;
  std::vector<uint32_t> keys(o.size());
  std::vector<RayHit> hits(o.size());
  std::vector<uint8_t> answers(o.size());
  auto answer = [&]() {
    EXPECT_TRUE(scene.rasterize(view, 50.0f, keys.data()));
    scene.resolve(o.data(), d.data(), keys.data(), o.size(), 50.0f, hits.data(), &sun, answers.data());
    EXPECT_EQ(hits[centre].instance_id, 1u);
    return answers[centre];
  };
  EXPECT_EQ(answer(), RasterCaster::kSunShadowed);
  // The plate moves 1 m along y: the same floor is now in the sun.
  scene.update_object(2, floor_and_plate(1.0f)[1]);
  EXPECT_EQ(answer(), RasterCaster::kSunLit);
  // Another direction than the map's, a pixel cast as a ray (its hit may lie on another triangle), a miss:
  // asked.
  const Eigen::Vector3f up = Eigen::Vector3f::UnitZ();
  scene.resolve(o.data(), d.data(), keys.data(), o.size(), 50.0f, hits.data(), &up, answers.data());
  EXPECT_EQ(answers[centre], RasterCaster::kSunAsk);
  keys[centre] = RasterCaster::kRayKey;
  keys[0] = RasterCaster::kMissKey;
  scene.resolve(o.data(), d.data(), keys.data(), o.size(), 50.0f, hits.data(), &sun, answers.data());
  EXPECT_EQ(hits[centre].instance_id, 1u);
  EXPECT_EQ(answers[centre], RasterCaster::kSunAsk);
  EXPECT_FALSE(hits[0].hit);
  EXPECT_EQ(answers[0], RasterCaster::kSunAsk);
  // Without a raster: always asked.
  EmbreeSceneOptions no_raster;
  no_raster.raster = false;
  const EmbreeScene rays_only(floor_and_plate(0.0f), no_raster);
  rays_only.resolve(o.data(), d.data(), keys.data(), o.size(), 50.0f, hits.data(), &sun, answers.data());
  EXPECT_TRUE(std::all_of(answers.begin(), answers.end(), [](uint8_t a) { return a == RasterCaster::kSunAsk; }));
}

// A shadow edge across floor triangles: resolve()'s answers from the triangles' lattices follow the
// plate's shadow, as the exact geometry says, but for a band of a few millimetres along its edge.
TEST(SimShadowMap, LatticeAnswersFollowAShadowEdgeAcrossTriangles) {
  EmbreeScene scene(floor_and_plate(0.0f));
  const Eigen::Vector3f sun = Eigen::Vector3f(1.0f, 0.0f, 1.0f).normalized();
  // Looking straight down from 0.5 m at the shadow's edge x = -0.1 (the shadow: [-0.3, -0.1] x [0, 0.2]).
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(-0.1, 0.1, 0.5);
  const SunView v = resolve_with_sun(scene, small_view(T, 160, 120), sun);
  ASSERT_TRUE(v.rasterized);
  const std::vector<Eigen::Vector3f>& o = v.o;
  const std::vector<Eigen::Vector3f>& d = v.d;
  const std::vector<RayHit>& hits = v.hits;
  const std::vector<uint8_t>& answers = v.answers;
  std::size_t floor = 0, asked = 0, near_edge_known = 0, wrong = 0;
  for (std::size_t i = 0; i < o.size(); ++i) {
    if (!hits[i].hit || hits[i].instance_id != 1) continue;
    ++floor;
    const Eigen::Vector3f p = o[i] + d[i] * hits[i].distance_m;
    const float to_edge = std::min(std::min(std::fabs(p.x() + 0.1f), std::fabs(p.x() + 0.3f)),
                                   std::min(std::fabs(p.y()), std::fabs(p.y() - 0.2f)));
    if (answers[i] == RasterCaster::kSunAsk) {
      ++asked;
      continue;
    }
    const bool shadowed = p.x() > -0.3f && p.x() < -0.1f && p.y() > 0.0f && p.y() < 0.2f;
    if (to_edge < 0.01f) ++near_edge_known;
    // Off by at most a lattice point's distance (1.4 mm at 2 mm spacing) plus the map's half texel (2 mm).
    if ((answers[i] == RasterCaster::kSunShadowed) != shadowed && to_edge > 0.004f) {
      ++wrong;
      ADD_FAILURE() << "pixel " << i << " at (" << p.x() << ", " << p.y() << "), " << to_edge << " m from the edge";
    }
  }
  ASSERT_GT(floor, o.size() / 2);
  EXPECT_EQ(wrong, 0u);
  EXPECT_LT(asked, floor / 100);          // the edge's triangles answer from their lattices...
  EXPECT_GT(near_edge_known, floor / 20);  // ...right up to the edge
}

TEST(SimShadowMap, BatchQueriesAnswerAsSingleOnes) {
  const Eigen::Vector3f sun = Illumination{}.sun_direction_world.normalized().cast<float>();
  Eigen::AlignedBox3f box;
  box.setEmpty();
  for (const TriangleMesh& m : mesh_field(default_field()))
    for (const auto& p : m.vertices_world) box.extend(p);
  const SunShadowMap map(default_scene(), sun, box);
  const RgbdCamera cam{CameraParams{}};
  std::vector<Eigen::Vector3f> so, normals;
  shadow_rays(default_scene(), view_of(cam, camera_pose(9.0)), sun, &so, &normals);
  // Also the map's rim and beyond, and a ray too short to leave the box.
  so.push_back(box.max() + Eigen::Vector3f(1.0f, 1.0f, 1.0f));
  normals.push_back(sun);
  so.push_back(box.min());
  normals.push_back(sun);
  std::vector<SunShadowMap::Answer> batch(so.size());
  map.query(so.data(), normals.data(), so.size(), 1000.0f, batch.data());
  std::size_t unknown = 0;
  for (std::size_t i = 0; i < so.size(); ++i) {
    ASSERT_EQ(batch[i], map.query(so[i], normals[i], 1000.0f)) << "ray " << i;
    unknown += batch[i] == SunShadowMap::Answer::kUnknown;
  }
  EXPECT_LT(static_cast<double>(unknown), 0.15 * static_cast<double>(so.size()));
  EXPECT_EQ(map.query(so[0], normals[0], 1e-3f), SunShadowMap::Answer::kUnknown);
}

TEST(SimShadowMap, UpdateObjectKeepsRasterAndMapInStep) {
  FieldParams fp;
  fp.rows_per_side = 1;
  fp.plants_per_row = 6;
  const Field field = generate_field(fp);
  EmbreeScene scene(mesh_field(field));
  const Eigen::Vector3f sun = Eigen::Vector3f(0.3f, -0.4f, 0.866f).normalized();
  scene.prepare_shadow_map(sun);
  // Lift every leaf of plant 2 by 10 cm (the camera sees them; their shadows move).
  const Plant& plant = field.plants[1];
  for (const Leaf& leaf : plant.leaves) {
    TriangleMesh m = mesh_leaf(leaf, plant.plant_id);
    for (auto& p : m.vertices_world) p.z() += 0.1f;
    scene.update_object(leaf.instance_id, m);
  }
  const RgbdCamera cam{CameraParams{}};
  Eigen::Isometry3d T = camera_pose(0.0);
  const Agreement a = raster_vs_rays(scene, view_of(cam, T));
  EXPECT_GE(a.ids, 0.995);
  EXPECT_LE(a.depth_off, 1e-4);
  double at_edge = 0.0;
  EXPECT_GE(shadow_agreement(scene, view_of(cam, T), sun, &at_edge), 0.975);
  EXPECT_GE(at_edge, 0.9);
  // Hide a leaf entirely: no pixel may still show it.
  const uint32_t hidden = plant.leaves[0].instance_id;
  scene.update_object(hidden, TriangleMesh{});
  std::vector<Eigen::Vector3f> o, d;
  const PinholeView view = view_of(cam, T);
  pixel_rays(view, &o, &d);
  std::vector<uint32_t> keys(o.size());
  ASSERT_TRUE(scene.rasterize(view, 50.0f, keys.data()));
  std::vector<RayHit> hits(o.size());
  scene.resolve(o.data(), d.data(), keys.data(), o.size(), 50.0f, hits.data());
  for (const RayHit& h : hits) ASSERT_NE(h.instance_id, hidden);
}

// ---- camera stand-ins (coarser meshes for far views) ---------------------------------------------------

TEST(SimStandIn, MaxVertexDistanceIsTheDistanceToTheSurface) {
  const TriangleMesh tri = mesh_of({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}, 1);
  // Above the face, beyond an edge (the hypotenuse), beyond a corner: 0.3, sqrt(2) * 0.5 - ..., exact.
  const std::vector<std::pair<Eigen::Vector3f, double>> cases{
      {{0.2f, 0.2f, 0.3f}, 0.3},
      {{1.0f, 1.0f, 0.0f}, std::sqrt(0.5)},  // nearest: the hypotenuse's midpoint (0.5, 0.5, 0)
      {{-0.3f, -0.4f, 0.0f}, 0.5},           // nearest: corner (0, 0, 0)
      {{0.5f, -0.2f, 0.1f}, std::sqrt(0.05)}};
  for (const auto& [p, want] : cases) {
    TriangleMesh point;
    point.vertices_world = {p};
    EXPECT_NEAR(max_vertex_distance_m(point, tri), want, 1e-6) << p.transpose();
  }
  TriangleMesh two;
  two.vertices_world = {{0.2f, 0.2f, 0.3f}, {0.2f, 0.2f, -0.1f}};
  EXPECT_NEAR(max_vertex_distance_m(two, tri), 0.3, 1e-6);  // the largest of the two
  EXPECT_EQ(max_vertex_distance_m(TriangleMesh{}, tri), 0.0);
  EXPECT_TRUE(std::isinf(max_vertex_distance_m(tri, TriangleMesh{})));
}

TEST(SimStandIn, LeafAndStalkStandInsAreCoarserMeshesOfTheSameSurface) {
  const Field& field = default_field();
  std::size_t fine = 0, coarse = 0, leaves = 0;
  double worst = 0.0;
  for (const Plant& plant : field.plants) {
    for (const Leaf& leaf : plant.leaves) {
      const TriangleMesh m = mesh_leaf(leaf, plant.plant_id);
      const TriangleMesh st = mesh_leaf_stand_in(leaf, plant.plant_id);
      ASSERT_NO_THROW(st.check());
      fine += m.triangle_count();
      coarse += st.triangle_count();
      ++leaves;
      // Same labels; its vertices are the leaf's own (0 from its surface); the leaf's lie near it.
      for (std::size_t k = 0; k < st.triangle_count(); ++k) {
        ASSERT_EQ(st.instance_ids[k], leaf.instance_id);
        ASSERT_EQ(st.object_classes[k], kClassLeaf);
        ASSERT_EQ(st.plant_ids[k], plant.plant_id);
      }
      EXPECT_LT(max_vertex_distance_m(st, m), 1e-6);
      worst = std::max(worst, max_vertex_distance_m(m, st));
    }
    // A stalk's: every second vertex of each ring, so the ring's others lie r (1 - cos 30 deg) inside it.
    const TriangleMesh s = mesh_stalk(plant.stalk, plant.plant_id);
    const TriangleMesh ss = mesh_stalk_stand_in(plant.stalk, plant.plant_id);
    EXPECT_EQ(ss.outward_closed, s.outward_closed);
    EXPECT_LT(ss.triangle_count(), s.triangle_count() * 6 / 10);
    EXPECT_LT(max_vertex_distance_m(ss, s), 1e-6);
    const double r_max = *std::max_element(plant.stalk.radius_m.begin(), plant.stalk.radius_m.end());
    EXPECT_LE(max_vertex_distance_m(s, ss), r_max * (1.0 - std::cos(3.14159265358979 / 6.0)) + 1e-6);
  }
  std::printf("%zu leaves: %zu triangles, stand-ins %zu; largest vertex distance %.2f mm\n", leaves, fine, coarse, 1e3 * worst);
  EXPECT_LT(coarse * 10, fine * 3);  // ~4x fewer
  EXPECT_GT(worst, 1e-4);            // really coarser
  EXPECT_LT(worst, 0.02);
  MeshParams odd;
  odd.stalk_sides = 7;
  EXPECT_TRUE(mesh_stalk_stand_in(field.plants[0].stalk, 1, odd).empty());
}

TEST(SimStandIn, SoilTilesKeepTheirBoundaryAndFollowTheHeightField) {
  const Soil& soil = default_field().soil;
  const TriangleMesh fine = mesh_soil(soil);
  const std::vector<StandIn> tiles = mesh_soil_stand_ins(soil);
  ASSERT_EQ(tiles.size(), static_cast<std::size_t>((soil.nx - 1) / 8) * static_cast<std::size_t>((soil.ny - 1) / 8));
  std::vector<double> errors;
  std::vector<int> claimed(fine.triangle_count(), 0);
  for (const StandIn& st : tiles) {
    ASSERT_EQ(st.replaces.size(), 128u);  // 8 x 8 cells
    ASSERT_EQ(st.mesh.triangle_count(), 48u);  // 4 inner cells x 2, 8 edge cells x 3, 4 corner cells x 4
    ASSERT_NO_THROW(st.mesh.check());
    for (uint32_t t : st.replaces) ++claimed[t];
    const TriangleMesh part = submesh(fine, st.replaces);
    // The same vertices (a subset), wound the same way (normals up), and only the tile's outline open.
    EXPECT_LT(max_vertex_distance_m(st.mesh, part), 1e-6);
    std::map<std::pair<uint32_t, uint32_t>, int> edges;
    for (const auto& t : st.mesh.triangles) {
      const Eigen::Vector3f n = (st.mesh.vertices_world[t[1]] - st.mesh.vertices_world[t[0]])
                                    .cross(st.mesh.vertices_world[t[2]] - st.mesh.vertices_world[t[0]]);
      EXPECT_GT(n.z(), 0.0f);
      for (int k = 0; k < 3; ++k) ++edges[std::minmax(t[k], t[(k + 1) % 3])];
    }
    int open = 0;
    for (const auto& [e, uses] : edges) {
      if (uses != 1) continue;
      ++open;
      // An outline edge joins two fine vertices one cell apart.
      EXPECT_NEAR((st.mesh.vertices_world[e.first] - st.mesh.vertices_world[e.second]).head<2>().norm(), soil.cell_m, 1e-5);
    }
    EXPECT_EQ(open, 32);  // 4 sides x 8 cells: the fine mesh's own outline of the tile
    errors.push_back(std::max(max_vertex_distance_m(part, st.mesh), max_vertex_distance_m(st.mesh, part)));
  }
  for (int c : claimed) ASSERT_LE(c, 1);
  std::sort(errors.begin(), errors.end());
  std::printf("%zu soil tiles: error median %.2f mm, 90 %% %.2f mm, largest %.2f mm\n", errors.size(), 1e3 * errors[errors.size() / 2],
              1e3 * errors[errors.size() * 9 / 10], 1e3 * errors.back());
  EXPECT_LT(errors[errors.size() / 2], 0.006);  // most tiles are used (EmbreeSceneOptions::stand_in_max_error_m)
  EXPECT_GT(errors.back(), 0.001);              // and they are coarser where there are clods
  EXPECT_THROW(mesh_soil_stand_ins(soil, {}, 5), std::invalid_argument);
  EXPECT_THROW(mesh_soil_stand_ins(soil, {}, 2), std::invalid_argument);
}

/// A 1 m x 1 m floor of 2 x 20 x 20 triangles at height z (a sheet, instance 1), in front of a camera looking
/// down from (0, 0, h), and the same floor as two triangles `drop` lower.
TriangleMesh floor_grid(float z, int n) {
  std::vector<Eigen::Vector3f> v;
  std::vector<std::array<uint32_t, 3>> t;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) v.emplace_back(-0.5f + static_cast<float>(i) / static_cast<float>(n), -0.5f + static_cast<float>(j) / static_cast<float>(n), z);
  const auto at = [n](int i, int j) { return static_cast<uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      t.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      t.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  return mesh_of(v, t, 1);
}

/// Optical frame looking straight down (-z world) from height h over the origin.
Eigen::Isometry3d looking_down(double h) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(3.14159265358979, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0, 0, h);
  return T;
}

TEST(SimStandIn, TheRasterDrawsTheStandInExactlyWhereItsErrorIsBelowHalfAPixel) {
  const TriangleMesh fine = floor_grid(0.0f, 20), coarse = floor_grid(-0.004f, 1);
  TriangleRaster r;
  constexpr float kError = 0.004f;
  auto make_stand_in = [&](std::vector<uint32_t> replaces, float error_m) {
    TriangleRaster::StandIn st;
    st.replaces = std::move(replaces);
    st.vertices = coarse.vertices_world;
    st.triangles = coarse.triangles;
    st.error_m = error_m;
    return st;
  };
  r.set_object(0, fine.vertices_world, fine.triangles, false, {make_stand_in({}, kError)});
  r.commit();
  ASSERT_EQ(r.slot_count(), fine.triangle_count() + coarse.triangle_count());
  // Switch distance: error * f / 0.5 px, from the camera to the object's box (its top face at z = 0).
  const PinholeView probe = small_view(looking_down(1.0));
  const double f = std::max(probe.fx_px, probe.fy_px);
  const double d_switch = static_cast<double>(kError) * f / static_cast<double>(TriangleRaster::kStandInTolerancePx);
  auto stand_in_share = [&](double h) {
    const PinholeView view = small_view(looking_down(h));
    std::vector<uint32_t> keys(static_cast<std::size_t>(view.width * view.height));
    EXPECT_TRUE(r.render(view, 50.0f, keys.data()));
    std::size_t seen = 0, stand_in = 0;
    for (uint32_t k : keys) {
      if (k == TriangleRaster::kNoKey) continue;
      ++seen;
      stand_in += r.slot(k).stand_in == 1 ? 1 : 0;
    }
    EXPECT_GT(seen, keys.size() / 10) << "h " << h;
    return seen > 0 ? static_cast<double>(stand_in) / static_cast<double>(seen) : -1.0;
  };
  EXPECT_EQ(stand_in_share(0.95 * d_switch), 0.0);
  EXPECT_EQ(stand_in_share(1.05 * d_switch), 1.0);
  // The shadow map's parallel raster sees the object itself, never its stand-in.
  TriangleRaster plain;
  plain.set_object(0, fine.vertices_world, fine.triangles);
  plain.commit();
  TriangleRaster::ParallelGrid grid;
  grid.texel_m = 0.01f;
  std::vector<float> with(100 * 100), without(100 * 100);
  ASSERT_TRUE(r.render_parallel(grid, -50, 50, -50, 50, with.data()));
  ASSERT_TRUE(plain.render_parallel(grid, -50, 50, -50, 50, without.data()));
  EXPECT_EQ(with, without);
  // set_object() drops the stand-in.
  r.set_object(0, fine.vertices_world, fine.triangles);
  r.commit();
  EXPECT_EQ(r.slot_count(), fine.triangle_count());
  EXPECT_EQ(stand_in_share(2.0 * d_switch), 0.0);
  // A stand-in for part of the object: the rest is drawn as it is at every distance.
  std::vector<uint32_t> half;
  for (uint32_t t = 0; t < fine.triangle_count() / 2; ++t) half.push_back(t);
  r.set_object(0, fine.vertices_world, fine.triangles, false, {make_stand_in(half, kError)});
  r.commit();
  const PinholeView far_view = small_view(looking_down(2.0 * d_switch));
  std::vector<uint32_t> keys(static_cast<std::size_t>(far_view.width * far_view.height));
  ASSERT_TRUE(r.render(far_view, 50.0f, keys.data()));
  std::size_t own_replaced = 0, own_kept = 0, stand_ins = 0;
  for (uint32_t k : keys) {
    if (k == TriangleRaster::kNoKey) continue;
    const TriangleRaster::Slot sl = r.slot(k);
    if (sl.stand_in != 0) {
      ++stand_ins;
    } else if (sl.triangle < half.size()) {
      ++own_replaced;
    } else {
      ++own_kept;
    }
  }
  EXPECT_EQ(own_replaced, 0u);
  EXPECT_GT(own_kept, 100u);
  EXPECT_GT(stand_ins, 100u);
  // Bad stand-ins.
  EXPECT_THROW(r.set_object(0, fine.vertices_world, fine.triangles, false, {make_stand_in({}, -1.0f)}), std::invalid_argument);
  EXPECT_THROW(r.set_object(0, fine.vertices_world, fine.triangles, false, {make_stand_in({}, std::nanf(""))}), std::invalid_argument);
  EXPECT_THROW(r.set_object(0, fine.vertices_world, fine.triangles, false, {make_stand_in({5000}, kError)}), std::invalid_argument);
  EXPECT_THROW(r.set_object(0, fine.vertices_world, fine.triangles, false, {make_stand_in({1, 2}, kError), make_stand_in({2}, kError)}),
               std::invalid_argument);
  TriangleRaster::StandIn broken = make_stand_in({}, kError);
  broken.triangles.push_back({0, 1, 99});
  EXPECT_THROW(r.set_object(0, fine.vertices_world, fine.triangles, false, {broken}), std::invalid_argument);
}

TEST(SimStandIn, TheSceneMeasuresStandInsAndUsesOnlyCloseOnes) {
  const TriangleMesh fine = floor_grid(0.0f, 20);
  // Far: every stand-in of <= 6 mm is drawn, this one's two large triangles too (their shadow lattice: 4.8 cm).
  const PinholeView view = small_view(looking_down(40.0));
  auto centre_distance = [&](const EmbreeScene& scene) {
    std::vector<Eigen::Vector3f> o, d;
    pixel_rays(view, &o, &d);
    std::vector<uint32_t> keys(o.size());
    EXPECT_TRUE(scene.rasterize(view, 50.0f, keys.data()));
    std::vector<RayHit> hits(o.size());
    scene.resolve(o.data(), d.data(), keys.data(), o.size(), 50.0f, hits.data());
    const std::size_t c = static_cast<std::size_t>(view.height / 2 * view.width + view.width / 2);
    EXPECT_TRUE(hits[c].hit);
    EXPECT_EQ(hits[c].instance_id, 1u);
    return hits[c].distance_m;
  };
  const double floor_m = centre_distance(EmbreeScene({fine}));  // ~40 m (the centre pixel's ray is not quite vertical)
  {
    const EmbreeScene scene({fine}, {}, {{StandIn{{}, floor_grid(-0.004f, 1)}}});
    EXPECT_EQ(scene.stand_in_count(), 1u);
    EXPECT_NEAR(scene.stand_in_max_error_m(), 0.004, 1e-6);
    EXPECT_NEAR(centre_distance(scene), floor_m + 0.004, 3e-5);  // the stand-in's surface
    // Casting rays (the LiDAR) sees the floor itself.
    std::vector<RayHit> h(1);
    const Eigen::Vector3f o(0.0f, 0.0f, 10.0f), dn(0.0f, 0.0f, -1.0f);
    scene.cast(&o, &dn, 1, 50.0f, h.data());
    EXPECT_NEAR(h[0].distance_m, 10.0, 1e-4);
  }
  {
    // Farther from its mesh than options.stand_in_max_error_m (6 mm): not used.
    const EmbreeScene scene({fine}, {}, {{StandIn{{}, floor_grid(-0.01f, 1)}}});
    EXPECT_EQ(scene.stand_in_count(), 0u);
    EXPECT_EQ(centre_distance(scene), floor_m);
  }
  {
    // update_object() drops the object's stand-in.
    EmbreeScene scene({fine}, {}, {{StandIn{{}, floor_grid(-0.004f, 1)}}});
    scene.update_object(1, fine);
    EXPECT_EQ(scene.stand_in_count(), 0u);
    EXPECT_EQ(centre_distance(scene), floor_m);
  }
  // A list per mesh or none; the labels of what they replace; triangles the mesh has.
  const StandIn good{{}, floor_grid(-0.004f, 1)};
  EXPECT_THROW(EmbreeScene({fine}, {}, {{good}, {good}}), std::invalid_argument);
  StandIn other = good;
  other.mesh.instance_ids.assign(other.mesh.triangle_count(), 2);
  EXPECT_THROW(EmbreeScene({fine}, {}, {{other}}), std::invalid_argument);
  StandIn beyond = good;
  beyond.replaces = {0, 800};
  EXPECT_THROW(EmbreeScene({fine}, {}, {{beyond}}), std::invalid_argument);
  EmbreeSceneOptions bad;
  bad.stand_in_max_error_m = -1.0f;
  EXPECT_THROW(EmbreeScene({fine}, bad, {{good}}), std::invalid_argument);
}

TEST(SimStandIn, DefaultFieldFramesWithStandInsMatchTheMeshes) {
  // The default field with and without its stand-ins (mesh_field_stand_ins()), the default camera without
  // noise, with the sun and the shadow map: the stand-ins are drawn (other keys) and change at most a sliver
  // of pixels (the sub-pixel error at silhouettes), the depth by at most their error along the ray.
  static const EmbreeScene with(mesh_field(default_field()), {}, mesh_field_stand_ins(default_field()));
  std::printf("%zu stand-ins in use (largest error %.2f mm)\n", with.stand_in_count(), 1e3 * with.stand_in_max_error_m());
  EXPECT_GT(with.stand_in_count(), default_field().plants.size() * 6);
  EXPECT_LE(with.stand_in_max_error_m(), 0.006);
  const RgbdCamera cam(quiet(CameraVisibility::kRaster, ShadowMethod::kShadowMap));
  for (double t : {2.0, 12.0}) {
    const Eigen::Isometry3d T = camera_pose(t);
    std::mt19937_64 rng_a(3), rng_b(3);
    const RgbdFrame a = cam.render(default_scene(), T, Illumination{}, rng_a);
    const RgbdFrame b = cam.render(with, T, Illumination{}, rng_b);
    const auto n = static_cast<double>(a.instance_id.total());
    const cv::Mat same = a.instance_id == b.instance_id;
    cv::Mat dz;
    cv::absdiff(a.true_depth_m, b.true_depth_m, dz);
    cv::Mat drgb;
    cv::absdiff(a.rgb8, b.rgb8, drgb);
    const cv::Mat rgb_off = drgb.reshape(1, drgb.rows * drgb.cols) > 8;
    // Where a stand-in is drawn the depth differs a little (its surface is not the mesh's); elsewhere the same
    // triangles give the same depth, bit for bit.
    const int on_stand_ins = cv::countNonZero((dz > 0.0f) & same);
    const int ids_differ = static_cast<int>(n) - cv::countNonZero(same);
    const int deep = cv::countNonZero((dz > 0.03) & same);
    std::printf("t %4.1f s: stand-ins on %.1f %% of the pixels, ids differ on %.3f %%, depth by > 3 cm on %d, colour by > 8 DN "
                "on %.3f %%\n",
                t, 100.0 * on_stand_ins / n, 100.0 * ids_differ / n, deep, 100.0 * cv::countNonZero(rgb_off) / (3.0 * n));
    EXPECT_GT(on_stand_ins, static_cast<int>(0.01 * n)) << "t " << t;  // the stand-ins are drawn (the far field: few pixels)
    EXPECT_LE(ids_differ, static_cast<int>(0.003 * n)) << "t " << t;
    EXPECT_LE(deep, static_cast<int>(0.0005 * n)) << "t " << t;  // grazing views of a stand-in, and silhouettes
    EXPECT_LE(cv::countNonZero(rgb_off), static_cast<int>(0.005 * 3.0 * n)) << "t " << t;
  }
}

}  // namespace
}  // namespace cornfusion::sim
