// The alpha shape against an independent implementation: Shapely (GEOS's Delaunay triangulation,
// the triangles with circumradius <= alpha, their unary union), run by /usr/bin/python3 on the same
// points (shapely_alpha_shape.py). Compared per case: area (relative 1e-9), number of polygons and
// holes, kept triangles, and the set of boundary vertices (exact coordinates). For alpha = inf the
// reference is Shapely's convex hull (see the script for why): area, and the boundary vertices that
// are not exactly collinear with their ring neighbours (the hull omits those). Cases: seeded random
// sets, degenerate grids, and the real maize plant scan (../shared/data/maize_plant_polycam/,
// skipped with a message when absent) ranged as an object, i.e. projected on its hull plane.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cornfusion/ranging/alpha_shape.hpp"
#include "cornfusion/ranging/object_range.hpp"
#include "cornfusion/ranging/predicates.hpp"

namespace cr = cornfusion::ranging;
namespace fs = std::filesystem;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const fs::path kScript = fs::path(CORNFUSION_SOURCE_DIR) / "test/ranging/shapely_alpha_shape.py";
const fs::path kMaizeDir = fs::path(CORNFUSION_SOURCE_DIR) / "../shared/data/maize_plant_polycam";

struct Case {
  std::string name;
  double alpha_m;
  std::vector<Vector2d> points;
};

struct Reference {
  double area = 0.0;
  long triangles = 0;  ///< -1: convex hull, not counted
  std::size_t polygons = 0, holes = 0;
  std::set<std::pair<double, double>> vertices;
};

/// A fresh directory under the system temp dir, removed when the test passes.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "cornfusion_ranging_XXXXXX").string();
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

/// Runs the Shapely script on `cases`; fails the test (with the script's stderr) if it cannot.
std::map<std::string, Reference> run_shapely(const std::vector<Case>& cases, const TempDir& dir) {
  const fs::path in = dir.path() / "cases.txt", out = dir.path() / "shapely.txt", err = dir.path() / "stderr.txt";
  {
    std::ofstream f(in);
    f << std::setprecision(17);
    for (const Case& c : cases) {
      f << "case " << c.name << ' ' << (std::isinf(c.alpha_m) ? std::string("inf") : std::to_string(c.alpha_m)) << '\n';
      f << c.points.size() << '\n';
      for (const Vector2d& p : c.points) f << p.x() << ' ' << p.y() << '\n';
    }
  }
  const std::string command =
      "/usr/bin/python3 '" + kScript.string() + "' '" + in.string() + "' '" + out.string() + "' 2> '" + err.string() + "'";
  const int status = std::system(command.c_str());
  std::map<std::string, Reference> refs;
  if (status != 0) {
    ADD_FAILURE() << "the Shapely reference did not run (status " << status << "): " << command << "\n"
                  << read_text(err)
                  << "(needs /usr/bin/python3 with the Debian packages python3-shapely and python3-numpy)";
    return refs;
  }
  std::ifstream f(out);
  std::string word, name;
  while (f >> word) {
    if (word == "case") {
      f >> name;
      refs[name] = {};
    } else if (word == "area") {
      f >> refs[name].area;
    } else if (word == "triangles") {
      f >> refs[name].triangles;
    } else if (word == "polygons") {
      f >> refs[name].polygons;
    } else if (word == "holes") {
      f >> refs[name].holes;
    } else if (word == "v") {
      std::string x, y;  // repr() text: strtod reads it back exactly
      f >> x >> y;
      refs[name].vertices.emplace(std::strtod(x.c_str(), nullptr), std::strtod(y.c_str(), nullptr));
    }
  }
  return refs;
}

