// corn_msgs/InstanceArray <-> plain OpenCV data: the 2D leaf/stalk instances every recognition stage
// (segmentation, mask post-processing, expansion/merge, overlap check) reads and writes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "corn_msgs/msg/InstanceArray.h"
#include "cornfusion/common/message_error.hpp"

namespace cornfusion::common {

/// The object classes of corn_msgs (ObjectClass_Constants).
enum class ObjectClass : uint8_t { kUnknown = 0, kLeaf = 1, kStalk = 2 };

/// "unknown", "leaf", "stalk".
const char* to_string(ObjectClass c) noexcept;

/// A closed polygon in pixel coordinates of the source image (x right, y down); the last vertex
/// connects to the first (not repeated).
using Contour = std::vector<cv::Point2f>;

/// One leaf or stalk instance in an image.
struct Instance {
  uint32_t id = 0;                      ///< unique within its frame
  ObjectClass object_class = ObjectClass::kUnknown;
  float score = 0.0f;                   ///< 0..1
  cv::Rect box;                         ///< axis-aligned bounding box, pixels, inside the image
  std::vector<Contour> contours;        ///< outer contours (one or more)
  std::vector<uint32_t> fragment_ids;   ///< ids of the raw instances merged into this one (empty = itself)
  cv::Mat mask;                         ///< optional CV_8UC1 mask of `box` (non-zero = inside); empty if absent
};

/// All instances of one camera frame.
struct InstanceSet {
  int image_width = 0;
  int image_height = 0;
  std::string source;                   ///< backend or stage that produced it
  std::vector<Instance> instances;
};

/// The message's instances as plain data (masks copied).
/// @throws MessageError kBadField for an unknown object_class, a box outside the image, a non-finite
/// contour vertex, a contour with fewer than 3 vertices, or a mask that is not mono8 of the box's size
/// (kUnsupportedEncoding / kInconsistentStep / kTruncatedData from to_mat for a malformed mask);
/// kZeroSize when image_width or image_height is 0.
InstanceSet from_msg(const corn_msgs::msg::InstanceArray& msg);

/// The message for `set` with `header` (masks as mono8 Images of the box size; empty masks stay empty).
/// @throws MessageError kBadField for a mask that is not CV_8UC1 of the box's size.
corn_msgs::msg::InstanceArray to_msg(const InstanceSet& set, const std_msgs::msg::Header& header);

}  // namespace cornfusion::common
