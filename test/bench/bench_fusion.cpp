// Fusion stages against PCL on the same input with the same result, side by side in one run:
//   voxel-nearest downsampling: ours (voxel hash, exact nearest within the voxel / in the whole
//     cloud) vs PCL (VoxelGrid centroids + KdTreeFLANN nearest of each centroid over the cloud; the
//     result of our "global" mode, checked point by point);
//   NDT registration: ours (ndt_lm, Levenberg-Marquardt) vs pcl::NormalDistributionsTransform on the
//     same downsampled pair, same voxel size and score (checked: the two transforms agree).
// Input: the real Velodyne pair of ../shared/data/small_gicp (target.ply, 69,088 points; source.ply),
// NDT on both scans downsampled with voxel-nearest at 0.25 m, 2 m voxels, Magnusson score, the guess
// 0.27 m / 2.4 deg off the reference (as test_fusion_ndt).
// Thread CPU time (CLOCK_THREAD_CPUTIME_ID), median and minimum over the rounds; both sides run on
// one thread. Ratio = PCL / ours (> 1: ours is faster).
// Usage: bench_fusion [rounds (default 5)]
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <cmath>
#include <string>
#include <vector>

#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "cornfusion/fusion/ndt.hpp"
#include "cornfusion/fusion/pcl_ndt.hpp"
#include "cornfusion/fusion/voxel_nearest.hpp"
#include "ply_reader.hpp"

#include "bench_machine.hpp"

namespace cf = cornfusion::fusion;

namespace {

using cornfusion::bench::cpu_model;
using cornfusion::bench::load_average;
using cornfusion::bench::thread_cpu_ms;



struct Stat {
  double median = 0.0;
  double min = 0.0;
};

Stat time_it(int rounds, const std::function<void()>& f) {
  std::vector<double> v;
  for (int r = 0; r < rounds; ++r) {
    const double t0 = thread_cpu_ms();
    f();
    v.push_back(thread_cpu_ms() - t0);
  }
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return {n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]), v.front()};
}



void row(const char* what, const Stat& s) { std::printf("  %-52s %9.2f ms  (min %9.2f)\n", what, s.median, s.min); }