/// The smallest relative distance of alpha to any Delaunay triangle's circumradius: the comparison
/// is well-posed only if no triangle is within rounding of the threshold.
double alpha_margin(const Case& c) {
  if (std::isinf(c.alpha_m)) return kInf;
  const cr::DelaunayTriangulation dt = cr::delaunay_2d(c.points);
  double margin = kInf;
  for (const auto& t : dt.triangles) {
    const double r = cr::circumradius_m(c.points[t[0]], c.points[t[1]], c.points[t[2]]);
    margin = std::min(margin, std::fabs(r - c.alpha_m) / c.alpha_m);
  }
  return margin;
}

void compare(const std::vector<Case>& cases) {
  TempDir dir;
  const std::map<std::string, Reference> refs = run_shapely(cases, dir);
  if (refs.empty()) return;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name + " (" + std::to_string(c.points.size()) + " points, alpha " + std::to_string(c.alpha_m) +
                 " m; files in " + dir.path().string() + ")");
    ASSERT_EQ(refs.count(c.name), 1u) << "no Shapely result";
    const Reference& ref = refs.at(c.name);
    ASSERT_GT(alpha_margin(c), 1e-9) << "alpha is within rounding of a circumradius: choose another";
    const cr::AlphaShape shape = cr::alpha_shape_2d(c.points, {c.alpha_m});
    EXPECT_NEAR(shape.area_m2, ref.area, 1e-9 * std::max(ref.area, 1e-300));
    if (ref.triangles >= 0) {
      EXPECT_EQ(static_cast<long>(shape.triangles.size()), ref.triangles);
    }
    EXPECT_EQ(shape.polygons.size(), ref.polygons);
    std::size_t holes = 0;
    for (const auto& polygon : shape.polygons) holes += polygon.holes.size();
    EXPECT_EQ(holes, ref.holes);
    std::set<std::pair<double, double>> ours;
    if (ref.triangles >= 0) {
      for (const std::size_t v : cr::boundary_vertices(shape)) ours.emplace(c.points[v].x(), c.points[v].y());
    } else {
      ASSERT_EQ(shape.polygons.size(), 1u);
      const std::vector<std::size_t>& ring = shape.polygons[0].outer;
      for (std::size_t i = 0; i < ring.size(); ++i) {
        const Vector2d& prev = c.points[ring[(i + ring.size() - 1) % ring.size()]];
        const Vector2d& cur = c.points[ring[i]];
        const Vector2d& next = c.points[ring[(i + 1) % ring.size()]];
        if (cr::orient2d_sign(prev, cur, next) != 0) ours.emplace(cur.x(), cur.y());
      }
    }
    std::size_t only_ours = 0, only_theirs = 0;
    for (const auto& v : ours) only_ours += ref.vertices.count(v) == 0;
    for (const auto& v : ref.vertices) only_theirs += ours.count(v) == 0;
    EXPECT_EQ(only_ours, 0u) << "boundary vertices Shapely does not have (of " << ours.size() << ")";
    EXPECT_EQ(only_theirs, 0u) << "Shapely boundary vertices we do not have (of " << ref.vertices.size() << ")";
  }
}

std::vector<Vector2d> uniform_disc(std::size_t n, double radius, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-radius, radius);
  std::vector<Vector2d> p;
  while (p.size() < n) {
    const Vector2d q(u(rng), u(rng));
    if (q.squaredNorm() < radius * radius) p.push_back(q);
  }
  return p;
}

TEST(RangingShapely, SeededRandomSetsAgree) {
  std::vector<Case> cases;
  for (const double alpha : {0.02, 0.05, kInf}) {
    cases.push_back({"disc_alpha" + std::to_string(cases.size()), alpha, uniform_disc(600, 0.25, 1)});
  }
  {  // clusters: Gaussian blobs of different sizes (holes and several components)
    std::mt19937_64 rng(2);
    std::normal_distribution<double> g(0.0, 1.0);
    std::vector<Vector2d> p;
    const std::array<std::array<double, 3>, 4> blobs = {{{0.0, 0.0, 0.03}, {0.12, 0.02, 0.02}, {0.05, 0.15, 0.04}, {-0.2, 0.1, 0.01}}};
    for (const auto& b : blobs)
      for (int k = 0; k < 300; ++k) p.emplace_back(b[0] + b[2] * g(rng), b[1] + b[2] * g(rng));
    for (const double alpha : {0.01, 0.03, 0.1}) cases.push_back({"blobs_" + std::to_string(cases.size()), alpha, p});
  }
  {  // annulus
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<Vector2d> p;
    while (p.size() < 2000) {
      const Vector2d q(u(rng), u(rng));
      if (q.norm() < 1.0 && q.norm() > 0.6) p.push_back(q);
    }
    cases.push_back({"annulus", 0.1, p});
  }
  compare(cases);
}

