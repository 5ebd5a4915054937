// The whole pipeline per stage on field_row (issue 6; docs/performance.md, "Whole pipeline per stage"): N
// consecutive reference frames of the field_row scenario (one LiDAR sweep, the camera frame nearest its stamp,
// the IMU samples since the previous sweep), each stage's *library* call timed on one thread, in pipeline order,
// each fed the previous stage's output, as the graph does (DESIGN §5):
//   oracle segmentation -> mask post-processing -> leaf merge -> overlap check -> projection -> contour
//   screening -> FILL-DBSCAN -> FrameFusion (registration per sensor, gyro, weights) -> ranging per object
// and, reported apart (it is not fed onward: the COCO test model finds no corn), the neural stage: the
// YOLOv8n-seg forward + decode (YoloSegmenter::detect) of the same colour image, when ../shared/data/yolov8n-seg
// has the model.
// Parameters: the simulator's, the segmenter's, the leaf stages', the screening's and FILL-DBSCAN's are read from
// launch_yaml/eval/field_row.yaml by the launch loader, exactly as `corn eval field_row` reads them (so the
// component libraries must be built); MotionFusion's and ObjectRanging's are launch_yaml/include/fusion.yaml's
// (fusion_mode object_noise_model, method ndt_lm, mode fused with the frame's weights, viewing_origin base_link,
// alpha 0.05 m, min_points 5; set below, that file needs the viz components).
// Not timed: the simulator, the message conversions and the transport between the stages, and what a component
// adds around its library call (stamp pairing, counters). OpenCV runs on one thread (cv::setNumThreads(1)).
// Per stage: thread CPU time and wall time, median and min over the frames; the share of the total (medians, all
// stages but the neural one) and that total against the budget: 100 ms per frame (LiDAR reference rate 10 Hz) on
// one core. The recognition stages run on every camera frame (30 Hz): the line after it scales them by
// camera_rate_hz / lidar_rate_hz for the graph's load per 100 ms.
//   build/bin/bench_pipeline [FRAMES=20] [FIRST_SWEEP=29]
// The defaults: sweeps 30-49 (t = 3.0-4.9 s, sweep 29 only as FrameFusion's first previous frame), 10 driving up to
// site 1 and 10 standing there (the line "simulator:" says how many of each).
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "cornfusion/common/camera_info.hpp"
#include "cornfusion/common/instances.hpp"
#include "cornfusion/fusion/motion_fusion.hpp"
#include "cornfusion/leaf_postprocess/depth.hpp"
#include "cornfusion/leaf_postprocess/leaf_merge.hpp"
#include "cornfusion/leaf_postprocess/mask_postprocess.hpp"
#include "cornfusion/leaf_postprocess/overlap_check.hpp"
#include "cornfusion/projection/camera_model.hpp"
#include "cornfusion/projection/projection.hpp"
#include "cornfusion/projection/screening.hpp"
#include "cornfusion/ranging/object_range.hpp"
#include "cornfusion/runtime/launch.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/parameters.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "cornfusion/segmentation/oracle.hpp"
#include "cornfusion/segmentation/segmenter_params.hpp"
#include "cornfusion/segmentation/yolo_segmenter.hpp"
#include "cornfusion/sim/simulation.hpp"
#include "cornfusion/stalks/fill_dbscan.hpp"

#include "bench_machine.hpp"

using namespace cornfusion;

namespace {

using bench::cpu_model;
using bench::load_average;
using bench::thread_cpu_ms;

double wall_ms() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

/// Thread CPU and wall time of every call of one stage, one entry per frame.
struct StageTimes {
  std::string name;
  std::vector<double> cpu_ms, wall_ms;
};

struct Stat {
  double median = 0.0;
  double min = 0.0;
};

Stat stat_of(std::vector<double> v) {
  if (v.empty()) return {};
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return {n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]), v.front()};
}

