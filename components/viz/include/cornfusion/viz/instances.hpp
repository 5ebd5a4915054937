// Instance-id images as colour pictures: one stable colour per id, hues by object class.
//
// Colours come from a multiplicative (Fibonacci-style, R3 low-discrepancy) hash of the id alone, so
// an id has the same colour in every frame, image and process, and nearby ids (the leaves of one
// plant) get far-apart colours. Classes (the simulator's object_class) pick the colour family:
//   0 soil: dark browns;  1 leaf: yellows to greens;  2 stalk: reds to oranges;
//   any other class, or no class given: any hue, bright.
// Soil is dark (HSV value <= 0.42), leaves and stalks bright (>= 0.55), so classes stay apart even where
// hues meet.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

namespace cornfusion::viz {

/// Class value meaning "not known": instance_color_bgr() then uses every hue.
constexpr int kUnknownClass = -1;

/// The (B, G, R) colour of `instance_id` of class `object_class` (0 soil, 1 leaf, 2 stalk, others or
/// kUnknownClass: any hue). Id 0 (nothing) is black; every other id is not. Negative ids hash as
/// their 32-bit pattern. Deterministic across platforms.
cv::Vec3b instance_color_bgr(int32_t instance_id, int object_class = kUnknownClass);

struct InstanceColorOptions {
  bool boundaries = false;                      ///< draw 1 px lines where the id changes
  cv::Vec3b boundary_bgr{255, 255, 255};        ///< their colour (B, G, R)
};

/// CV_8UC1 mask, 255 where a pixel's right or lower neighbour has another id (so a line 1 px thick
/// on the upper / left side of every change, id 0 included), else 0. Same size as `instance_ids`.
/// @throws std::invalid_argument "instance_boundaries: ..." naming the type unless CV_32SC1.
cv::Mat instance_boundaries(const cv::Mat& instance_ids);

/// Colours an instance-id image (CV_32SC1, 0 = nothing) with instance_color_bgr(id, class), the class
/// read from `object_class` (CV_8UC1, same size) or kUnknownClass when that is empty.
/// @return CV_8UC3, B, G, R, the size of `instance_ids`; empty in, empty out.
/// @throws std::invalid_argument "instance_to_color: ..." naming the type for a non-CV_32SC1 id
///         image or a non-CV_8UC1 class image, or when the sizes differ.
cv::Mat instance_to_color(const cv::Mat& instance_ids, const cv::Mat& object_class = cv::Mat(),
                          const InstanceColorOptions& options = {});

}  // namespace cornfusion::viz
