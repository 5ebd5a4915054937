// Projection and contour screening per frame (components/projection, DESIGN §5 step 7) on a real simulated frame
// (default field, rig and drive scenario): the LiDAR sweep (16 rings, 0.2 deg), the 640 x 480 aligned depth, and
// the contours of the 10 largest leaves / stalks traced from the ground-truth instance image.
//   projection   ours (transform + FOV matching + distortion) vs cv::projectPoints on the same points (baseline;
//                it neither transforms per point in our way nor filters)
//   screening    the whole per-frame step (LiDAR point in polygon, depth back-projection, clustering)
//   clustering   our Euclidean clustering vs pcl::EuclideanClusterExtraction on the same points (one leaf's
//                depth points and the whole sweep), with the check that both give the same clusters
// Thread CPU time (CLOCK_THREAD_CPUTIME_ID), medians (and minima) over `rounds` repetitions; compare ratios
// within one run. Usage: bench_projection [rounds (default 15)]
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include "cornfusion/projection/camera_model.hpp"
#include "cornfusion/projection/euclidean_cluster.hpp"
#include "cornfusion/projection/projection.hpp"
#include "cornfusion/projection/screening.hpp"
#include "cornfusion/sim/camera_intrinsics.hpp"
#include "cornfusion/sim/field.hpp"
#include "cornfusion/sim/simulation.hpp"

#include "bench_machine.hpp"

namespace cp = cornfusion::projection;
namespace cc = cornfusion::common;
namespace cs = cornfusion::sim;

namespace {

using cornfusion::bench::cpu_model;
using cornfusion::bench::load_average;
using cornfusion::bench::thread_cpu_ms;



struct Stat {
  double median = 0.0;
  double min = 0.0;
};

Stat time_it(int rounds, const std::function<void()>& fn) {
  std::vector<double> v;
  for (int r = 0; r < rounds; ++r) {
    const double t0 = thread_cpu_ms();
    fn();
    v.push_back(thread_cpu_ms() - t0);
  }
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return {n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]), v.front()};
}



void row(const char* what, const Stat& s, const Stat* baseline, const char* baseline_name = "baseline") {
  if (baseline) {
    std::printf("  %-58s %8.3f ms  (min %7.3f)  %.2f x %s\n", what, s.median, s.min,
                baseline->median > 0.0 ? s.median / baseline->median : 0.0, baseline_name);
  } else {
    std::printf("  %-58s %8.3f ms  (min %7.3f)\n", what, s.median, s.min);
  }
}

using Clusters = std::set<std::vector<uint32_t>>;

Clusters pcl_clusters(const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud, double tol) {
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  tree->setInputCloud(cloud);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(tol);
  ec.setMinClusterSize(1);
  ec.setMaxClusterSize(std::numeric_limits<int>::max());
  ec.setSearchMethod(tree);
  ec.setInputCloud(cloud);
  std::vector<pcl::PointIndices> found;
  ec.extract(found);
  Clusters out;
  for (const auto& c : found) {
    std::vector<uint32_t> v(c.indices.begin(), c.indices.end());
    std::sort(v.begin(), v.end());
    out.insert(v);
  }
  return out;
}

