// Stalk clustering (components/stalks): FILL-DBSCAN per frame, and our DBSCAN against scikit-learn's.
//   1. FILL-DBSCAN of one frame's stalk points: 8 stalks x 2000 points (depth-camera density, each
//      split by a leaf band, one mask each), the paper's parameters; baseline in the same run: plain
//      3D DBSCAN of the same points (what FILL-DBSCAN adds: the per-mask 3D pass, the projection and
//      the 2D pass).
//   2. DBSCAN, ours vs scikit-learn 1.2 (sklearn.cluster.DBSCAN, algorithm="kd_tree", one thread),
//      3D stalk surfaces of 10k and 100k points, eps 0.01 m, min_points 20. scikit-learn is timed
//      inside python with time.perf_counter around fit() (interpreter start and file reading
//      excluded; test/stalks/sklearn_dbscan.py --time), best of `repeats`; ours likewise, best of
//      `repeats`. Both must find the same number of clusters.
// Wall time (steady_clock), one thread. Usage: bench_stalks [repeats (default 5)]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cornfusion/stalks/dbscan.hpp"
#include "cornfusion/stalks/fill_dbscan.hpp"
#include "synthetic_stalks.hpp"

#include "bench_machine.hpp"

namespace st = cornfusion::stalks;
namespace sy = cornfusion::stalks::testing;
namespace fs = std::filesystem;

namespace {

using cornfusion::bench::cpu_model;
using cornfusion::bench::load_average;




template <typename F>
double best_ms(int repeats, F&& f) {
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  return best;
}

/// `stalks` stalks of `per_stalk` points each, 0.3 m apart in two rows, each hidden in one band.
void make_frame(int stalks, std::size_t per_stalk, unsigned seed, std::vector<Eigen::Vector3d>& points,
                std::vector<std::uint32_t>& masks) {
  std::mt19937 rng(seed);
  for (int k = 0; k < stalks; ++k) {
    sy::StalkSpec s;
    s.base_m = Eigen::Vector2d(0.8 + 0.3 * (k / 2), k % 2 == 0 ? 0.3 : -0.3);
    s.tilt_rad = 0.02 * (k % 5);
    s.tilt_azimuth_rad = 0.7 * k;
    s.hidden_z_m = {{0.15 + 0.01 * (k % 7), 0.21 + 0.01 * (k % 7)}};
    const Eigen::Vector3d viewer(s.base_m.x() - 0.6, 0.0, 0.4);
    for (const auto& p : sy::sample_stalk(s, viewer, per_stalk, 0.001, rng)) {
      points.push_back(p);
      masks.push_back(static_cast<std::uint32_t>(k));
    }
  }
}

/// scikit-learn's seconds per DBSCAN call on `points` (and its cluster count), or -1 on failure.
std::pair<double, int> sklearn_seconds(const std::vector<Eigen::Vector3d>& points, double eps, int min_points, int repeats) {
  const fs::path file = fs::temp_directory_path() / ("bench_stalks_" + std::to_string(points.size()) + ".txt");
  {
    std::ofstream out(file);
    out << std::setprecision(17);
    for (const auto& p : points) out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  }
  std::ostringstream cmd;
  cmd << "/usr/bin/python3 '" << BENCH_SKLEARN_SCRIPT << "' --time '" << file.string() << "' 3 " << std::setprecision(17)
      << eps << ' ' << min_points << ' ' << repeats;
  FILE* pipe = popen(cmd.str().c_str(), "r");
  double seconds = -1.0;
  int clusters = -1;
  if (pipe != nullptr) {
    char key[64];
    double value = 0.0;
    while (std::fscanf(pipe, "%63s %lf", key, &value) == 2) {
      if (std::string(key) == "seconds_per_call") seconds = value;
      if (std::string(key) == "clusters") clusters = static_cast<int>(value);
    }
    if (pclose(pipe) != 0) seconds = -1.0;
  }
  std::error_code ec;
  fs::remove(file, ec);
  return {seconds, clusters};
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  std::printf("machine: %s, load average %s\n", cpu_model().c_str(), load_average().c_str());
  std::printf("repeats: %d (best of), wall time, one thread\n\n", repeats);

  {
    std::vector<Eigen::Vector3d> points;
    std::vector<std::uint32_t> masks;
    make_frame(8, 2000, 1, points, masks);
    const st::FillDbscanParams params;
    std::size_t stalks = 0, clusters = 0;
    const double plain = best_ms(repeats, [&] { clusters = static_cast<std::size_t>(st::dbscan(points, params.segment()).num_clusters); });
    const double fill = best_ms(repeats, [&] { stalks = st::fill_dbscan(points, masks, Eigen::Vector3d::UnitZ(), params).stalks.size(); });
    std::printf("FILL-DBSCAN per frame, 8 stalks x 2000 points (eps 0.01 m, min_points 20):\n");
    std::printf("  %-40s %9.3f ms  (%zu clusters)\n", "3D DBSCAN of all points (baseline)", plain, clusters);
    std::printf("  %-40s %9.3f ms  (%zu stalks)   x%.2f of the baseline\n\n", "fill_dbscan()", fill, stalks, fill / plain);
  }

  std::printf("DBSCAN, ours vs scikit-learn (kd_tree), 3D stalk surfaces, eps 0.01 m, min_points 20:\n");
  for (int stalks : {5, 50}) {
    std::vector<Eigen::Vector3d> points;
    std::vector<std::uint32_t> masks;
    make_frame(stalks, 2000, 2, points, masks);
    const st::DbscanParams params{0.01, 20};
    int ours_clusters = 0;
    const double ours = best_ms(repeats, [&] { ours_clusters = st::dbscan(points, params).num_clusters; });
    const auto [sk_s, sk_clusters] = sklearn_seconds(points, params.eps_m, params.min_points, repeats);
    if (sk_s < 0.0) {
      std::printf("  %7zu points: ours %9.3f ms; scikit-learn did not run (needs /usr/bin/python3 with python3-sklearn)\n",
                  points.size(), ours);
      continue;
    }
    std::printf("  %7zu points: ours %9.3f ms (%d clusters), scikit-learn %9.3f ms (%d clusters): sklearn / ours = x%.1f\n",
                points.size(), ours, ours_clusters, sk_s * 1e3, sk_clusters, sk_s * 1e3 / ours);
  }
  return 0;
}
