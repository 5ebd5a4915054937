#include "raster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <opencv2/imgproc.hpp>

#include "cornfusion/leaf_postprocess/error.hpp"

namespace cornfusion::leaf_postprocess::detail {

void check_contours(const std::vector<common::Contour>& contours) {
  for (const auto& c : contours) {
    for (const cv::Point2f& p : c) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
        throw PostprocessError(PostprocessErrorCode::kBadContour, "non-finite contour vertex");
      }
      if (std::fabs(static_cast<double>(p.x)) > kMaxCoordinatePx || std::fabs(static_cast<double>(p.y)) > kMaxCoordinatePx) {
        throw PostprocessError(PostprocessErrorCode::kBadContour, "contour vertex beyond the +-1e6 px limit");
      }
    }
  }
}

cv::Rect contour_bounds(const std::vector<common::Contour>& contours, const cv::Rect& image) {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const auto& c : contours) {
    for (const cv::Point2f& p : c) {
      x0 = std::min(x0, static_cast<double>(p.x));
      y0 = std::min(y0, static_cast<double>(p.y));
      x1 = std::max(x1, static_cast<double>(p.x));
      y1 = std::max(y1, static_cast<double>(p.y));
    }
  }
  if (!(x0 <= x1 && y0 <= y1)) return {};
  const int ix0 = static_cast<int>(std::floor(x0)), iy0 = static_cast<int>(std::floor(y0));
  const int ix1 = static_cast<int>(std::ceil(x1)), iy1 = static_cast<int>(std::ceil(y1));
  return cv::Rect(cv::Point(ix0, iy0), cv::Point(ix1 + 1, iy1 + 1)) & image;
}

void fill_contours(const std::vector<common::Contour>& contours, cv::Mat& mask, cv::Point origin, uint8_t value) {
  constexpr int kShift = 8;
  std::vector<std::vector<cv::Point>> polys;
  for (const auto& c : contours) {
    if (c.empty()) continue;
    std::vector<cv::Point> p;
    p.reserve(c.size());
    for (const cv::Point2f& q : c) {
      p.emplace_back(static_cast<int>(std::lround((static_cast<double>(q.x) - origin.x) * (1 << kShift))),
                     static_cast<int>(std::lround((static_cast<double>(q.y) - origin.y) * (1 << kShift))));
    }
    polys.push_back(std::move(p));
  }
  for (const auto& p : polys) {  // one by one: overlapping contours unite (no even-odd holes)
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{p}, cv::Scalar(value), cv::LINE_8, kShift);
    // A ring of zero area (a point or a segment) fills nothing: draw it as a polyline.
    if (p.size() < 3 || std::fabs(cv::contourArea(p)) < 1.0) {
      cv::polylines(mask, std::vector<std::vector<cv::Point>>{p}, true, cv::Scalar(value), 1, cv::LINE_8, kShift);
    }
  }
}

void check_image_size(const common::InstanceSet& set) {
  if (set.image_width <= 0 || set.image_height <= 0) {
    throw PostprocessError(PostprocessErrorCode::kBadBox, "image size " + std::to_string(set.image_width) + "x" +
                                                              std::to_string(set.image_height) + " is not > 0");
  }
}

PlacedMask instance_pixels(const common::Instance& in, const cv::Size& image) {
  const cv::Rect full(0, 0, image.width, image.height);
  if (!in.mask.empty()) {
    if (in.box.width <= 0 || in.box.height <= 0 || (in.box & full) != in.box) {
      throw PostprocessError(PostprocessErrorCode::kBadBox, "instance " + std::to_string(in.id) + ": box outside the " +
                                                                std::to_string(image.width) + "x" +
                                                                std::to_string(image.height) + " image");
    }
    if (in.mask.type() != CV_8UC1 || in.mask.cols != in.box.width || in.mask.rows != in.box.height) {
      throw PostprocessError(PostprocessErrorCode::kBadMask,
                             "instance " + std::to_string(in.id) + ": mask is " + std::to_string(in.mask.cols) + "x" +
                                 std::to_string(in.mask.rows) + " (type " + std::to_string(in.mask.type()) +
                                 "), box is " + std::to_string(in.box.width) + "x" + std::to_string(in.box.height) +
                                 " (CV_8UC1 of the box's size expected)");
    }
    return {in.mask, in.box.tl()};
  }
  check_contours(in.contours);
  const cv::Rect r = contour_bounds(in.contours, full);
  if (r.empty()) return {cv::Mat(), cv::Point()};
  PlacedMask m{cv::Mat::zeros(r.size(), CV_8UC1), r.tl()};
  fill_contours(in.contours, m.mask, m.origin, 255);
  return m;
}

}  // namespace cornfusion::leaf_postprocess::detail
