// Our DBSCAN against an independent implementation: scikit-learn's sklearn.cluster.DBSCAN
// (algorithm="kd_tree"), run by /usr/bin/python3 on the same points (sklearn_dbscan.py). Compared per
// case: the core set (core_sample_indices_), the noise set, and the labels — exactly, not only up to
// renumbering, because our numbering and border tie rule are scikit-learn's (dbscan.hpp); an
// up-to-relabelling check runs first so a numbering difference would be reported as such. Cases:
// seeded random sets in 2D and 3D at several densities, exact ties at eps (coordinates on a binary
// grid, so every squared distance is exact), near-ties in the paper's units (a 0.01 m decimal grid with
// eps 0.01: rounding decides, both sides must round alike), duplicates, border points shared by two
// clusters, and stalk-like surfaces.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iomanip>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cornfusion/stalks/dbscan.hpp"
#include "synthetic_stalks.hpp"

namespace st = cornfusion::stalks;
namespace fs = std::filesystem;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

const fs::path kScript = fs::path(CORNFUSION_SOURCE_DIR) / "test/stalks/sklearn_dbscan.py";

struct Case {
  std::string name;
  int dim = 3;
  double eps = 0.01;
  int min_points = 20;
  std::vector<Vector3d> points;  ///< z unused when dim == 2
};

struct Reference {
  std::vector<int> labels;
  std::vector<int> core;
};

class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "cornfusion_stalks_XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    if (!::testing::Test::HasFailure()) {
      std::error_code ec;
      fs::remove_all(path_, ec);
    }
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::map<std::string, Reference> run_sklearn(const std::vector<Case>& cases, const TempDir& dir) {
  const fs::path in = dir.path() / "cases.txt", out = dir.path() / "sklearn.txt", err = dir.path() / "stderr.txt";
  {
    std::ofstream f(in);
    f << std::setprecision(17);
    for (const Case& c : cases) {
      f << "case " << c.name << ' ' << c.dim << ' ' << c.eps << ' ' << c.min_points << '\n' << c.points.size() << '\n';
      for (const Vector3d& p : c.points) {
        f << p.x() << ' ' << p.y();
        if (c.dim == 3) f << ' ' << p.z();
        f << '\n';
      }
    }
  }
  const std::string command =
      "/usr/bin/python3 '" + kScript.string() + "' '" + in.string() + "' '" + out.string() + "' 2> '" + err.string() + "'";
  const int status = std::system(command.c_str());
  std::map<std::string, Reference> refs;
  if (status != 0) {
    ADD_FAILURE() << "the scikit-learn reference did not run (status " << status << "): " << command << "\n"
                  << read_text(err) << "(needs /usr/bin/python3 with the Debian packages python3-sklearn and python3-numpy)";
    return refs;
  }
  std::ifstream f(out);
  std::string line, name;
  while (std::getline(f, line)) {
    std::istringstream s(line);
    std::string key;
    s >> key;
    int v = 0;
    if (key == "case") {
      s >> name;
      refs[name] = {};
    } else if (key == "labels") {
      while (s >> v) refs[name].labels.push_back(v);
    } else if (key == "core") {
      while (s >> v) refs[name].core.push_back(v);
    }
  }
  return refs;
}

st::DbscanResult ours(const Case& c) {
  const st::DbscanParams params{c.eps, c.min_points};
  if (c.dim == 3) return st::dbscan(c.points, params);
  std::vector<Vector2d> p2;
  for (const Vector3d& p : c.points) p2.emplace_back(p.x(), p.y());
  return st::dbscan(p2, params);
}

