// Instance pixels as masks: private helpers shared by the stages.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "cornfusion/common/instances.hpp"

namespace cornfusion::leaf_postprocess::detail {

/// A CV_8UC1 mask whose pixel (0, 0) is image pixel `origin`.
struct PlacedMask {
  cv::Mat mask;
  cv::Point origin;
};

/// @throws PostprocessError kBadContour for a non-finite vertex or one beyond kMaxCoordinatePx.
void check_contours(const std::vector<common::Contour>& contours);

/// The image pixels the contours' bounding box covers (clipped to `image`; empty if outside).
cv::Rect contour_bounds(const std::vector<common::Contour>& contours, const cv::Rect& image);

/// Fills the contours (image pixels) into `mask` placed at `origin` with `value` (each contour filled on its own, so they unite; sub-pixel vertices).
void fill_contours(const std::vector<common::Contour>& contours, cv::Mat& mask, cv::Point origin, uint8_t value);

/// The instance's pixels: its mask at its box, or its filled contours over their bounding box (clipped
/// to the image). Empty mask when it has neither.
/// @throws PostprocessError kBadBox, kBadMask, kBadContour.
PlacedMask instance_pixels(const common::Instance& instance, const cv::Size& image);

/// @throws PostprocessError kBadBox unless the image size is > 0.
void check_image_size(const common::InstanceSet& set);

}  // namespace cornfusion::leaf_postprocess::detail
