#include "cornfusion/projection/polygon.hpp"

#include <algorithm>
#include <cmath>

namespace cornfusion::projection {
namespace {

constexpr double kOnEdge = 1e-3;  // px: above float resolution of pixel coordinates (6e-5 at 1000 px)

/// Whether (x, y) lies on segment a-b within kOnEdge.
bool on_segment(const cv::Point2f& a, const cv::Point2f& b, double x, double y) {
  const double ax = a.x, ay = a.y, bx = b.x, by = b.y;
  const double dx = bx - ax, dy = by - ay;
  const double len2 = dx * dx + dy * dy;
  if (len2 == 0.0) return std::hypot(x - ax, y - ay) <= kOnEdge;
  const double t = std::clamp(((x - ax) * dx + (y - ay) * dy) / len2, 0.0, 1.0);
  return std::hypot(x - (ax + t * dx), y - (ay + t * dy)) <= kOnEdge;
}

/// The x where edge a-b crosses the row y (the caller checked the half-open condition).
double crossing_x(const cv::Point2f& a, const cv::Point2f& b, double y) {
  const double ax = a.x, ay = a.y, bx = b.x, by = b.y;
  return ax + (y - ay) * (bx - ax) / (by - ay);
}

bool crosses(const cv::Point2f& a, const cv::Point2f& b, double y) {
  return (static_cast<double>(a.y) > y) != (static_cast<double>(b.y) > y);
}

bool all_finite(const std::vector<cv::Point2f>& poly) {
  return std::all_of(poly.begin(), poly.end(), [](const cv::Point2f& p) { return std::isfinite(p.x) && std::isfinite(p.y); });
}

}  // namespace

bool inside_polygon(const std::vector<cv::Point2f>& poly, double x, double y) {
  const std::size_t n = poly.size();
  if (n == 0 || !all_finite(poly)) return false;
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    if (on_segment(poly[j], poly[i], x, y)) return true;
  }
  if (n < 3) return false;
  bool in = false;
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    if (crosses(poly[j], poly[i], y) && x < crossing_x(poly[j], poly[i], y)) in = !in;
  }
  return in;
}

std::vector<PixelSpan> polygon_spans(const std::vector<cv::Point2f>& poly, int width, int height) {
  std::vector<PixelSpan> spans;
  const std::size_t n = poly.size();
  if (n == 0 || width <= 0 || height <= 0 || !all_finite(poly)) return spans;
  float ymin = poly[0].y, ymax = poly[0].y;
  for (const auto& p : poly) {
    ymin = std::min(ymin, p.y);
    ymax = std::max(ymax, p.y);
  }
  const double hd = height;
  const int y0 = std::max(0, static_cast<int>(std::floor(std::clamp(static_cast<double>(ymin), -2.0, hd))) - 1);
  const int y1 = std::min(height - 1, static_cast<int>(std::ceil(std::clamp(static_cast<double>(ymax), -2.0, hd))) + 1);
  const double xmax = width;  // coordinates are clamped to [-1, width] before they become ints
  std::vector<double> xs;
  std::vector<std::pair<int, int>> row;  // candidate [a, b] ranges of this row
  for (int y = y0; y <= y1; ++y) {
    const double yd = y;
    xs.clear();
    row.clear();
    if (n >= 3) {
      for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
        if (crosses(poly[j], poly[i], yd)) xs.push_back(crossing_x(poly[j], poly[i], yd));
      }
      std::sort(xs.begin(), xs.end());
      // Interior: x < crossing toggles, so points strictly between the (2k)th and (2k+1)th crossing are inside.
      for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
        row.emplace_back(static_cast<int>(std::ceil(std::clamp(xs[k], -1.0, xmax))),
                         static_cast<int>(std::floor(std::clamp(xs[k + 1], -1.0, xmax))));
      }
    }
    // Boundary: every edge's pixel centres on this row (a candidate range checked point by point below).
    for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
      const cv::Point2f& a = poly[j];
      const cv::Point2f& b = poly[i];
      const double ax = a.x, ay = a.y, bx = b.x, by = b.y;
      const double lo = std::min(ay, by), hi = std::max(ay, by);
      if (yd < lo - kOnEdge || yd > hi + kOnEdge) continue;
      double xa, xb;
      if (hi - lo < 1e-12) {
        xa = std::min(ax, bx);
        xb = std::max(ax, bx);
      } else {
        const double t0 = std::clamp((yd - kOnEdge - ay) / (by - ay), 0.0, 1.0);
        const double t1 = std::clamp((yd + kOnEdge - ay) / (by - ay), 0.0, 1.0);
        const double x0 = ax + t0 * (bx - ax), x1 = ax + t1 * (bx - ax);
        xa = std::min(x0, x1);
        xb = std::max(x0, x1);
      }
      xa = std::clamp(xa, -1.0, xmax);
      xb = std::clamp(xb, -1.0, xmax);
      for (int x = static_cast<int>(std::ceil(xa - kOnEdge)); x <= static_cast<int>(std::floor(xb + kOnEdge)); ++x) {
        if (on_segment(a, b, x, yd)) row.emplace_back(x, x);
      }
    }
    // Clip, sort, merge.
    std::vector<std::pair<int, int>> clipped;
    for (auto [a, b] : row) {
      a = std::max(a, 0);
      b = std::min(b, width - 1);
      if (a <= b) clipped.emplace_back(a, b);
    }
    std::sort(clipped.begin(), clipped.end());
    for (const auto& [a, b] : clipped) {
      if (!spans.empty() && spans.back().y == y && a <= spans.back().x_end + 1) {
        spans.back().x_end = std::max(spans.back().x_end, b);
      } else {
        spans.push_back(PixelSpan{y, a, b});
      }
    }
  }
  return spans;
}

}  // namespace cornfusion::projection
