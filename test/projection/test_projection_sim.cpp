// Projection and screening on a real simulated frame (components/sim's Simulation, the default rig and drive
// scenario): the simulator's own extrinsics (T_camera_optical_lidar as published on /tf_static) and
// intrinsics, its LiDAR sweep and aligned depth, contours traced from its ground-truth instance image. The
// simulator labels every LiDAR point with what it hit, so the screened points can be checked against the
// truth: the projection puts co-visible points on the camera's object; clustering (the paper's step) raises the
// share of screened points on their own object, the occlusion check (ours) raises it to almost all.
// lab_ranging_points point 1: a leaf nearer than the depth camera's near limit, contoured 1 px too wide, gets no
// points from the background its contour lets in (the depth-coverage rule, ours).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "cornfusion/projection/camera_model.hpp"
#include "cornfusion/projection/projection.hpp"
#include "cornfusion/projection/screening.hpp"
#include "cornfusion/sim/camera_intrinsics.hpp"
#include "cornfusion/sim/field.hpp"
#include "cornfusion/sim/simulation.hpp"

namespace {

namespace cp = cornfusion::projection;
namespace cc = cornfusion::common;
namespace cs = cornfusion::sim;

/// The leaves and stalks of the ground-truth instance image with at least `min_pixels`, as outer contours.
/// The simulated camera's pinhole model, as ContourScreening builds it from CameraInfo.
cp::CameraModel camera_model_of(const cs::Simulation& sim) {
  return cp::make_camera_model(cs::to_camera_intrinsics(sim.camera()->intrinsics()));
}

/// The outer contours of a binary mask with at least `min_points` vertices, in pixel coordinates.
std::vector<cc::Contour> outer_contours(const cv::Mat& mask, std::size_t min_points) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  std::vector<cc::Contour> out;
  for (const auto& c : contours) {
    if (c.size() < min_points) continue;
    cc::Contour f;
    for (const auto& q : c) f.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
    out.push_back(std::move(f));
  }
  return out;
}

/// A LiDAR sweep projected into the simulated camera with the published extrinsics.
cp::ImagePoints project_sweep(const cs::Simulation& sim, const cs::LidarSweep& sweep, const cp::CameraModel& cam) {
  std::vector<Eigen::Vector3f> points;
  for (std::size_t i = 0; i < sweep.scan.size(); ++i) points.emplace_back(sweep.scan.x_m[i], sweep.scan.y_m[i], sweep.scan.z_m[i]);
  return cp::project_points(points, sim.published_extrinsics().T_camera_optical_lidar, cam);
}

cc::InstanceSet truth_instances(const cs::Simulation& sim, const cv::Mat& instance_id, int min_pixels) {
  cc::InstanceSet set;
  set.image_width = instance_id.cols;
  set.image_height = instance_id.rows;
  std::map<int32_t, int> pixels;
  for (int y = 0; y < instance_id.rows; ++y) {
    for (int x = 0; x < instance_id.cols; ++x) ++pixels[instance_id.at<int32_t>(y, x)];
  }
  for (const auto& [id, n] : pixels) {
    const uint8_t cls = sim.instance_class(static_cast<uint32_t>(id));
    if (id == 0 || n < min_pixels || (cls != cs::kClassLeaf && cls != cs::kClassStalk)) continue;
    cc::Instance in;
    in.id = static_cast<uint32_t>(id);
    in.object_class = static_cast<cc::ObjectClass>(cls);
    in.contours = outer_contours(instance_id == id, 3);
    set.instances.push_back(std::move(in));
  }
  return set;
}

struct Precision {
  std::size_t kept = 0, correct = 0, objects_with_points = 0;
  double value() const { return kept ? static_cast<double>(correct) / static_cast<double>(kept) : 0.0; }
};

Precision lidar_precision(const cp::ScreeningResult& r, const cs::LidarScan& scan) {
  Precision p;
  for (const auto& o : r.objects) {
    if (!o.lidar_source_index.empty()) ++p.objects_with_points;
    for (uint32_t i : o.lidar_source_index) {
      ++p.kept;
      if (scan.instance_id[i] == o.instance_id) ++p.correct;
    }
  }
  return p;
}