std::vector<Case> all_cases() {
  std::vector<Case> cases;
  // Seeded random sets: Gaussian blobs of different spreads plus uniform clutter.
  for (int dim : {2, 3}) {
    for (unsigned seed : {1u, 2u, 3u}) {
      std::mt19937 rng(seed * 10 + static_cast<unsigned>(dim));
      Case c{"blobs_" + std::to_string(dim) + "d_seed" + std::to_string(seed), dim, 0.02, 4 + static_cast<int>(seed) * 3, {}};
      std::uniform_real_distribution<double> u(0.0, 1.0);
      for (int b = 0; b < 8; ++b) {
        const Vector3d centre(u(rng), u(rng), dim == 3 ? u(rng) : 0.0);
        std::normal_distribution<double> g(0.0, 0.01 + 0.01 * (b % 3));
        for (int k = 0; k < 250; ++k) c.points.push_back(centre + Vector3d(g(rng), g(rng), dim == 3 ? g(rng) : 0.0));
      }
      for (int k = 0; k < 400; ++k) c.points.emplace_back(u(rng), u(rng), dim == 3 ? u(rng) : 0.0);
      cases.push_back(std::move(c));
    }
  }
  // Uniform density near the core threshold: many border points and border ties.
  for (unsigned seed : {4u, 5u}) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 0.3);
    Case c{"uniform_3d_seed" + std::to_string(seed), 3, 0.01, 30, {}};
    for (int k = 0; k < 20000; ++k) c.points.emplace_back(u(rng), u(rng), u(rng) / 10.0);
    cases.push_back(std::move(c));
  }
  // Exact ties: a 2D grid of spacing 1/64 with ~15 % of the nodes removed; eps = one spacing exactly,
  // so the 4 axis neighbours are exactly at eps. min_points 5: core iff all 4 are present.
  for (unsigned seed : {6u, 7u}) {
    std::mt19937 rng(seed);
    std::bernoulli_distribution keep(0.85);
    Case c{"grid_ties_2d_seed" + std::to_string(seed), 2, 1.0 / 64.0, 5, {}};
    for (int i = 0; i < 40; ++i) {
      for (int j = 0; j < 40; ++j) {
        if (keep(rng)) c.points.emplace_back(i / 64.0, j / 64.0, 0.0);
      }
    }
    cases.push_back(std::move(c));
  }
  {  // 3D exact grid ties, 6 axis neighbours + itself: min_points 7.
    std::mt19937 rng(8);
    std::bernoulli_distribution keep(0.8);
    Case c{"grid_ties_3d", 3, 0.25, 7, {}};
    for (int i = 0; i < 14; ++i)
      for (int j = 0; j < 14; ++j)
        for (int k = 0; k < 14; ++k)
          if (keep(rng)) c.points.emplace_back(i * 0.25, j * 0.25, k * 0.25);
    cases.push_back(std::move(c));
  }
  {  // Pythagorean ties: (3, 4) steps of length 5 exactly, eps 5.
    Case c{"pythagorean_ties", 2, 5.0, 3, {}};
    for (int k = 0; k < 30; ++k) c.points.emplace_back(3.0 * k, 4.0 * k, 0.0);
    for (int k = 0; k < 30; ++k) c.points.emplace_back(200.0 + 4.0 * k, 3.0 * (k % 2), 0.0);
    cases.push_back(std::move(c));
  }
  // Near-ties in the paper's units: decimal grid i * 0.01 (not exact in binary), eps 0.01.
  for (int min_points : {3, 5}) {
    std::mt19937 rng(9 + static_cast<unsigned>(min_points));
    std::bernoulli_distribution keep(0.8);
    Case c{"decimal_grid_mp" + std::to_string(min_points), 2, 0.01, min_points, {}};
    for (int i = 0; i < 50; ++i)
      for (int j = 0; j < 50; ++j)
        if (keep(rng)) c.points.emplace_back(i * 0.01, j * 0.01, 0.0);
    cases.push_back(std::move(c));
  }
  {  // Duplicates: points repeated 1-3 times; min_points 4 needs a neighbour or a third copy.
    std::mt19937 rng(12);
    std::uniform_real_distribution<double> u(0.0, 0.1);
    Case c{"duplicates", 3, 0.01, 4, {}};
    for (int k = 0; k < 600; ++k) {
      const Vector3d p(u(rng), u(rng), u(rng));
      for (int r = 0; r <= k % 3; ++r) c.points.push_back(p);
    }
    cases.push_back(std::move(c));
  }
  {  // Border points shared by two clusters (dbscan.hpp's tie rule), groups in shuffled order.
    Case c{"shared_borders", 2, 0.1, 4, {}};
    for (int pair = 0; pair < 20; ++pair) {
      const double y = pair * 1.0;
      for (int k = 0; k < 5; ++k) {
        c.points.emplace_back(0.1 + 0.01 * k, y, 0.0);
        c.points.emplace_back(-0.1 - 0.01 * k, y, 0.0);
      }
    }
    for (int pair = 0; pair < 20; ++pair) c.points.emplace_back(0.0, pair * 1.0, 0.0);
    std::mt19937 rng(13);
    std::shuffle(c.points.begin(), c.points.end(), rng);
    cases.push_back(std::move(c));
  }
  {  // Stalk surfaces with the paper's parameters.
    std::mt19937 rng(14);
    Case c{"stalks_paper_params", 3, 0.01, 20, {}};
    for (int s = 0; s < 4; ++s) {
      cornfusion::stalks::testing::StalkSpec spec;
      spec.base_m = Vector2d(1.0 + 0.3 * s, 0.3);
      spec.tilt_rad = 0.05 * s;
      spec.hidden_z_m = {{0.2, 0.26}};
      const auto pts = cornfusion::stalks::testing::sample_stalk(spec, Vector3d(0, 0, 0.4), 2000, 0.002, rng);
      c.points.insert(c.points.end(), pts.begin(), pts.end());
    }
    cases.push_back(std::move(c));
  }
  return cases;
}

}  // namespace