/// Runs `fn` and adds its thread CPU and wall time to `t`.
template <typename F>
auto timed(StageTimes& t, F&& fn) {
  const double c0 = thread_cpu_ms(), w0 = wall_ms();
  auto out = fn();
  t.cpu_ms.push_back(thread_cpu_ms() - c0);
  t.wall_ms.push_back(wall_ms() - w0);
  return out;
}

const runtime::ParamValues* parameters_of(const runtime::LaunchDescription& launch, const std::string& cls,
                                          const std::string& name = "") {
  for (const auto& p : launch.processes) {
    for (const auto& c : p.components) {
      if (c.class_name == cls && (name.empty() || c.options.name == name)) return &c.options.parameters;
    }
  }
  return nullptr;
}

/// The parameters of `values` that aggregate P declares (a component's own wiring keys left out), built.
template <typename P>
P build_declared(const runtime::ParamValues* values) {
  const runtime::ParamBinder<P> binder;
  runtime::ParamValues mine;
  if (values) {
    for (const auto& kv : *values) {
      if (binder.schema().find(kv.first)) mine.push_back(kv);
    }
  }
  return binder.build(mine);
}

std::vector<Eigen::Vector3d> to_double(const std::vector<Eigen::Vector3f>& v) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(v.size());
  for (const auto& p : v) out.push_back(p.cast<double>());
  return out;
}