TEST(ProjectionOnTheSimulator, ScreenedLidarPointsBelongToTheirObjects) {
  cs::SimulationParams sp;
  sp.rows_per_side = 1;
  sp.plants_per_row = 10;
  sp.start_x_m = -0.3;
  cs::Simulation sim(sp);
  ASSERT_NE(sim.camera(), nullptr);
  ASSERT_NE(sim.lidar(), nullptr);
  // Camera frame 0 (t = 0) and LiDAR sweep 0 (stamped with its start, t = 0): the pair FusionSync makes.
  const cs::CameraShot shot = sim.camera_frame(0);
  const cs::LidarSweep sweep = sim.lidar_sweep(0);
  const cp::CameraModel cam = camera_model_of(sim);
  const cc::InstanceSet instances = truth_instances(sim, shot.frame.instance_id, 150);
  ASSERT_GE(instances.instances.size(), 5u);

  const cp::ImagePoints img = project_sweep(sim, sweep, cam);
  ASSERT_GT(img.pixels_px.size(), 500u);
  // The projection agrees with the camera: of the in-view LiDAR points whose depth matches the camera's
  // noise-free depth at their pixel (3 cm: 3 sigma of the LiDAR's 1 cm), those that hit the same object as
  // the camera sees there. A wrong extrinsic or intrinsic convention would put them on other objects.
  std::size_t covisible = 0, same = 0;
  for (std::size_t j = 0; j < img.pixels_px.size(); ++j) {
    const int u = static_cast<int>(std::lround(img.pixels_px[j].x())), v = static_cast<int>(std::lround(img.pixels_px[j].y()));
    if (std::abs(img.points_camera_m[j].z() - shot.frame.true_depth_m.at<float>(v, u)) >= 0.03f) continue;
    ++covisible;
    same += static_cast<uint32_t>(shot.frame.instance_id.at<int32_t>(v, u)) == sweep.scan.instance_id[img.source_index[j]];
  }
  std::printf("in view %zu of %zu LiDAR points; co-visible %zu, on the camera's object %zu\n", img.pixels_px.size(),
              sweep.scan.size(), covisible, same);
  ASSERT_GT(covisible, img.pixels_px.size() / 3);
  EXPECT_GT(static_cast<double>(same) / static_cast<double>(covisible), 0.98);

  // Screening: the share of kept LiDAR points that belong (truth) to the object whose contour kept them.
  const cp::DepthRays rays(cam);
  const auto run = [&](bool occlusion, bool cluster, bool gate, int min_points, bool keep_without_depth = false) {
    cp::ScreeningParams q;
    if (!occlusion) q.lidar_occlusion_gate_m = 0.0;
    q.cluster = cluster;
    if (!gate) q.lidar_depth_gate_m = 0.0;
    q.lidar_min_points = min_points;
    q.lidar_keep_without_depth_cluster = keep_without_depth;
    return lidar_precision(cp::screen(img, shot.frame.depth_mm, rays, instances, q), sweep.scan);
  };
  const int min_points = cp::ScreeningParams{}.lidar_min_points;
  const Precision contour_only = run(false, false, false, 1), clustered = run(false, true, false, 1),
                  occlusion = run(true, true, false, 1), gated = run(true, true, true, 1),
                  gated_range = run(true, true, true, 1, true),
                  minimum = run(true, true, false, min_points), defaults = run(true, true, true, min_points);
  for (const auto& [name, pr] : {std::pair<const char*, Precision>{"in the contours", contour_only},
                                 {"+ Euclidean clustering (paper)", clustered},
                                 {"+ occlusion check", occlusion},
                                 {"+ depth gate, range only", gated_range},
                                 {"+ depth gate", gated},
                                 {"+ occlusion, lidar_min_points", minimum},
                                 {"+ both (defaults)", defaults}}) {
    std::printf("%-32s %4zu points, %5.1f %% on their object, %zu objects with points\n", name, pr.kept,
                100.0 * pr.value(), pr.objects_with_points);
  }
  ASSERT_GT(contour_only.kept, 300u);
  EXPECT_GT(clustered.value(), contour_only.value());
  EXPECT_GT(occlusion.value(), 0.97);
  EXPECT_GT(occlusion.kept, 200u);
  EXPECT_GT(occlusion.objects_with_points, instances.instances.size() / 2);
  // On exact contours the depth gate and the minimum cluster cost the own points little (what they drop are objects
  // with 1-2 points: small pieces), and they keep no point of another object that the occlusion check alone
  // would not keep (what they drop are points, never add: the share of such points can still move by one point
  // in a few hundred, so the count is compared, not the share).
  EXPECT_LE(defaults.kept - defaults.correct, occlusion.kept - occlusion.correct);
  EXPECT_GT(defaults.correct, occlusion.correct * 85 / 100);
  // Depth points: most objects get some.
  const auto r = cp::screen(img, shot.frame.depth_mm, rays, instances, cp::ScreeningParams{});
  std::size_t with_depth = 0;
  for (const auto& o : r.objects) with_depth += o.depth_points_m.empty() ? 0 : 1;
  EXPECT_GT(with_depth, instances.instances.size() / 2);
}

