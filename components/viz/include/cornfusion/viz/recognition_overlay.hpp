// The recognition overlay: the colour image with what the stages found drawn on it — raw instances as
// filled masks, later stages' contours (expanded, merged leaves, stalk clusters) as outlines, and the
// ranged distances as labels. Used by the OverlayPublisher component (sensor_msgs/Image, viewable live in
// Foxglove and recorded) and by the docs' figures.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cornfusion/common/instances.hpp"

namespace cornfusion::viz {

struct OverlayLayer {
  enum class Style { kFilled, kOutline };
  const common::InstanceSet* instances = nullptr;  ///< not owned; must outlive the call
  Style style = Style::kOutline;
  cv::Scalar color_bgr{0, 255, 255};  ///< outline colour (filled layers colour each instance by id and class)
  std::string name;                   ///< legend entry ("" = none)
};

/// A text placed at the instance with `instance_id` in the last layer (above its box).
struct OverlayLabel {
  uint32_t instance_id = 0;
  std::string text;
};

struct OverlayStyle {
  double fill_alpha = 0.40;   ///< filled layers
  int outline_px = 2;
  bool legend = true;         ///< layer names, top left
};

/// The overlay of `rgb8` (CV_8UC3, R, G, B) with the layers drawn in order and the labels; returns a new
/// CV_8UC3 image in R, G, B order. An instance with a mask is filled by its mask, else by its contours.
/// A label whose instance is not in the last layer is not drawn (returned count tells how many were).
/// @throws std::invalid_argument if rgb8 is not CV_8UC3, a layer has no instances, or a layer's image size
///         differs from rgb8's.
cv::Mat recognition_overlay(const cv::Mat& rgb8, const std::vector<OverlayLayer>& layers,
                            const std::vector<OverlayLabel>& labels, const OverlayStyle& style = {},
                            std::size_t* labels_drawn = nullptr);

}  // namespace cornfusion::viz
