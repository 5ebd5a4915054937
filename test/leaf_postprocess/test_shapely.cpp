// The expansion and the closing outline against an independent implementation: Shapely (GEOS) buffer with
// round joins, run by /usr/bin/python3 on the same polygons (shapely_buffer.py), for both offset methods.
// Cases: seeded random star-shaped (concave) polygons, thin ribbons and pairs of fragments.
// Tolerance: each method's outline lies within its arc tolerance (circles: + the scallop sagitta) inside
// the true offset, Shapely's within 5e-6 r; so |area - shapely| <= outline length x (those + the grid).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cornfusion/leaf_postprocess/leaf_merge.hpp"
#include "cornfusion/leaf_postprocess/region.hpp"
#include "fixtures.hpp"

namespace cornfusion::leaf_postprocess {
namespace {

namespace fs = std::filesystem;
const fs::path kScript = fs::path(CORNFUSION_SOURCE_DIR) / "test/leaf_postprocess/shapely_buffer.py";

struct Case {
  std::string name;
  double radius_px;
  std::vector<Contour> polygons;
};

struct Reference {
  double buffer = -1.0, closing = -1.0;
  int parts = 0;
};

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::map<std::string, Reference> run_shapely(const std::vector<Case>& cases) {
  std::string pattern = (fs::temp_directory_path() / "cornfusion_leaf_postprocess_XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  const fs::path dir = pattern, in = dir / "cases.txt", out = dir / "shapely.txt", err = dir / "stderr.txt";
  {
    std::ofstream f(in);
    f << std::setprecision(17);
    for (const Case& c : cases) {
      f << "case " << c.name << ' ' << c.radius_px << ' ' << c.polygons.size() << '\n';
      for (const Contour& p : c.polygons) {
        f << p.size() << '\n';
        for (const cv::Point2f& q : p) f << static_cast<double>(q.x) << ' ' << static_cast<double>(q.y) << '\n';
      }
    }
  }
  const std::string command =
      "/usr/bin/python3 '" + kScript.string() + "' '" + in.string() + "' '" + out.string() + "' 2> '" + err.string() + "'";
  const int status = std::system(command.c_str());
  std::map<std::string, Reference> refs;
  if (status != 0) {
    ADD_FAILURE() << "the Shapely reference did not run (status " << status << "): " << command << "\n"
                  << read_text(err) << "(needs /usr/bin/python3 with the Debian package python3-shapely)";
    return refs;
  }
  std::ifstream f(out);
  std::string word, name;
  while (f >> word) {
    if (word == "case") {
      f >> name;
    } else if (word == "buffer") {
      f >> refs[name].buffer;
    } else if (word == "closing") {
      f >> refs[name].closing;
    } else if (word == "parts") {
      f >> refs[name].parts;
    }
  }
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
  return refs;
}

/// A seeded star-shaped polygon: `n` vertices at radii in [0.4, 1] x `size` about (cx, cy).
Contour star(std::mt19937& rng, double cx, double cy, double size, int n) {
  std::uniform_real_distribution<double> u(0.4, 1.0);
  Contour c;
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * test::kPi * k / n, r = size * u(rng);
    c.emplace_back(static_cast<float>(cx + r * std::cos(a)), static_cast<float>(cy + r * std::sin(a)));
  }
  return c;
}

std::vector<Case> cases() {
  std::mt19937 rng(5);
  std::vector<Case> out;
  for (int k = 0; k < 6; ++k) {
    const double r = 2.0 + 3.0 * k;
    out.push_back({"star" + std::to_string(k), r, {star(rng, 200, 200, 40, 12 + 5 * k)}});
  }
  out.push_back({"ribbon", 6.0, {test::rotated(test::rect(100, 100, 120, 3), 23, 160, 100)}});
  for (int k = 0; k < 8; ++k) {  // fragment pairs, some near enough to merge at radius 8
    const Contour a = star(rng, 200, 200, 30, 16);
    Contour b = star(rng, 250 + 2.0 * k, 205, 30, 16);
    out.push_back({"pair" + std::to_string(k), 8.0, {a, b}});
  }
  return out;
}

/// Outline length bound: every polygon's perimeter + 2 pi r (a union is not longer).
double outline(const Case& c) {
  double l = 0.0;
  for (const Contour& p : c.polygons) l += test::perimeter(p) + 2.0 * test::kPi * c.radius_px;
  return l;
}

class LeafShapely : public ::testing::TestWithParam<OffsetMethod> {};

TEST_P(LeafShapely, ExpandedAreaAgreesWithShapelyBufferWithinTheArcTolerance) {
  const std::vector<Case> cs = cases();
  const auto refs = run_shapely(cs);
  if (refs.empty()) return;
  for (const Case& c : cs) {
    SCOPED_TRACE(c.name);
    ASSERT_EQ(refs.count(c.name), 1u);
    LeafMergeParams p;
    p.method = to_string(GetParam());
    p.point_spacing_px = 0.25;
    p.arc_tolerance_px = 0.02;
    const ExpansionOptions o = expansion_options(p, c.radius_px);
    std::vector<Region> parts;
    for (const Contour& poly : c.polygons) parts.push_back(expand({poly}, o));
    const double ours = area_px2(unite(parts));
    const double r = c.radius_px;
    const double scallop = GetParam() == OffsetMethod::kCircles ? r - std::sqrt(r * r - 0.25 * 0.25 / 4.0) : 0.0;
    const double tol = outline(c) * (p.arc_tolerance_px + scallop + 5e-6 * r + 2.0 / 1024.0);
    EXPECT_NEAR(ours, refs.at(c.name).buffer, tol) << "tolerance " << tol;
    EXPECT_LE(ours, refs.at(c.name).buffer + outline(c) * (5e-6 * r + 2.0 / 1024.0));  // never beyond the offset
  }
}

// The merge decision of the fragment pairs against whether Shapely's buffers overlap, and the merged
// outline (closing) against Shapely's union ∪ buffer(r).buffer(-r).
TEST_P(LeafShapely, ClosingOutlineAgreesWithShapely) {
  const std::vector<Case> cs = cases();
  const auto refs = run_shapely(cs);
  if (refs.empty()) return;
  int merged = 0;
  for (const Case& c : cs) {
    if (c.polygons.size() != 2) continue;
    SCOPED_TRACE(c.name);
    LeafMergeParams p;
    p.method = to_string(GetParam());
    p.keep_touching_apart = false;  // the paper's rule: Shapely's buffers decide alone
    p.point_spacing_px = 0.25;
    p.arc_tolerance_px = 0.02;
    p.radius_px = c.radius_px;
    const InstanceSet s = test::set_of({test::instance(1, {c.polygons[0]}), test::instance(2, {c.polygons[1]})});
    const LeafMergeResult m = merge_leaves(s, p);
    ASSERT_EQ(m.instances.instances.size(), refs.at(c.name).parts == 1 ? 1u : 2u) << "merge decision";
    if (refs.at(c.name).parts != 1) continue;
    ++merged;
    const double ours = area_px2(region_of(m.instances.instances[0].contours));
    const double r = c.radius_px;
    const double scallop = GetParam() == OffsetMethod::kCircles ? r - std::sqrt(r * r - 0.25 * 0.25 / 4.0) : 0.0;
    // Expansion and erosion each within the tolerances.
    const double tol = 2.0 * outline(c) * (p.arc_tolerance_px + scallop + 5e-6 * r + 2.0 / 1024.0);
    EXPECT_NEAR(ours, refs.at(c.name).closing, tol) << "tolerance " << tol;
  }
  EXPECT_GE(merged, 2) << "too few merging pairs to compare closings";
}

INSTANTIATE_TEST_SUITE_P(Methods, LeafShapely, ::testing::Values(OffsetMethod::kCircles, OffsetMethod::kExactOffset),
                         [](const ::testing::TestParamInfo<OffsetMethod>& i) { return std::string(to_string(i.param)); });

}  // namespace
}  // namespace cornfusion::leaf_postprocess