/// How far [m] q's Z_C lies outside the Z_C range of `b` (0 inside; b non-empty).
float outside_range_m(const Eigen::Vector3f& q, const std::vector<Eigen::Vector3f>& b) {
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (const auto& p : b) {
    lo = std::min(lo, p.z());
    hi = std::max(hi, p.z());
  }
  return std::max({0.0f, lo - q.z(), q.z() - hi});
}

// The field's gross ranging errors (docs/results.md, "Ranging — field row"): contours wider than their object — the
// leaf merge's closing fills the gaps between fragments (< 16 px), the segmenter's jitter adds a rim — let in LiDAR
// points on the background, which the per-pixel occlusion check passes (there both sensors see the background).
// Here: the drive frame's leaves, each contour the closing (17 px disc) of its truth mask grown by 2 px. The depth
// gate (a LiDAR point's Z_C must lie within the Z_C range of the object's kept depth points + lidar_depth_gate_m)
// drops most of what is not the object and keeps its own points.
TEST(ProjectionOnTheSimulator, DepthGateDropsWhatAWideContourLetsIn) {
  cs::SimulationParams sp;
  sp.rows_per_side = 1;
  sp.plants_per_row = 10;
  sp.start_x_m = -0.3;
  cs::Simulation sim(sp);
  const cs::CameraShot shot = sim.camera_frame(0);
  const cs::LidarSweep sweep = sim.lidar_sweep(0);
  const cp::CameraModel cam = camera_model_of(sim);
  cc::InstanceSet wide = truth_instances(sim, shot.frame.instance_id, 150);
  const cv::Mat disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, {17, 17});
  const cv::Mat grow = cv::getStructuringElement(cv::MORPH_RECT, {5, 5});
  std::size_t leaves = 0;
  for (auto& in : wide.instances) {
    if (in.object_class != cc::ObjectClass::kLeaf) continue;
    ++leaves;
    cv::Mat m = shot.frame.instance_id == static_cast<int32_t>(in.id);
    cv::morphologyEx(m, m, cv::MORPH_CLOSE, disc);
    cv::dilate(m, m, grow);
    in.contours = outer_contours(m, 3);
  }
  ASSERT_GE(leaves, 5u);
  const cp::ImagePoints img = project_sweep(sim, sweep, cam);
  const cp::DepthRays rays(cam);

  // Without the rule: the LiDAR points that pass the occlusion check, unclustered, and how far they lie outside the
  // Z_C range of the object's kept depth cluster (the main one, with the defaults), own (truth) and foreign.
  cp::ScreeningParams off;
  off.lidar_depth_gate_m = 0.0;
  off.lidar_min_points = 1;
  cp::ScreeningParams unclustered = off;
  unclustered.cluster = false;
  const auto raw = cp::screen(img, shot.frame.depth_mm, rays, wide, unclustered);
  const auto depth = cp::screen(cp::ImagePoints{}, shot.frame.depth_mm, rays, wide, cp::ScreeningParams{});
  std::vector<float> own, foreign;
  for (std::size_t n = 0; n < raw.objects.size(); ++n) {
    const auto& o = raw.objects[n];
    const auto& d = depth.objects[n].depth_points_m;
    if (d.empty()) continue;
    for (std::size_t j = 0; j < o.lidar_points_m.size(); ++j) {
      (sweep.scan.instance_id[o.lidar_source_index[j]] == o.instance_id ? own : foreign)
          .push_back(outside_range_m(o.lidar_points_m[j], d));
    }
  }
  std::sort(own.begin(), own.end());
  std::sort(foreign.begin(), foreign.end());
  ASSERT_GT(own.size(), 100u);
  ASSERT_GT(foreign.size(), 10u);
  const auto quantile = [](const std::vector<float>& v, double q) {
    return static_cast<double>(v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))]);
  };
  const float gate = static_cast<float>(cp::ScreeningParams{}.lidar_depth_gate_m);
  const auto within = [gate](const std::vector<float>& v) {
    return static_cast<double>(std::lower_bound(v.begin(), v.end(), gate) - v.begin()) / static_cast<double>(v.size());
  };
  std::printf("outside the kept depth's Z_C range: own %zu LiDAR points, median %.3f m, 99 %% %.3f m, max %.3f m; "
              "foreign %zu, median %.3f m, 10 %% %.3f m; within %.2f m: own %.1f %%, foreign %.1f %%\n", own.size(),
              quantile(own, 0.5), quantile(own, 0.99), static_cast<double>(own.back()), foreign.size(), quantile(foreign, 0.5),
              quantile(foreign, 0.1), static_cast<double>(gate), 100.0 * within(own), 100.0 * within(foreign));
  EXPECT_GT(within(own), 0.95);
  EXPECT_LT(within(foreign), 0.5);

  const Precision before = lidar_precision(cp::screen(img, shot.frame.depth_mm, rays, wide, off), sweep.scan);
  const Precision after = lidar_precision(cp::screen(img, shot.frame.depth_mm, rays, wide, cp::ScreeningParams{}), sweep.scan);
  std::printf("wide contours: before the rule %zu points, %.1f %% on their object; with it %zu, %.1f %%\n", before.kept,
              100.0 * before.value(), after.kept, 100.0 * after.value());
  EXPECT_GT(after.value(), before.value() + 0.05);
  EXPECT_GT(after.correct, before.correct * 85 / 100);
}