/// PCL's voxel grid + kd-tree nearest: the indices of the nearest cloud point to each centroid.
std::vector<int> pcl_voxel_nearest(const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud, float leaf,
                                   const pcl::KdTreeFLANN<pcl::PointXYZ>& tree) {
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cloud);
  grid.setLeafSize(leaf, leaf, leaf);
  pcl::PointCloud<pcl::PointXYZ> centroids;
  grid.filter(centroids);
  std::vector<int> out;
  out.reserve(centroids.size());
  pcl::Indices idx(1);
  std::vector<float> d2(1);
  for (const auto& c : centroids) {
    tree.nearestKSearch(c, 1, idx, d2);
    out.push_back(idx[0]);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  const std::string dir = CORNFUSION_SMALL_GICP_DIR;
  std::vector<Eigen::Vector3d> target, source;
  Eigen::Matrix4d M;
  try {
    target = cf::test::read_ply_xyz(dir + "/target.ply");
    source = cf::test::read_ply_xyz(dir + "/source.ply");
    M = cf::test::read_matrix4(dir + "/T_target_source.txt");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_fusion: %s (the shared data ../shared/data/small_gicp is needed)\n", e.what());
    return 1;
  }
  std::printf("bench_fusion: %s, %ld cores, load %s, %d rounds\n", cpu_model().c_str(),
              sysconf(_SC_NPROCESSORS_ONLN), load_average().c_str(), rounds);

  // ---- voxel-nearest ------------------------------------------------------------------------------------------
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& p : target) cloud->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                                              static_cast<float>(p.z())));
  for (float leaf : {0.1f, 0.25f}) {
    cf::VoxelNearestParams vp;
    vp.leaf_size_m = static_cast<double>(leaf);
    std::printf("\nvoxel-nearest, target.ply (%zu points), leaf %.2f m:\n", target.size(), static_cast<double>(leaf));
    cf::VoxelNearestResult within, global;
    const Stat s_within = time_it(rounds, [&] { within = cf::voxel_nearest_downsample(target, vp); });
    vp.search = "global";
    const Stat s_global = time_it(rounds, [&] { global = cf::voxel_nearest_downsample(target, vp); });
    std::vector<int> pcl_idx;
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    const Stat s_tree = time_it(rounds, [&] { tree.setInputCloud(cloud); });
    const Stat s_pcl = time_it(rounds, [&] { pcl_idx = pcl_voxel_nearest(cloud, leaf, tree); });
    const Stat s_pcl_all{s_pcl.median + s_tree.median, s_pcl.min + s_tree.min};
    // Same result. (1) PCL's kd-tree queried at our centroids finds a point at the same distance as
    // ours in every voxel; it may be another point at exactly that distance (a voxel of two points
    // has its centroid half-way: we take the smaller index, FLANN either). (2) PCL's whole pipeline:
    // its centroids are float sums, and it indexes voxels by floor(x * (1 / leaf)) in float, we by
    // floor(x / leaf) in double, so a point within rounding of a voxel face can change voxel.
    std::size_t same_distance = 0, same_point = 0;
    {
      pcl::Indices idx(1);
      std::vector<float> d2(1);
      for (std::size_t k = 0; k < global.centroids.size(); ++k) {
        const Eigen::Vector3d& c = global.centroids[k];
        tree.nearestKSearch(pcl::PointXYZ(static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z())),
                            1, idx, d2);
        const std::size_t mine = global.nearest_per_voxel[k], theirs = static_cast<std::size_t>(idx[0]);
        same_point += target[mine] == target[theirs] ? 1 : 0;
        same_distance += (target[theirs] - c).norm() <= (target[mine] - c).norm() * (1.0 + 1e-6) + 1e-9 ? 1 : 0;
      }
    }
    using Xyz = std::array<double, 3>;
    auto xyz = [&](std::size_t i) { return Xyz{target[i].x(), target[i].y(), target[i].z()}; };
    std::vector<Xyz> a, b;
    for (int i : pcl_idx) a.push_back(xyz(static_cast<std::size_t>(i)));
    for (std::size_t i : global.indices) b.push_back(xyz(i));
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
    std::sort(b.begin(), b.end());
    b.erase(std::unique(b.begin(), b.end()), b.end());
    std::vector<Xyz> common;
    std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(common));
    row("ours, within_voxel", s_within);
    row("ours, global (exact nearest in the cloud)", s_global);
    row("PCL VoxelGrid + KdTreeFLANN nearest (incl. tree build)", s_pcl_all);
    std::printf("  %zu voxels, PCL %zu. PCL's kd-tree at our centroids: nearest distance equal to ours in %zu of %zu"
                " voxels (the same point in %zu, the rest exact ties)\n",
                within.num_voxels, pcl_idx.size(), same_distance, global.centroids.size(), same_point);
    std::printf("  PCL's whole pipeline: %zu distinct points, ours %zu, in both %zu\n", a.size(), b.size(), common.size());
    std::printf("  ratio PCL / ours: within_voxel x%.2f, global x%.2f\n", s_pcl_all.median / s_within.median,
                s_pcl_all.median / s_global.median);
  }

  // ---- NDT ----------------------------------------------------------------------------------------------------
  cf::VoxelNearestParams vp;
  vp.leaf_size_m = 0.25;
  const auto t_ds = cf::voxel_nearest_downsample(target, vp).points;
  const auto s_ds = cf::voxel_nearest_downsample(source, vp).points;
  Eigen::Isometry3d T_ref = Eigen::Isometry3d::Identity();
  T_ref.linear() = Eigen::Quaterniond(Eigen::Matrix3d(M.topLeftCorner<3, 3>())).normalized().toRotationMatrix();
  T_ref.translation() = M.topRightCorner<3, 1>();
  cf::Pose6 d;
  d << 0.2, -0.15, 0.1, M_PI / 180, -M_PI / 180, 2 * M_PI / 180;
  const Eigen::Isometry3d guess = T_ref * cf::to_isometry(d);
  cf::RegistrationParams rp;
  rp.resolution_m = 2.0;
  rp.score = "magnusson";
  rp.max_iterations = 100;
  rp.translation_tolerance_m = 1e-4;
  rp.rotation_tolerance_rad = 1e-5;
  std::printf("\nNDT, %zu source / %zu target points (voxel-nearest 0.25 m), 2 m voxels, magnusson:\n", s_ds.size(),
              t_ds.size());
  cf::RegistrationResult ours, ours_grid_reused, pcl;
  const Stat s_ours = time_it(rounds, [&] { ours = cf::register_points(t_ds, s_ds, guess, rp); });
  const cf::NdtTarget grid(t_ds, rp);
  const Stat s_ours_lm = time_it(rounds, [&] { ours_grid_reused = cf::align_ndt_lm(grid, s_ds, guess, rp); });
  rp.method = "pcl_ndt";
  const Stat s_pcl = time_it(rounds, [&] { pcl = cf::register_points(t_ds, s_ds, guess, rp); });
  auto err = [&](const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
    const Eigen::Isometry3d D = A.inverse() * B;
    return std::make_pair(D.translation().norm() * 1e3, Eigen::AngleAxisd(D.linear()).angle() * 180.0 / M_PI);
  };
  row("ours, ndt_lm (grid build + LM)", s_ours);
  row("ours, ndt_lm (LM only, previous frame's grid reused)", s_ours_lm);
  row("PCL NormalDistributionsTransform (Newton + More-Thuente)", s_pcl);
  const auto eo = err(T_ref, ours.T_target_source), ep = err(T_ref, pcl.T_target_source),
             eop = err(ours.T_target_source, pcl.T_target_source);
  std::printf("  ours: %s, %d iterations, %.1f mm %.3f deg from the reference\n", cf::to_string(ours.status),
              ours.iterations, eo.first, eo.second);
  std::printf("  PCL:  %s, %d iterations, %.1f mm %.3f deg from the reference; ours vs PCL %.1f mm %.3f deg\n",
              cf::to_string(pcl.status), pcl.iterations, ep.first, ep.second, eop.first, eop.second);
  std::printf("  ratio PCL / ours: x%.2f (grid reused: x%.2f)\n", s_pcl.median / s_ours.median,
              s_pcl.median / s_ours_lm.median);
  return 0;
}
