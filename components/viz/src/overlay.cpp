#include "cornfusion/viz/overlay.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "util.hpp"

namespace cornfusion::viz {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

void check_alpha(const char* fn, double alpha) {
  if (!(alpha >= 0.0 && alpha <= 1.0)) detail::fail(fn, "alpha must be in [0, 1], got " + std::to_string(alpha));
}

void check_style(const char* fn, const TextStyle& s) {
  if (!(s.font_scale > 0.0) || !std::isfinite(s.font_scale)) detail::fail(fn, "font_scale must be > 0");
  if (s.thickness_px < 1) detail::fail(fn, "thickness_px must be >= 1");
  if (s.padding_px < 0) detail::fail(fn, "padding_px must be >= 0");
  check_alpha(fn, s.box_alpha);
}

/// image = (1 - alpha) image + alpha src where mask != 0, src a constant or an image.
void blend_where(cv::Mat& image, const cv::Mat& src, const cv::Mat& mask, double alpha) {
  cv::Mat mixed;
  cv::addWeighted(image, 1.0 - alpha, src, alpha, 0.0, mixed);
  mixed.copyTo(image, mask);
}

}  // namespace

void blend_mask(cv::Mat& image_bgr, const cv::Mat& mask, const cv::Scalar& color_bgr, double alpha) {
  constexpr const char* kFn = "blend_mask";
  detail::require_type(kFn, "image_bgr", image_bgr, CV_8UC3);
  detail::require_type(kFn, "mask", mask, CV_8UC1);
  detail::require_size(kFn, "mask", mask, image_bgr.size());
  check_alpha(kFn, alpha);
  if (image_bgr.empty()) return;
  blend_where(image_bgr, cv::Mat(image_bgr.size(), CV_8UC3, color_bgr), mask, alpha);
}

void blend_image(cv::Mat& image_bgr, const cv::Mat& overlay_bgr, double alpha, const cv::Mat& where) {
  constexpr const char* kFn = "blend_image";
  detail::require_type(kFn, "image_bgr", image_bgr, CV_8UC3);
  detail::require_type(kFn, "overlay_bgr", overlay_bgr, CV_8UC3);
  detail::require_size(kFn, "overlay_bgr", overlay_bgr, image_bgr.size());
  check_alpha(kFn, alpha);
  if (image_bgr.empty()) return;
  cv::Mat mask = where;
  if (mask.empty()) {
    cv::Mat gray;
    cv::transform(overlay_bgr, gray, cv::Matx13f(1.0f, 1.0f, 1.0f));  // sum of channels, saturated
    mask = gray != 0;
  } else {
    detail::require_type(kFn, "where", where, CV_8UC1);
    detail::require_size(kFn, "where", where, image_bgr.size());
  }
  blend_where(image_bgr, overlay_bgr, mask, alpha);
}

cv::Size text_box_size(const std::string& text, const TextStyle& style) {
  if (text.empty()) return cv::Size(0, 0);
  int baseline = 0;
  const cv::Size t = cv::getTextSize(text, kFont, style.font_scale, style.thickness_px, &baseline);
  return cv::Size(t.width + 2 * style.padding_px, t.height + baseline + 2 * style.padding_px);
}

cv::Rect draw_text(cv::Mat& image_bgr, const std::string& text, cv::Point top_left_px, const TextStyle& style) {
  constexpr const char* kFn = "draw_text";
  detail::require_type(kFn, "image_bgr", image_bgr, CV_8UC3);
  check_style(kFn, style);
  if (text.empty() || image_bgr.empty()) return cv::Rect();
  int baseline = 0;
  const cv::Size t = cv::getTextSize(text, kFont, style.font_scale, style.thickness_px, &baseline);
  const cv::Size box = text_box_size(text, style);
  // Shift into the image where the box fits (else keep the left / top edge visible).
  cv::Point tl = top_left_px;
  tl.x = std::max(0, std::min(tl.x, image_bgr.cols - box.width));
  tl.y = std::max(0, std::min(tl.y, image_bgr.rows - box.height));
  const cv::Rect rect = cv::Rect(tl, box) & cv::Rect(0, 0, image_bgr.cols, image_bgr.rows);
  if (style.box_alpha > 0.0 && !rect.empty()) {
    cv::Mat roi = image_bgr(rect);
    cv::Mat mixed;
    cv::addWeighted(roi, 1.0 - style.box_alpha, cv::Mat(roi.size(), CV_8UC3, style.box_bgr), style.box_alpha, 0.0,
                    mixed);
    mixed.copyTo(roi);
  }
  const cv::Point origin(tl.x + style.padding_px, tl.y + style.padding_px + t.height);
  cv::putText(image_bgr, text, origin, kFont, style.font_scale, style.color_bgr, style.thickness_px, cv::LINE_AA);
  return rect;
}

void draw_polygon(cv::Mat& image_bgr, const std::vector<cv::Point2f>& vertices_px, const cv::Scalar& color_bgr,
                  const std::string& label, const PolygonStyle& style) {
  constexpr const char* kFn = "draw_polygon";
  detail::require_type(kFn, "image_bgr", image_bgr, CV_8UC3);
  if (style.thickness_px < 0) detail::fail(kFn, "thickness_px must be >= 0");
  check_alpha(kFn, style.fill_alpha);
  if (!label.empty()) check_style(kFn, style.label);
  for (const cv::Point2f& v : vertices_px) {
    if (!std::isfinite(v.x) || !std::isfinite(v.y)) detail::fail(kFn, "vertices must be finite");
  }
  if (image_bgr.empty()) return;
  // Fixed point with 4 fractional bits keeps sub-pixel positions; pixel centres at integers.
  constexpr int kShift = 4;
  constexpr float kScale = 1 << kShift;
  std::vector<cv::Point> pts;
  pts.reserve(vertices_px.size());
  for (const cv::Point2f& v : vertices_px) {
    const float lim = 1e6f;
    pts.emplace_back(cvRound(std::clamp(v.x, -lim, lim) * kScale), cvRound(std::clamp(v.y, -lim, lim) * kScale));
  }
  if (pts.size() >= 3 && style.fill_alpha > 0.0) {
    cv::Mat mask(image_bgr.size(), CV_8UC1, cv::Scalar(0));
    const std::vector<std::vector<cv::Point>> polys{pts};
    cv::fillPoly(mask, polys, cv::Scalar(255), cv::LINE_8, kShift);
    blend_mask(image_bgr, mask, color_bgr, style.fill_alpha);
  }
  if (pts.size() >= 2 && style.thickness_px > 0) {
    const std::vector<std::vector<cv::Point>> polys{pts};
    cv::polylines(image_bgr, polys, style.closed, color_bgr, style.thickness_px, cv::LINE_AA, kShift);
  }
  if (!label.empty() && !vertices_px.empty()) {
    float min_x = vertices_px[0].x, min_y = vertices_px[0].y;
    for (const cv::Point2f& v : vertices_px) {
      min_x = std::min(min_x, v.x);
      min_y = std::min(min_y, v.y);
    }
    min_x = std::clamp(min_x, -1e6f, 1e6f);
    min_y = std::clamp(min_y, -1e6f, 1e6f);
    const cv::Size box = text_box_size(label, style.label);
    const int left = static_cast<int>(std::floor(min_x));
    int top = static_cast<int>(std::floor(min_y)) - style.thickness_px - box.height;
    if (top < 0) top = static_cast<int>(std::floor(min_y)) + style.thickness_px + 1;  // no room above: inside
    draw_text(image_bgr, label, {left, top}, style.label);
  }
}

}  // namespace cornfusion::viz