TEST(DbscanSklearn, SameCoreNoiseAndLabelsAsScikitLearn) {
  const std::vector<Case> cases = all_cases();
  TempDir dir;
  const std::map<std::string, Reference> refs = run_sklearn(cases, dir);
  if (refs.empty()) return;
  std::size_t total_border = 0, total_noise = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name + " (" + std::to_string(c.points.size()) + " points, eps " + std::to_string(c.eps) +
                 ", min_points " + std::to_string(c.min_points) + "; files in " + dir.path().string() + ")");
    ASSERT_EQ(refs.count(c.name), 1u) << "no scikit-learn result";
    const Reference& ref = refs.at(c.name);
    const st::DbscanResult r = ours(c);
    ASSERT_EQ(ref.labels.size(), c.points.size());
    std::vector<int> core;
    for (std::size_t i = 0; i < c.points.size(); ++i) {
      if (r.kinds[i] == st::PointKind::kCore) core.push_back(static_cast<int>(i));
    }
    EXPECT_EQ(core, ref.core) << "core sets differ";
    // Up to relabelling: a consistent one-to-one map between the cluster ids.
    std::map<int, int> to_ref, from_ref;
    std::size_t mismatches = 0;
    for (std::size_t i = 0; i < c.points.size(); ++i) {
      const int a = r.labels[i], b = ref.labels[i];
      if ((a == st::DbscanResult::kNoise) != (b == -1)) {
        ++mismatches;
        continue;
      }
      if (a == st::DbscanResult::kNoise) continue;
      const bool fwd = to_ref.emplace(a, b).first->second == b;
      const bool back = from_ref.emplace(b, a).first->second == a;
      if (!fwd || !back) ++mismatches;
    }
    EXPECT_EQ(mismatches, 0u) << "partitions differ (noise or clusters, not only numbering)";
    EXPECT_EQ(r.labels, ref.labels) << "same partition but another numbering / border tie";
    int max_label = -1;
    for (int l : ref.labels) max_label = std::max(max_label, l);
    EXPECT_EQ(r.num_clusters, max_label + 1);
    std::cout << "  " << c.name << ": " << r.num_clusters << " clusters, " << r.num_core << " core, " << r.num_border
              << " border, " << r.num_noise << " noise\n";
    total_border += r.num_border;
    total_noise += r.num_noise;
  }
  // The cases must exercise every kind of point.
  EXPECT_GT(total_border, 100u);
  EXPECT_GT(total_noise, 100u);
}