// Cocircular grid cells (ties in the triangulation), a hole touching the shell, two squares meeting
// at a corner: where the two implementations must agree on the topology too.
TEST(RangingShapely, DegenerateGridsAgree) {
  std::vector<Case> cases;
  std::vector<Vector2d> frame, touching, bowtie;
  const double k = std::sqrt(3.0) / 2.0;  // two triangular-lattice triangles meeting at (4, 0)
  for (int j = 0; j <= 4; ++j)
    for (int i = 0; i + j <= 4; ++i) {
      bowtie.emplace_back(i + 0.5 * j, k * j);
      bowtie.emplace_back(8.0 - (i + 0.5 * j), -(k * j));
    }
  for (int j = 0; j < 11; ++j)
    for (int i = 0; i < 11; ++i) {
      if (!(i > 3 && i < 7 && j > 3 && j < 7)) frame.emplace_back(0.013 * i, 0.013 * j + 5.0);
      if (std::abs(i - 4) + std::abs(j - 2) >= 2 && i < 9 && j < 9) touching.emplace_back(i, j);
    }
  cases.push_back({"frame", 0.013 * 0.8, frame});
  cases.push_back({"frame_hull", kInf, frame});
  cases.push_back({"touching_hole", 0.8, touching});
  cases.push_back({"bowtie", 0.8, bowtie});
  compare(cases);
}

/// Reads "x y z label" lines; only `label` (0: all).
std::vector<Vector3d> read_maize(const fs::path& file, int label) {
  std::ifstream in(file);
  std::vector<Vector3d> p;
  double x = 0, y = 0, z = 0, l = 0;
  while (in >> x >> y >> z >> l)
    if (label == 0 || static_cast<int>(l) == label) p.emplace_back(x, y, z);
  return p;
}

// The real scan, placed like the paper's measurement point 2 (0.5 m ahead, 0.3 m to the left) and
// ranged: the projected points of the whole plant and of one leaf.
TEST(RangingShapely, MaizePlantScanProjectedOnItsHullPlaneAgrees) {
  const fs::path file = kMaizeDir / "28.2.23_10_edited_no_rgb_labeled.txt";
  if (!fs::exists(file)) GTEST_SKIP() << "maize plant scan not found at " << file << ": skipped";
  std::vector<Case> cases;
  for (const auto& [label, name] : {std::pair{0, "plant"}, std::pair{4, "leaf4"}}) {
    std::vector<Vector3d> p = read_maize(file, label);
    ASSERT_GT(p.size(), 1000u) << name;
    Vector3d mean = Vector3d::Zero();
    for (const auto& q : p) mean += q / static_cast<double>(p.size());
    for (auto& q : p) q += Vector3d(0.5 - mean.x(), 0.3 - mean.y(), 0.0);
    cr::RangingOptions o;
    o.alpha_radius_m = kInf;
    const cr::ObjectRange r = cr::range_object(p, o);
    // (Shapely's union of ~60000 triangles takes ~10 s of CPU: one finite alpha for the whole plant.)
    const std::vector<double> alphas = label == 0 ? std::vector<double>{0.004, kInf} : std::vector<double>{0.004, 0.01, kInf};
    for (const double alpha : alphas)
      cases.push_back({std::string(name) + "_" + std::to_string(cases.size()), alpha, r.points_plane_m});
  }
  compare(cases);
}

}  // namespace
