// Regions on Clipper's integer grid (1/1024 px). Clipper stays in this file.
#include "cornfusion/leaf_postprocess/region.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <clipper.hpp>

#include "cornfusion/leaf_postprocess/error.hpp"

namespace cornfusion::leaf_postprocess {
namespace {

namespace cl = ClipperLib;

constexpr double kScale = 1024.0;
constexpr double kPi = 3.14159265358979323846;

cl::cInt to_grid(double v) { return static_cast<cl::cInt>(std::llround(v * kScale)); }

/// The contour on the grid, consecutive duplicates removed (a closing duplicate too).
cl::Path to_path(const Contour& c) {
  cl::Path p;
  p.reserve(c.size());
  for (const cv::Point2f& q : c) {
    if (!std::isfinite(q.x) || !std::isfinite(q.y)) {
      throw PostprocessError(PostprocessErrorCode::kBadContour, "non-finite contour vertex");
    }
    if (std::fabs(static_cast<double>(q.x)) > kMaxCoordinatePx || std::fabs(static_cast<double>(q.y)) > kMaxCoordinatePx) {
      throw PostprocessError(PostprocessErrorCode::kBadContour,
                             "contour vertex (" + std::to_string(q.x) + ", " + std::to_string(q.y) +
                                 ") beyond the +-1e6 px limit");
    }
    const cl::IntPoint g(to_grid(q.x), to_grid(q.y));
    if (p.empty() || p.back() != g) p.push_back(g);
  }
  while (p.size() > 1 && p.back() == p.front()) p.pop_back();
  return p;
}

Contour to_contour(const cl::Path& p) {
  Contour c;
  c.reserve(p.size());
  for (const cl::IntPoint& q : p) {
    c.emplace_back(static_cast<float>(static_cast<double>(q.X) / kScale),
                   static_cast<float>(static_cast<double>(q.Y) / kScale));
  }
  return c;
}

cl::Paths to_paths(const Region& r) {
  cl::Paths ps;
  ps.reserve(r.rings.size());
  for (const Contour& c : r.rings) {
    cl::Path p = to_path(c);
    if (p.size() >= 3) ps.push_back(std::move(p));
  }
  return ps;
}

Region to_region(const cl::Paths& ps) {
  Region r;
  r.rings.reserve(ps.size());
  for (const cl::Path& p : ps) {
    if (p.size() >= 3) r.rings.push_back(to_contour(p));
  }
  return r;
}

cl::Paths boolean(cl::ClipType op, const cl::Paths& subject, const cl::Paths& clip) {
  cl::Clipper c;
  c.AddPaths(subject, cl::ptSubject, true);
  if (!clip.empty()) c.AddPaths(clip, cl::ptClip, true);
  cl::Paths out;
  c.Execute(op, out, cl::pftNonZero, cl::pftNonZero);
  return out;
}

/// Filled contours, each made a simple, positively oriented set of rings first (so that overlapping
/// contours of opposite orientation do not cancel), then united.
cl::Paths fill_paths(const std::vector<Contour>& contours) {
  cl::Paths all;
  for (const Contour& c : contours) {
    cl::Path p = to_path(c);
    if (p.size() < 3) continue;
    cl::Paths simple;
    cl::SimplifyPolygon(p, simple, cl::pftNonZero);
    for (cl::Path& s : simple) all.push_back(std::move(s));  // outer rings positive, holes negative
  }
  if (all.empty()) return all;
  return boolean(cl::ctUnion, all, {});
}

/// The union of `parts` in a balanced tree of batches: neighbouring circles along a contour overlap
/// heavily, and uniting them a few at a time keeps every intermediate outline (and so the number of
/// edge intersections Clipper sweeps) small; one flat union of thousands of circles is much slower.
cl::Paths tree_union(std::vector<cl::Paths> parts) {
  constexpr std::size_t kBatch = 16;
  if (parts.empty()) return {};
  while (parts.size() > 1) {
    std::vector<cl::Paths> next;
    next.reserve(parts.size() / kBatch + 1);
    for (std::size_t i = 0; i < parts.size(); i += kBatch) {
      cl::Paths batch;
      for (std::size_t k = i; k < std::min(parts.size(), i + kBatch); ++k) batch.insert(batch.end(), parts[k].begin(), parts[k].end());
      next.push_back(boolean(cl::ctUnion, batch, {}));
    }
    parts = std::move(next);
  }
  return boolean(cl::ctUnion, parts.front(), {});
}

/// Vertices per full circle for a chord sagitta <= tolerance (as Clipper's round joins).
int circle_steps(double radius_px, double tolerance_px) {
  const double ratio = std::min(tolerance_px / radius_px, 1.0);
  const double steps = kPi / std::acos(1.0 - ratio);
  return std::max(6, static_cast<int>(std::ceil(std::min(steps, 100000.0))));
}

cl::Path disc(double x, double y, double radius_px, int steps) {
  cl::Path p;
  p.reserve(static_cast<std::size_t>(steps));
  for (int k = 0; k < steps; ++k) {
    const double a = 2.0 * kPi * k / steps;
    p.emplace_back(to_grid(x + radius_px * std::cos(a)), to_grid(y + radius_px * std::sin(a)));
  }
  return p;
}

void check_radius(double radius_px, double arc_tolerance_px) {
  if (!std::isfinite(radius_px) || radius_px < 0.0) {
    throw std::invalid_argument("radius_px must be finite and >= 0, got " + std::to_string(radius_px));
  }
  if (!std::isfinite(arc_tolerance_px) || !(arc_tolerance_px > 0.0)) {
    throw std::invalid_argument("arc_tolerance_px must be finite and > 0, got " + std::to_string(arc_tolerance_px));
  }
}

}  // namespace

const char* to_string(OffsetMethod method) noexcept {
  return method == OffsetMethod::kCircles ? "circles" : "exact_offset";
}

void validate(const ExpansionOptions& o) {
  if (!std::isfinite(o.radius_px) || o.radius_px < 0.0 || o.radius_px > 1.0e5) {
    throw std::invalid_argument("ExpansionOptions.radius_px must be in [0, 1e5], got " + std::to_string(o.radius_px));
  }
  if (!std::isfinite(o.point_spacing_px) || !(o.point_spacing_px > 0.0)) {
    throw std::invalid_argument("ExpansionOptions.point_spacing_px must be > 0, got " +
                                std::to_string(o.point_spacing_px));
  }
  if (!std::isfinite(o.arc_tolerance_px) || !(o.arc_tolerance_px > 0.0)) {
    throw std::invalid_argument("ExpansionOptions.arc_tolerance_px must be > 0, got " +
                                std::to_string(o.arc_tolerance_px));
  }
  if (o.max_circles < 1) throw std::invalid_argument("ExpansionOptions.max_circles must be >= 1");
}

Region region_of(const std::vector<Contour>& contours) { return to_region(fill_paths(contours)); }

Region expand(const std::vector<Contour>& contours, const ExpansionOptions& o, ExpansionStats* stats) {
  validate(o);
  cl::Paths parts = fill_paths(contours);
  if (o.radius_px == 0.0) return to_region(parts);
  const double r = o.radius_px;
  if (o.method == OffsetMethod::kExactOffset) {
    // fill ⊕ disc = fill ∪ (boundary polyline ⊕ disc): the closed polyline as an open path with round
    // ends, so degenerate rings (a point, a segment, a self-touching ring) are exact too.
    cl::ClipperOffset offset(2.0, o.arc_tolerance_px * kScale);
    for (const Contour& c : contours) {
      cl::Path p = to_path(c);
      if (p.empty()) continue;
      p.push_back(p.front());
      offset.AddPath(p, cl::jtRound, cl::etOpenRound);
    }
    cl::Paths band;
    offset.Execute(band, r * kScale);
    parts.insert(parts.end(), band.begin(), band.end());
  } else {
    const int steps = circle_steps(r, o.arc_tolerance_px);
    std::vector<cl::Paths> circles;  // in order along the contours, so that batches are neighbours
    for (const Contour& c : contours) {
      const cl::Path p = to_path(c);
      if (p.empty()) continue;
      std::vector<cv::Point2d> v;
      v.reserve(p.size());
      for (const cl::IntPoint& q : p) v.emplace_back(static_cast<double>(q.X) / kScale, static_cast<double>(q.Y) / kScale);
      double perimeter = 0.0;
      for (std::size_t i = 0; i < v.size(); ++i) perimeter += cv::norm(v[(i + 1) % v.size()] - v[i]);
      double spacing = o.point_spacing_px;
      if (perimeter / spacing + static_cast<double>(v.size()) > static_cast<double>(o.max_circles)) {
        spacing = perimeter / std::max(1.0, static_cast<double>(o.max_circles) - static_cast<double>(v.size()));
        if (stats) stats->spacing_widened = true;
      }
      for (std::size_t i = 0; i < v.size(); ++i) {
        const cv::Point2d a = v[i], b = v[(i + 1) % v.size()];
        const double len = cv::norm(b - a);
        const auto n = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(len / spacing)));
        const std::size_t segments = v.size() == 1 ? 1 : n;
        for (std::size_t k = 0; k < segments; ++k) {  // the edge's end is the next edge's start
          const double t = static_cast<double>(k) / static_cast<double>(n);
          circles.push_back({disc(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), r, steps)});
          if (stats) ++stats->circles;
        }
      }
    }
    circles.push_back(std::move(parts));
    return to_region(tree_union(std::move(circles)));
  }
  return to_region(boolean(cl::ctUnion, parts, {}));
}