/// One object after StalkClustering: a leaf as screened, or one stalk (its members' points).
struct PipelineObject {
  uint32_t id = 0;
  common::ObjectClass object_class = common::ObjectClass::kUnknown;
  std::vector<Eigen::Vector3d> lidar_m, depth_m;  ///< camera optical frame
};

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::max(2, std::atoi(argv[1])) : 20;
  const int64_t first_sweep = argc > 2 ? std::max(0, std::atoi(argv[2])) : 29;
  cv::setNumThreads(1);
  std::printf("bench_pipeline: field_row, %d reference frames from LiDAR sweep %lld, one thread (OpenCV threads %d), "
              "thread CPU and wall time per stage call\n",
              frames, static_cast<long long>(first_sweep), cv::getNumThreads());
  std::printf("machine: %s, load average %s\n", cpu_model().c_str(), load_average().c_str());

  // ---- parameters: launch_yaml/eval/field_row.yaml, read as `corn eval field_row` reads it -----------------
  const runtime::LoadReport report = runtime::load_component_libraries(runtime::component_search_path());
  for (const std::string& e : report.errors) std::fprintf(stderr, "warning: %s\n", e.c_str());
  const std::string root = CORNFUSION_SOURCE_DIR;
  const std::string launch_file = root + "/launch_yaml/eval/field_row.yaml";
  runtime::LaunchDescription launch;
  try {
    launch = runtime::load_launch_file(launch_file, {}, runtime::ComponentRegistry::instance());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  const auto* sim_values = parameters_of(launch, "cornfusion::sim::FieldSimulator");
  const auto* seg_values = parameters_of(launch, "cornfusion::segmentation::Segmenter");
  if (!sim_values || !seg_values) {
    std::fprintf(stderr, "%s: no FieldSimulator or Segmenter\n", launch_file.c_str());
    return 1;
  }
  sim::SimulationParams sp = runtime::ParamBinder<sim::SimulationParams>().build(*sim_values);
  const segmentation::OracleParams op = runtime::ParamBinder<segmentation::SegmenterParams>().build(*seg_values).oracle();
  uint64_t seed = 1;
  for (const auto& [k, v] : *seg_values) {
    if (k == "seed") seed = static_cast<uint64_t>(std::get<int64_t>(v));
  }
  const auto mpp = build_declared<leaf_postprocess::MaskPostprocessParams>(
      parameters_of(launch, "cornfusion::leaf_postprocess::MaskPostprocess"));
  const auto lmp = build_declared<leaf_postprocess::LeafMergeParams>(
      parameters_of(launch, "cornfusion::leaf_postprocess::LeafMerge"));
  const auto ocp = build_declared<leaf_postprocess::OverlapCheckParams>(
      parameters_of(launch, "cornfusion::leaf_postprocess::OverlapCheck"));
  const auto scp = build_declared<projection::ScreeningParams>(
      parameters_of(launch, "cornfusion::projection::ContourScreening"));
  const auto fdp = build_declared<stalks::FillDbscanParams>(
      parameters_of(launch, "cornfusion::stalks::StalkClustering", "stalks"));
  // launch_yaml/include/fusion.yaml's MotionFusion and ObjectRanging.
  fusion::MotionFusionParams mfp = build_declared<fusion::MotionFusionParams>(nullptr);
  mfp.mode = "object_noise_model";
  mfp.method = "ndt_lm";
  ranging::RangingOptions ro;
  ro.alpha_radius_m = 0.05;
  ro.origin_base_link_m = Eigen::Vector3d::Zero();  // viewing_origin: base_link
  const std::size_t ranging_min_points = 5;
  std::printf("parameters: launch_yaml/eval/field_row.yaml (merge %s, radius %.0f px; FILL-DBSCAN plane %.3f m / %d, "
              "segments %.3f m / %d; screening depth stride %d px) + launch_yaml/include/fusion.yaml (%s, %s)\n",
              lmp.method.c_str(), lmp.radius_px, fdp.plane_eps_m, fdp.plane_min_points, fdp.segment_eps_m,
              fdp.segment_min_points, scp.depth_stride_px, mfp.method.c_str(), mfp.mode.c_str());

  // ---- the frames ----------------------------------------------------------------------------------------
  const double s0 = thread_cpu_ms();
  sim::Simulation simulation(sp);
  const sim::Extrinsics& x = simulation.published_extrinsics();  // what /tf_static carries
  const auto& pk = simulation.camera()->intrinsics();
  common::CameraIntrinsics ci;  // as the simulator's camera info
  ci.width = static_cast<uint32_t>(pk.width);
  ci.height = static_cast<uint32_t>(pk.height);
  ci.fx_px = pk.fx_px;
  ci.fy_px = pk.fy_px;
  ci.cx_px = pk.cx_px;
  ci.cy_px = pk.cy_px;
  ci.distortion_model = "plumb_bob";
  ci.distortion.assign(5, 0.0);
  const projection::CameraModel camera = projection::make_camera_model(ci);
  const projection::DepthRays rays(camera);  // ContourScreening: once per camera
  const Eigen::Isometry3d T_base_optical = x.T_base_camera_optical;
  const Eigen::Isometry3d T_optical_base = T_base_optical.inverse();
  const Eigen::Vector3d up_optical = T_optical_base.linear() * Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d R_optical_imu = (T_optical_base * x.T_base_imu).linear();

  struct Frame {
    int64_t stamp_ns = 0;
    sim::CameraShot shot;
    sim::LidarSweep sweep;
    std::vector<fusion::GyroSample> gyro;  ///< since the previous reference frame
  };
  std::vector<Frame> in;
  int64_t imu_k = 0;
  int moving = 0, standing = 0;
  for (int64_t k = first_sweep; k <= first_sweep + frames; ++k) {  // one more: the first is FrameFusion's previous
    Frame f;
    f.sweep = simulation.lidar_sweep(k);
    f.stamp_ns = f.sweep.t_start_ns;
    const int64_t cam_k = std::llround(static_cast<double>(f.stamp_ns) * 1e-9 * sp.camera_rate_hz);
    f.shot = simulation.camera_frame(cam_k);
    const int64_t previous_ns = in.empty() ? f.stamp_ns - 100'000'000 : in.back().stamp_ns;
    for (; simulation.imu_time_ns(imu_k) <= f.stamp_ns; ++imu_k) {
      const sim::ImuSample s = simulation.imu_sample(imu_k);
      if (simulation.imu_time_ns(imu_k) <= previous_ns) continue;
      f.gyro.push_back({s.t_s, s.angular_velocity_radps});
    }
    if (k > first_sweep) (f.shot.state.site == 0 ? moving : standing) += 1;
    in.push_back(std::move(f));
  }
  std::printf("simulator: %zu plants, %d + 1 frames rendered in %.0f ms CPU (not timed below); %d frames moving, %d "
              "standing at a site\n",
              simulation.field().plants.size(), frames, thread_cpu_ms() - s0, moving, standing);

  // ---- the neural stage, apart -----------------------------------------------------------------------------
  StageTimes yolo_t{"yolov8_onnx detect (YOLOv8n-seg 320 px, neural)", {}, {}};
  std::vector<double> yolo_forward;
  std::optional<segmentation::YoloSegmenter> yolo;
  const std::string model = std::string(CORNFUSION_YOLO_DATA_DIR) + "/yolov8n-seg-coco-320.onnx";
  if (std::ifstream(model).good()) {
    segmentation::YoloOptions yo;
    yo.model_path = model;
    yolo.emplace(yo);
    (void)yolo->detect(in.front().shot.frame.rgb8);  // warm-up: the first forward allocates
  }

  // ---- the pipeline, frame by frame ----------------------------------------------------------------------
  std::vector<StageTimes> t = {{"segmentation: oracle (truth + error model)", {}, {}},
                               {"mask post-processing", {}, {}},
                               {"leaf merge (" + lmp.method + ")", {}, {}},
                               {"overlap check", {}, {}},
                               {"projection (eqs. 1-2, FOV)", {}, {}},
                               {"contour screening (+ clustering)", {}, {}},
                               {"stalks: FILL-DBSCAN", {}, {}},
                               {"FrameFusion (NDT x 2, gyro, weights)", {}, {}},
                               {"ranging per object (range_object)", {}, {}}};
  constexpr std::size_t kCameraStages = 4;  // segmentation .. overlap check run per camera frame
  fusion::FrameFusion frame_fusion(mfp);
  std::size_t n_inst = 0, n_fragments = 0, n_checked = 0, n_lidar_pts = 0, n_depth_pts = 0;
  std::size_t n_stalk_pts = 0, n_stalks = 0, n_ranged = 0;
  std::size_t lidar_ok = 0, depth_ok = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Frame& f = in[i];
    const bool timed_frame = i > 0;  // frame 0: warm-up and FrameFusion's first previous frame
    std::vector<StageTimes> scratch = t;
    std::vector<StageTimes>& tt = timed_frame ? t : scratch;
    const sim::RgbdFrame& rgbd = f.shot.frame;
    const int64_t stamp_ns = static_cast<int64_t>(std::llround(sp.start_time_s * 1e9)) + f.shot.t_ns;

    if (yolo && timed_frame) {
      const segmentation::YoloOutput y = timed(yolo_t, [&] { return yolo->detect(rgbd.rgb8); });
      yolo_forward.push_back(y.timings.forward_ms);
    }
    const segmentation::OracleResult seg = timed(tt[0], [&] {
      return segmentation::oracle_segment(rgbd.instance_id, rgbd.object_class, rgbd.rgb8, op, seed, stamp_ns);
    });
    const auto post = timed(tt[1], [&] { return leaf_postprocess::postprocess_masks(seg.set, mpp); });
    leaf_postprocess::DepthFrame depth;
    depth.depth_mm = rgbd.depth_mm;
    depth.fx_px = ci.fx_px;
    depth.fy_px = ci.fy_px;
    depth.cx_px = ci.cx_px;
    depth.cy_px = ci.cy_px;
    const auto merged = timed(tt[2], [&] { return leaf_postprocess::merge_leaves(post.instances, lmp, &depth); });
    const auto checked = timed(tt[3], [&] { return leaf_postprocess::check_overlap(merged.instances, depth, ocp); });

    std::vector<Eigen::Vector3f> xyz;  // read_xyz of the sweep's PointCloud2
    xyz.reserve(f.sweep.scan.size());
    for (std::size_t p = 0; p < f.sweep.scan.size(); ++p) {
      xyz.emplace_back(f.sweep.scan.x_m[p], f.sweep.scan.y_m[p], f.sweep.scan.z_m[p]);
    }
    projection::ProjectionOptions po;
    po.min_depth_m = scp.lidar_min_z_m;
    const projection::ImagePoints lidar = timed(tt[4], [&] {
      return projection::project_points(xyz, x.T_camera_optical_lidar, camera, po);
    });
    const projection::ScreeningResult screened = timed(tt[5], [&] {
      return projection::screen(lidar, rgbd.depth_mm, rays, checked.instances, scp);
    });

    // StalkClustering: the stalk objects' depth points (points: depth), FILL-DBSCAN, one object per stalk.
    std::vector<Eigen::Vector3d> stalk_pts;
    std::vector<uint32_t> stalk_ids;
    for (const auto& o : screened.objects) {
      if (o.object_class != common::ObjectClass::kStalk) continue;
      for (const auto& p : o.depth_points_m) {
        stalk_pts.push_back(p.cast<double>());
        stalk_ids.push_back(o.instance_id);
      }
    }
    const stalks::FillDbscanResult fill =
        timed(tt[6], [&] { return stalks::fill_dbscan(stalk_pts, stalk_ids, up_optical, fdp); });
    std::vector<PipelineObject> objects;
    for (const auto& o : screened.objects) {
      if (o.object_class == common::ObjectClass::kStalk) continue;
      objects.push_back({o.instance_id, o.object_class, to_double(o.lidar_points_m), to_double(o.depth_points_m)});
    }
    for (const stalks::Stalk& s : fill.stalks) {
      if (s.mask_ids.empty()) continue;
      PipelineObject po2{s.mask_ids.front(), common::ObjectClass::kStalk, {}, {}};
      for (std::size_t k : s.point_indices) po2.depth_m.push_back(stalk_pts[k]);
      for (const auto& o : screened.objects) {  // the LiDAR points of its instances, carried along
        if (std::binary_search(s.mask_ids.begin(), s.mask_ids.end(), o.instance_id)) {
          for (const auto& p : o.lidar_points_m) po2.lidar_m.push_back(p.cast<double>());
        }
      }
      objects.push_back(std::move(po2));
    }

    fusion::FusionFrame ff;
    ff.stamp_s = 1e-9 * static_cast<double>(f.stamp_ns);
    for (const auto& o : objects) ff.objects.push_back({o.id, o.lidar_m, o.depth_m});
    ff.gyro = f.gyro;
    ff.imu_extrinsics_known = true;
    ff.R_frame_imu = R_optical_imu;
    const fusion::FrameFusionResult fr = timed(tt[7], [&] { return frame_fusion.process(ff); });

    // ObjectRanging: per object, its points in base_link, both sensors with enough points, range_object.
    const std::size_t ranged = timed(tt[8], [&] {
      std::size_t n = 0;
      for (std::size_t k = 0; k < objects.size(); ++k) {
        const auto& o = objects[k];
        const bool use_l = o.lidar_m.size() >= ranging_min_points, use_d = o.depth_m.size() >= ranging_min_points;
        std::vector<Eigen::Vector3d> used;
        used.reserve(o.lidar_m.size() + o.depth_m.size());
        if (use_l || !use_d) for (const auto& p : o.lidar_m) used.push_back(T_base_optical * p);
        if (use_d || !use_l) for (const auto& p : o.depth_m) used.push_back(T_base_optical * p);
        if (used.empty()) continue;
        const ranging::ObjectRange r = ranging::range_object(used, ro);
        n += std::isfinite(r.mean_forward_distance_m) ? 1 : 0;
      }
      return n;
    });

    if (timed_frame) {
      n_inst += seg.set.instances.size();
      n_fragments += merged.leaf_fragments;
      n_checked += checked.instances.instances.size();
      for (const auto& o : screened.objects) {
        n_lidar_pts += o.lidar_points_m.size();
        n_depth_pts += o.depth_points_m.size();
      }
      n_stalk_pts += stalk_pts.size();
      n_stalks += fill.stalks.size();
      n_ranged += ranged;
      lidar_ok += fr.lidar.state == fusion::SensorState::kAvailable ? 1 : 0;
      depth_ok += fr.depth.state == fusion::SensorState::kAvailable ? 1 : 0;
    }
  }
  const double nf = frames;
  std::printf("per frame (mean): %.1f oracle instances (%.1f leaf fragments into the merge) -> %.1f after the overlap "
              "check; %.0f LiDAR + %.0f depth points kept; %.0f stalk points -> %.1f stalks; %.1f objects ranged; "
              "registration available: LiDAR %zu, depth %zu of %d frames\n\n",
              static_cast<double>(n_inst) / nf, static_cast<double>(n_fragments) / nf,
              static_cast<double>(n_checked) / nf, static_cast<double>(n_lidar_pts) / nf,
              static_cast<double>(n_depth_pts) / nf, static_cast<double>(n_stalk_pts) / nf,
              static_cast<double>(n_stalks) / nf, static_cast<double>(n_ranged) / nf, lidar_ok, depth_ok, frames);

  // ---- the table -----------------------------------------------------------------------------------------
  double total_cpu = 0.0, total_wall = 0.0, camera_cpu = 0.0, total_min = 0.0;
  for (std::size_t s = 0; s < t.size(); ++s) {
    total_cpu += stat_of(t[s].cpu_ms).median;
    total_wall += stat_of(t[s].wall_ms).median;
    total_min += stat_of(t[s].cpu_ms).min;
    if (s < kCameraStages) camera_cpu += stat_of(t[s].cpu_ms).median;
  }
  std::printf("| stage (pipeline order) | CPU median ms | CPU min ms | wall median ms | share of total |\n");
  std::printf("|---|---:|---:|---:|---:|\n");
  for (const StageTimes& s : t) {
    const Stat c = stat_of(s.cpu_ms), w = stat_of(s.wall_ms);
    std::printf("| %s | %.2f | %.2f | %.2f | %.1f %% |\n", s.name.c_str(), c.median, c.min, w.median,
                total_cpu > 0.0 ? 100.0 * c.median / total_cpu : 0.0);
  }
  std::printf("| **total, all but the neural stage** | **%.2f** | %.2f (sum of minima) | %.2f | 100 %% |\n", total_cpu,
              total_min, total_wall);
  if (yolo) {
    const Stat c = stat_of(yolo_t.cpu_ms), w = stat_of(yolo_t.wall_ms), fw = stat_of(yolo_forward);
    std::printf("| %s, apart | %.2f | %.2f | %.2f | (forward %.2f ms wall) |\n", yolo_t.name.c_str(), c.median, c.min,
                w.median, fw.median);
  } else {
    std::printf("neural stage: skipped (no %s)\n", model.c_str());
  }
  const double budget_ms = 1e3 / sp.lidar_rate_hz;
  const double per_camera = sp.camera_rate_hz / sp.lidar_rate_hz;
  const double graph_cpu = total_cpu + (per_camera - 1.0) * camera_cpu;
  std::printf("\nbudget: %.0f ms per reference frame (LiDAR %.0f Hz) on one core, all stages but the neural one\n",
              budget_ms, sp.lidar_rate_hz);
  std::printf("  one scan + one depth frame:  %.2f ms CPU = %.3f x the budget (%s)\n", total_cpu, total_cpu / budget_ms,
              total_cpu <= budget_ms ? "meets it" : "misses it");
  std::printf("  graph per %.0f ms (camera stages x %.0f, %.0f Hz camera): %.2f ms CPU = %.3f x the budget (%s)\n",
              budget_ms, per_camera, sp.camera_rate_hz, graph_cpu, graph_cpu / budget_ms,
              graph_cpu <= budget_ms ? "meets it" : "misses it");
  std::printf("load average at the end: %s\n", load_average().c_str());
  return 0;
}
