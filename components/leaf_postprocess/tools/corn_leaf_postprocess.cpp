// corn-leaf-postprocess (run as `corn leaf-postprocess ...`): the pictures of
// docs/algorithms/leaf_postprocess.md, drawn from the library's own results.
//   corn leaf-postprocess figures [--out DIR]
// writes DIR/expansion_construction.png (paper Fig. 3: equidistant points, their circles, the envelope
// against the exact offset) and DIR/expansion_merge.png (paper Fig. 4: fragments, expanded contours, the
// merged leaf with the closing and the inflated outline). DIR defaults to the current directory.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "cornfusion/leaf_postprocess/leaf_merge.hpp"
#include "cornfusion/leaf_postprocess/region.hpp"
#include "cornfusion/viz/overlay.hpp"
#include "cornfusion/viz/png.hpp"
#include "cornfusion/viz/tiles.hpp"

namespace fs = std::filesystem;
namespace lp = cornfusion::leaf_postprocess;
namespace viz = cornfusion::viz;
using lp::Contour;

namespace {

constexpr const char* kUsage =
    "usage: corn leaf-postprocess figures [--out DIR]\n"
    "  Writes DIR/expansion_construction.png and DIR/expansion_merge.png (DIR default: .).\n";
constexpr double kScale = 4.0;  // drawing pixels per image pixel
constexpr double kPi = 3.14159265358979323846;

const cv::Scalar kFragment(80, 200, 80), kOther(200, 160, 60), kCircle(150, 150, 150), kExact(60, 60, 230),
    kEnvelope(40, 200, 240), kMerged(60, 60, 230), kInflated(230, 120, 230);

Contour scaled(const Contour& c) {
  Contour out;
  for (const cv::Point2f& p : c) out.emplace_back(static_cast<float>(static_cast<double>(p.x) * kScale), static_cast<float>(static_cast<double>(p.y) * kScale));
  return out;
}

/// A leaf-like fragment: a lens 2 half_length long, half_width wide, turned by deg, 14 vertices.
Contour lens(double cx, double cy, double half_length, double half_width, double deg) {
  Contour c;
  const double a = deg * kPi / 180.0;
  for (int k = 0; k < 14; ++k) {
    const double t = 2.0 * kPi * k / 14.0;
    const double x = half_length * std::cos(t), y = half_width * std::sin(t) * std::fabs(std::sin(t));
    c.emplace_back(static_cast<float>(cx + std::cos(a) * x - std::sin(a) * y),
                   static_cast<float>(cy + std::sin(a) * x + std::cos(a) * y));
  }
  return c;
}

/// The part u in [u0, u1] (of [-1, 1] along its length) of a leaf blade w (1 - u^2) wide, centred at
/// (cx, cy), turned by deg: a fragment cut straight across, as where a curl hides part of a leaf.
Contour blade_part(double cx, double cy, double half_length, double half_width, double deg, double u0, double u1) {
  const double a = deg * kPi / 180.0;
  Contour c;
  const auto add = [&](double u, double side) {
    const double x = half_length * u, y = side * half_width * (1.0 - u * u);
    c.emplace_back(static_cast<float>(cx + std::cos(a) * x - std::sin(a) * y),
                   static_cast<float>(cy + std::sin(a) * x + std::cos(a) * y));
  };
  constexpr int kSteps = 6;
  for (int k = 0; k <= kSteps; ++k) add(u0 + (u1 - u0) * k / kSteps, 1.0);
  for (int k = kSteps; k >= 0; --k) add(u0 + (u1 - u0) * k / kSteps, -1.0);
  return c;
}

cv::Mat canvas(int w, int h) { return cv::Mat(static_cast<int>(h * kScale), static_cast<int>(w * kScale), CV_8UC3, cv::Scalar(25, 25, 25)); }

void outline(cv::Mat& img, const lp::Region& r, const cv::Scalar& color, int thickness = 2, double fill = 0.0) {
  for (const Contour& ring : r.rings) {
    viz::PolygonStyle s;
    s.thickness_px = thickness;
    s.fill_alpha = fill;
    viz::draw_polygon(img, scaled(ring), color, "", s);
  }
}

void legend(cv::Mat& img, const std::vector<std::pair<std::string, cv::Scalar>>& items) {
  int y = 6;
  for (const auto& [text, color] : items) {
    viz::TextStyle t;
    t.color_bgr = color;
    y += viz::draw_text(img, text, cv::Point(6, y), t).height + 2;
  }
}

cv::Mat construction() {
  const Contour leaf = lens(80, 50, 55, 16, -12);
  const double r = 9.0, s = 7.0;
  lp::ExpansionOptions o;
  o.radius_px = r;
  o.point_spacing_px = s;
  o.arc_tolerance_px = 0.05;
  // (a) equidistant points and their circles
  cv::Mat a = canvas(160, 100);
  viz::PolygonStyle fill;
  fill.fill_alpha = 0.35;
  viz::draw_polygon(a, scaled(leaf), kFragment, "", fill);
  for (std::size_t i = 0; i < leaf.size(); ++i) {
    const cv::Point2f p = leaf[i], q = leaf[(i + 1) % leaf.size()];
    const int n = std::max(1, static_cast<int>(std::ceil(cv::norm(q - p) / s)));
    for (int k = 0; k < n; ++k) {
      const cv::Point2f c = p + (q - p) * (static_cast<float>(k) / static_cast<float>(n));
      const cv::Point at(static_cast<int>(std::lround(static_cast<double>(c.x) * kScale * 16)), static_cast<int>(std::lround(static_cast<double>(c.y) * kScale * 16)));
      cv::circle(a, at, static_cast<int>(std::lround(r * kScale * 16)), kCircle, 1, cv::LINE_AA, 4);
      cv::circle(a, at, 3 * 16, kEnvelope, cv::FILLED, cv::LINE_AA, 4);
    }
  }
  legend(a, {{"fragment polygon", kFragment}, {"points every <= 7 px, circles r = 9 px", kCircle}});
  // (b) the envelope (circles) against the exact offset
  cv::Mat b = canvas(160, 100);
  viz::draw_polygon(b, scaled(leaf), kFragment, "", fill);
  o.method = lp::OffsetMethod::kExactOffset;
  outline(b, lp::expand({leaf}, o), kExact, 2);
  o.method = lp::OffsetMethod::kCircles;
  outline(b, lp::expand({leaf}, o), kEnvelope, 2);
  legend(b, {{"envelope of the circles (paper)", kEnvelope}, {"exact offset (Minkowski sum)", kExact}});
  return viz::tile_images({{a, "(a) equidistant points and circles"}, {b, "(b) expanded contour"}},
                          viz::TileOptions{2, 0, 8, cv::Scalar(40, 40, 40), viz::TextStyle{}});
}

cv::Mat merge() {
  // One leaf seen as two fragments where a curl hides 12 px of it, and another leaf 20 px below.
  const lp::Contour f1 = blade_part(78, 48, 70, 16, -18, -1.0, -0.09), f2 = blade_part(78, 48, 70, 16, -18, 0.09, 1.0),
                    other = lens(108, 92, 32, 9, 3);
  lp::LeafMergeParams p;
  p.radius_px = 8.0;
  cornfusion::common::InstanceSet s;
  s.image_width = 200;
  s.image_height = 120;
  for (const auto& [id, c] : {std::pair<uint32_t, Contour>{1, f1}, {2, f2}, {3, other}}) {
    cornfusion::common::Instance in;
    in.id = id;
    in.object_class = cornfusion::common::ObjectClass::kLeaf;
    in.contours = {c};
    in.box = cv::Rect(0, 0, 200, 120);
    s.instances.push_back(in);
  }
  const lp::ExpansionOptions o = lp::expansion_options(p, p.radius_px);
  viz::PolygonStyle fill;
  fill.fill_alpha = 0.35;
  // (a) fragments and expanded contours
  cv::Mat a = canvas(160, 120);
  for (const Contour& c : {f1, f2}) viz::draw_polygon(a, scaled(c), kFragment, "", fill);
  viz::draw_polygon(a, scaled(other), kOther, "", fill);
  for (const Contour& c : {f1, f2, other}) outline(a, lp::expand({c}, o), kEnvelope, 2);
  legend(a, {{"fragments 1, 2 (one leaf), 3 (another)", kFragment}, {"expanded contours, r = 8 px", kEnvelope}});
  // (b) merged: closing (default) and inflated (paper Fig. 4)
  cv::Mat b = canvas(160, 120);
  const lp::LeafMergeResult closing = lp::merge_leaves(s, p);
  p.outline = "inflated";
  const lp::LeafMergeResult inflated = lp::merge_leaves(s, p);
  for (const auto& in : inflated.instances.instances) {
    if (in.fragment_ids.size() >= 2) outline(b, lp::region_of(in.contours), kInflated, 2);
  }
  for (const auto& in : closing.instances.instances) {
    lp::Region r = lp::region_of(in.contours);
    outline(b, r, in.fragment_ids.size() >= 2 ? kMerged : kOther, 2, 0.35);
  }
  legend(b, {{"merged leaf {1, 2}: closing outline", kMerged}, {"inflated outline (paper Fig. 4)", kInflated},
             {"leaf 3: not merged", kOther}});
  return viz::tile_images({{a, "(a) fragments and expanded contours"}, {b, "(b) merged leaf"}},
                          viz::TileOptions{2, 0, 8, cv::Scalar(40, 40, 40), viz::TextStyle{}});
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] != "figures" || (args.size() != 1 && !(args.size() == 3 && args[1] == "--out"))) {
    std::cerr << kUsage;
    return 2;
  }
  const fs::path out = args.size() == 3 ? fs::path(args[2]) : fs::path(".");
  try {
    fs::create_directories(out);
    viz::write_png((out / "expansion_construction.png").string(), construction());
    viz::write_png((out / "expansion_merge.png").string(), merge());
  } catch (const std::exception& e) {
    std::cerr << "corn leaf-postprocess: " << e.what() << "\n";
    return 1;
  }
  std::cout << "wrote " << (out / "expansion_construction.png").string() << " and " << (out / "expansion_merge.png").string()
            << "\n";
  return 0;
}
