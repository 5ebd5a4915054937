// Shapes, instances and depth frames for the leaf_postprocess tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "cornfusion/common/instances.hpp"
#include "cornfusion/leaf_postprocess/depth.hpp"
#include "cornfusion/leaf_postprocess/region.hpp"

namespace cornfusion::leaf_postprocess::test {

using common::Contour;
using common::Instance;
using common::InstanceSet;
using common::ObjectClass;

constexpr double kPi = 3.14159265358979323846;

/// Axis-aligned rectangle [x0, x0 + w] x [y0, y0 + h], positively oriented (x right, y down).
inline Contour rect(double x0, double y0, double w, double h) {
  return {{static_cast<float>(x0), static_cast<float>(y0)},
          {static_cast<float>(x0 + w), static_cast<float>(y0)},
          {static_cast<float>(x0 + w), static_cast<float>(y0 + h)},
          {static_cast<float>(x0), static_cast<float>(y0 + h)}};
}

/// The contour turned by `deg` about (cx, cy).
inline Contour rotated(const Contour& c, double deg, double cx, double cy) {
  const double a = deg * kPi / 180.0, ca = std::cos(a), sa = std::sin(a);
  Contour out;
  for (const cv::Point2f& p : c) {
    const double x = static_cast<double>(p.x) - cx, y = static_cast<double>(p.y) - cy;
    out.emplace_back(static_cast<float>(cx + ca * x - sa * y), static_cast<float>(cy + sa * x + ca * y));
  }
  return out;
}

/// A regular n-gon of circumradius r about (cx, cy).
inline Contour ngon(double cx, double cy, double r, int n) {
  Contour c;
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * kPi * k / n;
    c.emplace_back(static_cast<float>(cx + r * std::cos(a)), static_cast<float>(cy + r * std::sin(a)));
  }
  return c;
}

/// A leaf (or other class) instance from its contours, with a mask rasterised from them.
inline Instance instance(uint32_t id, const std::vector<Contour>& contours, ObjectClass cls = ObjectClass::kLeaf,
                         bool with_mask = true) {
  Instance in;
  in.id = id;
  in.object_class = cls;
  in.score = 0.5f + 0.01f * static_cast<float>(id % 40);
  in.contours = contours;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto& c : contours) {
    for (const auto& q : c) {
      x0 = std::min(x0, static_cast<double>(q.x));
      y0 = std::min(y0, static_cast<double>(q.y));
      x1 = std::max(x1, static_cast<double>(q.x));
      y1 = std::max(y1, static_cast<double>(q.y));
    }
  }
  in.box = cv::Rect(cv::Point(static_cast<int>(std::floor(x0)), static_cast<int>(std::floor(y0))),
                    cv::Point(static_cast<int>(std::ceil(x1)) + 1, static_cast<int>(std::ceil(y1)) + 1));
  if (with_mask) {
    in.mask = cv::Mat::zeros(in.box.size(), CV_8UC1);
    for (const auto& c : contours) {
      std::vector<cv::Point> p;
      for (const auto& q : c) p.emplace_back(static_cast<int>(std::lround(q.x)) - in.box.x, static_cast<int>(std::lround(q.y)) - in.box.y);
      cv::fillPoly(in.mask, std::vector<std::vector<cv::Point>>{p}, cv::Scalar(255));
    }
  }
  return in;
}

inline InstanceSet set_of(std::vector<Instance> instances, int w = 640, int h = 480) {
  InstanceSet s;
  s.image_width = w;
  s.image_height = h;
  s.source = "test";
  s.instances = std::move(instances);
  return s;
}

/// A depth frame of constant `z_m` (0 = no return), D435-like intrinsics at 640 x 480.
inline DepthFrame flat_depth(double z_m, int w = 640, int h = 480, double fx = 600.0) {
  DepthFrame d;
  d.depth_mm = cv::Mat(h, w, CV_16UC1, cv::Scalar(static_cast<double>(std::lround(z_m * 1000.0))));
  d.fx_px = fx;
  d.fy_px = fx;
  d.cx_px = w / 2.0;
  d.cy_px = h / 2.0;
  return d;
}

/// Sets the depth inside `contour` to z_m.
inline void paint_depth(DepthFrame& d, const Contour& contour, double z_m) {
  std::vector<cv::Point> p;
  for (const auto& q : contour) p.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
  cv::fillPoly(d.depth_mm, std::vector<std::vector<cv::Point>>{p}, cv::Scalar(static_cast<double>(std::lround(z_m * 1000.0))));
}

inline double perimeter(const Contour& c) {
  double p = 0.0;
  for (std::size_t i = 0; i < c.size(); ++i) p += cv::norm(c[(i + 1) % c.size()] - c[i]);
  return p;
}

}  // namespace cornfusion::leaf_postprocess::test