Region shrink(const Region& region, double radius_px, double arc_tolerance_px) {
  check_radius(radius_px, arc_tolerance_px);
  const cl::Paths in = to_paths(region);
  if (radius_px == 0.0 || in.empty()) return to_region(in);
  cl::ClipperOffset offset(2.0, arc_tolerance_px * kScale);
  offset.AddPaths(in, cl::jtRound, cl::etClosedPolygon);
  cl::Paths out;
  offset.Execute(out, -radius_px * kScale);
  return to_region(out);
}

Region unite(const std::vector<Region>& regions) {
  cl::Paths all;
  for (const Region& r : regions) {
    cl::Paths p = to_paths(r);
    all.insert(all.end(), p.begin(), p.end());
  }
  if (all.empty()) return {};
  return to_region(boolean(cl::ctUnion, all, {}));
}

Region intersect(const Region& a, const Region& b) {
  const cl::Paths pa = to_paths(a), pb = to_paths(b);
  if (pa.empty() || pb.empty()) return {};
  return to_region(boolean(cl::ctIntersection, pa, pb));
}

double signed_area_px2(const Contour& ring) {
  double a = 0.0;
  for (std::size_t i = 0, n = ring.size(); i < n; ++i) {
    const cv::Point2f& p = ring[i];
    const cv::Point2f& q = ring[(i + 1) % n];
    a += static_cast<double>(p.x) * static_cast<double>(q.y) - static_cast<double>(q.x) * static_cast<double>(p.y);
  }
  return 0.5 * a;
}

double area_px2(const Region& region) {
  double a = 0.0;
  for (const Contour& c : region.rings) a += signed_area_px2(c);
  return a;
}

std::vector<Contour> outer_rings(const Region& region) {
  std::vector<Contour> out;
  for (const Contour& c : region.rings) {
    if (signed_area_px2(c) > 0.0) out.push_back(c);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const Contour& a, const Contour& b) { return signed_area_px2(a) > signed_area_px2(b); });
  return out;
}

}  // namespace cornfusion::leaf_postprocess