void compare_clustering(const char* name, const std::vector<Eigen::Vector3f>& pts, double tol, int rounds) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : pts) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  cp::ClusterOptions o;
  o.tolerance_m = tol;
  const auto ours = cp::euclidean_clusters(pts, o);
  const Clusters a(ours.begin(), ours.end()), b = pcl_clusters(cloud, tol);
  std::printf(" %s: %zu points, tolerance %.3f m: ours %zu clusters, PCL %zu clusters, %s\n", name, pts.size(), tol,
              a.size(), b.size(), a == b ? "identical" : "DIFFERENT");
  const Stat base = time_it(rounds, [&] { (void)pcl_clusters(cloud, tol); });
  const Stat mine = time_it(rounds, [&] { (void)cp::euclidean_clusters(pts, o); });
  row("pcl::EuclideanClusterExtraction (baseline, incl. tree)", base, nullptr);
  row("ours (kd-tree + radius growth, incl. tree)", mine, &base, "PCL");
}

}  // namespace

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::max(1, std::atoi(argv[1])) : 15;
  std::printf("bench_projection: one thread, thread CPU time, medians (min) over %d rounds\n", rounds);
  std::printf("machine: %s, load average %s\n", cpu_model().c_str(), load_average().c_str());

  // One real frame of the simulator (default rig and field, drive scenario): camera frame 0 and LiDAR sweep 0
  // (the pair FusionSync makes), contours of the 10 largest leaves / stalks of its ground-truth instance image.
  cs::Simulation sim(cs::SimulationParams{});
  const cs::CameraShot shot = sim.camera_frame(0);
  const cs::LidarSweep lidar_sweep = sim.lidar_sweep(0);
  cc::CameraIntrinsics k = cs::to_camera_intrinsics(sim.camera()->intrinsics());
  const cp::CameraModel pinhole = cp::make_camera_model(k);
  k.distortion_model = "plumb_bob";
  k.distortion = {-0.05, 0.02, 0.0005, -0.0003, 0.0};  // a D435-like small distortion, for its cost only
  const cp::CameraModel distorted = cp::make_camera_model(k);
  const Eigen::Isometry3d T_optical_lidar = sim.published_extrinsics().T_camera_optical_lidar;
  std::vector<Eigen::Vector3f> sweep;
  for (std::size_t i = 0; i < lidar_sweep.scan.size(); ++i) {
    sweep.emplace_back(lidar_sweep.scan.x_m[i], lidar_sweep.scan.y_m[i], lidar_sweep.scan.z_m[i]);
  }
  const cv::Mat& depth = shot.frame.depth_mm;
  cc::InstanceSet instances;
  instances.image_width = depth.cols;
  instances.image_height = depth.rows;
  {
    std::map<int32_t, int> pixels;
    for (int y = 0; y < depth.rows; ++y) {
      for (int x = 0; x < depth.cols; ++x) ++pixels[shot.frame.instance_id.at<int32_t>(y, x)];
    }
    std::vector<std::pair<int, int32_t>> by_size;
    for (const auto& [id, n] : pixels) {
      const uint8_t cls = sim.instance_class(static_cast<uint32_t>(id));
      if (id != 0 && (cls == cs::kClassLeaf || cls == cs::kClassStalk)) by_size.emplace_back(n, id);
    }
    std::sort(by_size.rbegin(), by_size.rend());
    for (std::size_t i = 0; i < std::min<std::size_t>(10, by_size.size()); ++i) {
      const int32_t id = by_size[i].second;
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(shot.frame.instance_id == id, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
      cc::Instance in;
      in.id = static_cast<uint32_t>(id);
      in.object_class = static_cast<cc::ObjectClass>(sim.instance_class(static_cast<uint32_t>(id)));
      for (const auto& c : contours) {
        if (c.size() < 3) continue;
        cc::Contour f;
        for (const auto& q : c) f.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
        in.contours.push_back(std::move(f));
      }
      instances.instances.push_back(std::move(in));
    }
  }
  std::size_t vertices = 0;
  for (const auto& in : instances.instances) {
    for (const auto& c : in.contours) vertices += c.size();
  }

  const cp::ImagePoints in_view = cp::project_points(sweep, T_optical_lidar, pinhole);
  std::printf("simulator frame: %zu LiDAR points (%zu in the camera's view, %zu behind, %zu outside), %dx%d depth, "
              "%zu instances (%zu contour vertices)\n",
              sweep.size(), in_view.pixels_px.size(), in_view.behind_camera, in_view.outside_fov, depth.cols, depth.rows,
              instances.instances.size(), vertices);

  std::printf("projection (eqs. 1-2, FOV matching):\n");
  std::vector<cv::Point3f> sweep_cv;
  for (const auto& p : sweep) sweep_cv.emplace_back(p.x(), p.y(), p.z());
  cv::Mat rvec, Rd(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Rd.at<double>(i, j) = T_optical_lidar.linear()(i, j);
  cv::Rodrigues(Rd, rvec);
  const cv::Vec3d tvec(T_optical_lidar.translation().x(), T_optical_lidar.translation().y(), T_optical_lidar.translation().z());
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
  std::vector<cv::Point2f> projected;
  const Stat cv_proj = time_it(rounds, [&] { cv::projectPoints(sweep_cv, rvec, tvec, K, cv::Mat(k.distortion), projected); });
  row("cv::projectPoints, plumb_bob, all points (baseline)", cv_proj, nullptr);
  row("ours, pinhole", time_it(rounds, [&] { (void)cp::project_points(sweep, T_optical_lidar, pinhole); }), &cv_proj);
  row("ours, plumb_bob", time_it(rounds, [&] { (void)cp::project_points(sweep, T_optical_lidar, distorted); }), &cv_proj);

  std::printf("screening (per frame, defaults: depth stride 2, clustering on):\n");
  const cp::DepthRays rays(pinhole);
  Stat rays_stat = time_it(3, [&] { const cp::DepthRays r2(distorted); (void)r2; });
  row("ray table of a distorted camera (once per camera)", rays_stat, nullptr);
  cp::ScreeningParams sp;
  const auto result = cp::screen(in_view, depth, rays, instances, sp);
  std::size_t lidar_kept = 0, depth_kept = 0, depth_inside = 0;
  for (const auto& o : result.objects) {
    lidar_kept += o.lidar_points_m.size();
    depth_kept += o.depth_points_m.size();
    depth_inside += o.depth_inside;
  }
  std::printf("  (kept: %zu LiDAR points, %zu of %zu depth points in the contours)\n", lidar_kept, depth_kept, depth_inside);
  const Stat proj = time_it(rounds, [&] { (void)cp::project_points(sweep, T_optical_lidar, pinhole); });
  const Stat scr = time_it(rounds, [&] { (void)cp::screen(in_view, depth, rays, instances, sp); });
  row("projection", proj, nullptr);
  row("screening (point in polygon, back-projection, clustering)", scr, nullptr);
  row("projection + screening", Stat{proj.median + scr.median, proj.min + scr.min}, nullptr);
  sp.cluster = false;
  row("screening without clustering", time_it(rounds, [&] { (void)cp::screen(in_view, depth, rays, instances, sp); }), &scr, "screening");
  sp.cluster = true;
  sp.depth_stride_px = 1;
  row("screening, depth stride 1", time_it(std::max(1, rounds / 3), [&] { (void)cp::screen(in_view, depth, rays, instances, sp); }), &scr, "screening");

  std::printf("Euclidean clustering, ours vs PCL (same input):\n");
  cp::ScreeningParams raw;
  raw.cluster = false;
  const auto unclustered = cp::screen(in_view, depth, rays, instances, raw);
  compare_clustering("the largest object's depth points (stride 2)", unclustered.objects[0].depth_points_m, 0.02, rounds);
  compare_clustering("the whole LiDAR sweep", sweep, 0.05, std::max(1, rounds / 3));
  return 0;
}