/// config/scenarios/lab_ranging_points.yaml (the lab floor, one plant 30 cm beside the line, four stops).
cs::SimulationParams lab_ranging_points() {
  cs::SimulationParams p;
  p.scenario = "lab_ranging_points";
  p.first_plant_x_m = 0.0;
  p.single_plant_y_m = 0.30;
  p.stalk_tilt_max_deg = 2.0;
  p.soil_unevenness_m = 0.0;
  p.soil_ridge_height_m = 0.0;
  p.soil_clod_density_per_m2 = 0.0;
  p.soil_margin_m = 3.0;
  p.wobble_roll_deg = 0.1;
  p.wobble_pitch_deg = 0.1;
  p.wobble_yaw_deg = 0.05;
  p.wobble_heave_m = 0.0;
  p.speed_mps = 0.1;
  p.start_x_m = -2.2;
  p.sites_x_m = {-1.6, -1.2, -0.8, -0.4};
  p.site_ids = {4, 3, 2, 1};
  p.site_dwell_s = 2.0;
  p.sun_irradiance = 0.0;
  p.ambient = 0.9;
  p.camera_shadows = false;
  p.lighting_changes = false;
  return p;
}

TEST(ProjectionOnTheSimulator, LeafNearerThanTheDepthNearLimitGetsNoBackgroundPoints) {
  const cs::SimulationParams sp = lab_ranging_points();
  cs::Simulation sim(sp);
  // Standing at point 1 (the last stop): a LiDAR sweep and the camera frame of its stamp.
  const double t_s = sim.trajectory().stop_arrival_s(3) + 1.0;
  const auto sweep_k = static_cast<int64_t>(std::ceil(t_s * sp.lidar_rate_hz));
  const auto frame_k = static_cast<int64_t>(std::llround(static_cast<double>(sweep_k) / sp.lidar_rate_hz * sp.camera_rate_hz));
  const cs::CameraShot shot = sim.camera_frame(frame_k);
  const cs::LidarSweep sweep = sim.lidar_sweep(sweep_k);
  ASSERT_EQ(shot.t_ns, sweep.t_start_ns);
  ASSERT_EQ(shot.state.site, 1u);
  const cp::CameraModel cam = camera_model_of(sim);

  // The scene: one leaf in view, at the image border; all of it nearer than the D435's 0.3 m (no depth), and
  // no LiDAR beam hits it (the LiDAR's leaf returns are outside the camera's view).
  const cc::InstanceSet truth = truth_instances(sim, shot.frame.instance_id, 150);
  ASSERT_EQ(truth.instances.size(), 1u);
  const uint32_t leaf = truth.instances[0].id;
  ASSERT_EQ(sim.instance_class(leaf), cs::kClassLeaf);
  const cv::Mat mask = shot.frame.instance_id == static_cast<int32_t>(leaf);
  double z_max = 0.0;
  cv::minMaxLoc(shot.frame.true_depth_m, nullptr, &z_max, nullptr, nullptr, mask);
  EXPECT_LT(z_max, sp.depth_min_m);
  int valid_on_leaf = 0;
  for (int v = 0; v < mask.rows; ++v) {
    for (int u = 0; u < mask.cols; ++u) valid_on_leaf += mask.at<uint8_t>(v, u) != 0 && shot.frame.depth_mm.at<uint16_t>(v, u) != 0;
  }
  EXPECT_EQ(valid_on_leaf, 0);
  EXPECT_EQ(std::count(sweep.scan.instance_id.begin(), sweep.scan.instance_id.end(), leaf), 0);

  // Its contour traced from the mask grown by 1 px: a segmenter's boundary error lets in a rim of the floor.
  cv::Mat grown;
  cv::dilate(mask, grown, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
  cc::InstanceSet instances = truth;
  instances.instances[0].contours = outer_contours(grown, 1);

  const cp::ImagePoints img = project_sweep(sim, sweep, cam);
  const cp::DepthRays rays(cam);

  // Without the coverage rule: what the leaf gets is floor, metres behind it.
  cp::ScreeningParams off;
  off.min_depth_coverage = 0.0;
  const cp::ObjectScreening before = cp::screen(img, shot.frame.depth_mm, rays, instances, off).objects.at(0);
  std::printf("point 1: leaf %u, true Z_C <= %.3f m; without the rule %zu LiDAR points (%zu in the contour), %zu depth "
              "points (%zu valid in the contour) kept\n", leaf, z_max, before.lidar_points_m.size(), before.lidar_inside,
              before.depth_points_m.size(), before.depth_inside);
  ASSERT_GT(before.lidar_points_m.size() + before.depth_points_m.size(), 0u);
  for (uint32_t i : before.lidar_source_index) EXPECT_EQ(sim.instance_class(sweep.scan.instance_id[i]), cs::kClassSoil);
  // Floor metres behind the leaf (the nearest floor in view is ~0.9 m from the camera).
  for (const auto& q : before.lidar_points_m) EXPECT_GT(q.z(), z_max + 0.5);
  for (const auto& q : before.depth_points_m) EXPECT_GT(q.z(), z_max + 0.5);

  // With it (defaults): the interior has (nearly) no valid depth; the depth camera did not measure the leaf.
  const cp::ObjectScreening after = cp::screen(img, shot.frame.depth_mm, rays, instances, cp::ScreeningParams{}).objects.at(0);
  std::printf("with it: interior %zu grid px, %zu valid\n", after.depth_interior_pixels, after.depth_interior_valid);
  ASSERT_GT(after.depth_interior_pixels, 1000u);
  EXPECT_LT(static_cast<double>(after.depth_interior_valid),
            0.1 * cp::ScreeningParams{}.min_depth_coverage * static_cast<double>(after.depth_interior_pixels));
  EXPECT_TRUE(after.depth_unmeasured);
  EXPECT_TRUE(after.lidar_points_m.empty());
  EXPECT_TRUE(after.depth_points_m.empty());
  EXPECT_EQ(after.lidar_on_depth_hole, after.lidar_inside);
}

}  // namespace
