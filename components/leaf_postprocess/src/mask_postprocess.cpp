#include "cornfusion/leaf_postprocess/mask_postprocess.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "cornfusion/common/param_validator.hpp"
#include "raster.hpp"

namespace cornfusion::leaf_postprocess {

void validate(const MaskPostprocessParams& params) { common::validate_params(params, "MaskPostprocessParams"); }

PolygonFit fit_polygon(const Contour& contour, int max_edges) {
  if (max_edges < 3) throw std::invalid_argument("fit_polygon: max_edges must be >= 3");
  PolygonFit fit{contour, 0.0};
  if (contour.size() <= static_cast<std::size_t>(max_edges) || contour.size() < 3) return fit;
  const auto count = [&](double eps, Contour* out) {
    Contour p;
    cv::approxPolyDP(contour, p, eps, true);
    const std::size_t n = p.size();
    if (out) *out = std::move(p);
    return n;
  };
  // The largest useful epsilon: the bounding box diagonal (approxPolyDP then keeps 2 points).
  const cv::Rect2f box = cv::boundingRect(contour);
  double lo = 0.0, hi = std::max(1.0, std::hypot(static_cast<double>(box.width), static_cast<double>(box.height)));
  for (int i = 0; i < 60 && hi - lo > 1e-3; ++i) {
    const double mid = 0.5 * (lo + hi);
    (count(mid, nullptr) <= static_cast<std::size_t>(max_edges) ? hi : lo) = mid;
  }
  Contour best;
  count(hi, &best);
  if (best.size() < 3) {
    // Douglas-Peucker jumped below a triangle: take the largest epsilon that still gives >= 3.
    double a = 0.0, b = hi;
    for (int i = 0; i < 60 && b - a > 1e-3; ++i) {
      const double mid = 0.5 * (a + b);
      (count(mid, nullptr) >= 3 ? a : b) = mid;
    }
    count(a, &best);
    hi = a;
  }
  fit.polygon = std::move(best);
  fit.epsilon_px = hi;
  return fit;
}

namespace {

cv::Mat ellipse(int d) { return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(d, d)); }

/// A contour of a one-pixel-thin blob that has fewer than 3 vertices: the pixels' outer square instead,
/// so every output contour is a polygon (corn_msgs requires >= 3 vertices).
Contour pixel_footprint(const Contour& c) {
  float x0 = c.front().x, x1 = x0, y0 = c.front().y, y1 = y0;
  for (const cv::Point2f& p : c) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  return {{x0 - 0.5f, y0 - 0.5f}, {x1 + 0.5f, y0 - 0.5f}, {x1 + 0.5f, y1 + 0.5f}, {x0 - 0.5f, y1 + 0.5f}};
}

}  // namespace

MaskPostprocessResult postprocess_masks(const InstanceSet& in, const MaskPostprocessParams& params) {
  validate(params);
  detail::check_image_size(in);
  const cv::Size image(in.image_width, in.image_height);
  MaskPostprocessResult result;
  result.instances.image_width = in.image_width;
  result.instances.image_height = in.image_height;
  result.instances.source = in.source;
  const int pad = std::max({params.open_kernel_px, params.close_kernel_px, 1});
  for (const common::Instance& inst : in.instances) {
    const detail::PlacedMask px = detail::instance_pixels(inst, image);
    if (px.mask.empty()) {
      ++result.dropped_instances;
      continue;
    }
    // Padded, so that the morphology and the contours see the box edge as background.
    cv::Mat m;
    cv::copyMakeBorder(px.mask, m, pad, pad, pad, pad, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::threshold(m, m, 0, 255, cv::THRESH_BINARY);
    if (params.open_kernel_px > 1) {
      cv::Mat opened;
      cv::morphologyEx(m, opened, cv::MORPH_OPEN, ellipse(params.open_kernel_px));
      if (params.open_by_reconstruction) {  // the blobs of m that keep a pixel of the opening, whole
        cv::Mat blobs;
        const int nb = cv::connectedComponents(m, blobs, 8, CV_32S);
        std::vector<uint8_t> hit(static_cast<std::size_t>(nb), 0);
        for (int y = 0; y < m.rows; ++y) {
          const int32_t* b = blobs.ptr<int32_t>(y);
          const uint8_t* o = opened.ptr<uint8_t>(y);
          for (int x = 0; x < m.cols; ++x) {
            if (o[x] != 0) hit[static_cast<std::size_t>(b[x])] = 1;
          }
        }
        for (int y = 0; y < m.rows; ++y) {
          const int32_t* b = blobs.ptr<int32_t>(y);
          uint8_t* d = m.ptr<uint8_t>(y);
          for (int x = 0; x < m.cols; ++x) {
            if (d[x] != 0 && hit[static_cast<std::size_t>(b[x])] == 0) d[x] = 0;
          }
        }
      } else {
        m = opened;
      }
    }
    if (params.close_kernel_px > 1) cv::morphologyEx(m, m, cv::MORPH_CLOSE, ellipse(params.close_kernel_px));
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(m, labels, stats, centroids, 8, CV_32S);
    int largest = 0;
    for (int k = 1; k < n; ++k) {
      if (largest == 0 || stats.at<int>(k, cv::CC_STAT_AREA) > stats.at<int>(largest, cv::CC_STAT_AREA)) largest = k;
    }
    cv::Mat kept = cv::Mat::zeros(m.size(), CV_8UC1);
    for (int k = 1; k < n; ++k) {
      const bool big = stats.at<int>(k, cv::CC_STAT_AREA) >= params.min_blob_px;
      if (!big) ++result.dropped_blobs;
      if (big && (!params.keep_largest_blob || k == largest)) kept.setTo(255, labels == k);
    }
    std::vector<std::vector<cv::Point>> raw;
    cv::findContours(kept, raw, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    if (raw.empty()) {
      ++result.dropped_instances;
      continue;
    }
    const cv::Rect tight = cv::boundingRect(kept);
    common::Instance out;
    out.id = inst.id;
    out.object_class = inst.object_class;
    out.score = inst.score;
    out.fragment_ids = inst.fragment_ids;
    const cv::Point shift = px.origin - cv::Point(pad, pad);
    out.box = cv::Rect(tight.tl() + shift, tight.size()) & cv::Rect(0, 0, image.width, image.height);
    out.mask = kept(cv::Rect(out.box.tl() - shift, out.box.size())).clone();
    // Largest blob first, so contours[0] is the instance's main outline.
    std::stable_sort(raw.begin(), raw.end(), [](const auto& a, const auto& b) {
      return std::fabs(cv::contourArea(a)) > std::fabs(cv::contourArea(b));
    });
    for (const auto& r : raw) {
      Contour c;
      c.reserve(r.size());
      for (const cv::Point& p : r) c.emplace_back(static_cast<float>(p.x + shift.x), static_cast<float>(p.y + shift.y));
      if (params.polygon_edges >= 3) c = fit_polygon(c, params.polygon_edges).polygon;
      if (c.size() < 3) c = pixel_footprint(c);
      out.contours.push_back(std::move(c));
    }
    result.instances.instances.push_back(std::move(out));
  }
  return result;
}

}  // namespace cornfusion::leaf_postprocess
