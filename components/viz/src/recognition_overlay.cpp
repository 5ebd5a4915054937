#include "cornfusion/viz/recognition_overlay.hpp"

#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "cornfusion/viz/channels.hpp"
#include "cornfusion/viz/instances.hpp"
#include "cornfusion/viz/overlay.hpp"

namespace cornfusion::viz {
namespace {

/// The instance's region in a full-image CV_8UC1 mask.
cv::Mat region(const common::Instance& in, cv::Size size) {
  cv::Mat m = cv::Mat::zeros(size, CV_8UC1);
  if (!in.mask.empty() && in.mask.size() == in.box.size()) {
    const cv::Rect r = in.box & cv::Rect(cv::Point(0, 0), size);
    if (r.area() > 0) {
      m(r).setTo(255, in.mask(cv::Rect(r.x - in.box.x, r.y - in.box.y, r.width, r.height)) != 0);
    }
    return m;
  }
  for (const auto& c : in.contours) {
    std::vector<cv::Point> p;
    for (const auto& q : c) p.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
    const std::vector<std::vector<cv::Point>> one{p};
    cv::fillPoly(m, one, cv::Scalar(255));
  }
  return m;
}

}  // namespace

cv::Mat recognition_overlay(const cv::Mat& rgb8, const std::vector<OverlayLayer>& layers,
                            const std::vector<OverlayLabel>& labels, const OverlayStyle& style,
                            std::size_t* labels_drawn) {
  if (rgb8.type() != CV_8UC3) throw std::invalid_argument("recognition_overlay: the image must be CV_8UC3 (rgb8)");
  for (const OverlayLayer& l : layers) {
    if (l.instances == nullptr) throw std::invalid_argument("recognition_overlay: layer '" + l.name + "' has no instances");
    if (l.instances->image_width != rgb8.cols || l.instances->image_height != rgb8.rows) {
      throw std::invalid_argument("recognition_overlay: layer '" + l.name + "' is for a " +
                                  std::to_string(l.instances->image_width) + "x" +
                                  std::to_string(l.instances->image_height) + " image, the image is " +
                                  std::to_string(rgb8.cols) + "x" + std::to_string(rgb8.rows));
    }
  }
  cv::Mat bgr = to_bgr(rgb8, ChannelOrder::kRgb);
  PolygonStyle outline;
  outline.thickness_px = style.outline_px;
  for (const OverlayLayer& l : layers) {
    for (const common::Instance& in : l.instances->instances) {
      if (l.style == OverlayLayer::Style::kFilled) {
        const cv::Vec3b c = instance_color_bgr(static_cast<int32_t>(in.id), static_cast<int>(in.object_class));
        blend_mask(bgr, region(in, bgr.size()), cv::Scalar(c[0], c[1], c[2]), style.fill_alpha);
      } else {
        for (const auto& contour : in.contours) draw_polygon(bgr, contour, l.color_bgr, {}, outline);
      }
    }
  }
  std::size_t drawn = 0;
  if (!layers.empty()) {
    const common::InstanceSet& last = *layers.back().instances;
    for (const OverlayLabel& label : labels) {
      for (const common::Instance& in : last.instances) {
        if (in.id != label.instance_id) continue;
        const cv::Size s = text_box_size(label.text);
        draw_text(bgr, label.text, cv::Point(in.box.x, std::max(0, in.box.y - s.height)));
        ++drawn;
        break;
      }
    }
  }
  if (style.legend) {
    int y = 4;
    for (const OverlayLayer& l : layers) {
      if (l.name.empty()) continue;
      TextStyle t;
      if (l.style == OverlayLayer::Style::kOutline) t.color_bgr = l.color_bgr;
      y += draw_text(bgr, l.name, cv::Point(4, y), t).height + 2;
    }
  }
  if (labels_drawn != nullptr) *labels_drawn = drawn;
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

}  // namespace cornfusion::viz
