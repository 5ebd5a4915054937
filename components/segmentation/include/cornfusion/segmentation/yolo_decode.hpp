// Decoding of a YOLOv8-seg head (Ultralytics layout), independent of how the tensors were computed:
// letterbox geometry, the per-anchor boxes and scores from either the raw per-stride head tensors (DFL) or
// the exporter's decoded output0, confidence threshold + per-class NMS, masks = sigmoid(coeffs · protos)
// cropped to the box. See docs/algorithms/segmentation.md for the equations.
//
// Coordinates: "input" = the square letterboxed network input (pixels, x right, y down); "image" = the
// camera image the letterbox was made from. Boxes are xyxy in continuous pixel coordinates (a pixel (u, v)
// covers [u, u+1) x [v, v+1)).
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace cornfusion::segmentation {

/// Where an image lies in the square network input (Ultralytics LetterBox, centred, auto = false).
struct Letterbox {
  int input_size = 0;    ///< side of the square input [px]
  double gain = 1.0;     ///< input px per image px
  int pad_x = 0;         ///< left padding [input px]
  int pad_y = 0;         ///< top padding [input px]
  int resized_width = 0;   ///< the image's width in the input [input px]
  int resized_height = 0;  ///< the image's height in the input [input px]

  /// The geometry for an image of width x height in an input of side `input_size` (Ultralytics rounding:
  /// new size = round(side * gain), left/top pad = round(slack / 2 - 0.1)).
  /// @pre width, height, input_size > 0.
  static Letterbox of(int width, int height, int input_size);
  /// An input-pixel box mapped to image pixels (not clipped).
  cv::Rect2f to_image(const cv::Rect2f& input_box_xywh) const;
};

/// The letterboxed input (CV_8UC3, same channel order as `image`, padding value 114).
/// @pre image is CV_8UC3 and not empty.
cv::Mat letterbox_image(const cv::Mat& image, const Letterbox& lb);

/// The raw outputs of a YOLOv8-seg head for one image, as OpenCV DNN returns them (NCHW float, N = 1).
struct HeadTensors {
  /// Per stride level (finest first): [1, 4 * reg_max, H, W] box-side distributions (side-major: channel =
  /// side * reg_max + bin, sides l, t, r, b), [1, nc, H, W] class logits, [1, nm, H, W] mask coefficients.
  std::vector<cv::Mat> box, cls, coeff;
  cv::Mat protos;       ///< [1, nm, Hp, Wp] mask prototypes
  int input_size = 0;   ///< side of the square input; stride of level l = input_size / H_l
};

/// The shape of a YOLOv8-seg head.
struct HeadLayout {
  int levels = 0;             ///< stride levels (3 for YOLOv8)
  int reg_max = 0;            ///< bins per box side (16)
  int num_classes = 0;        ///< nc
  int num_coeffs = 0;         ///< nm (32)
  int anchors = 0;            ///< grid cells over all levels
  std::vector<int> strides;   ///< input px per grid cell, per level
};

/// Checks a HeadTensors' shapes and returns its layout.
/// @throws std::invalid_argument naming the tensor whose shape is wrong (not 4-D float with N = 1, a level
/// with mismatching grids or channel counts, box channels not a multiple of 4, a grid that does not divide
/// input_size, no level, prototypes whose count differs from the coefficients').
HeadLayout check_head(const HeadTensors& t);

/// One anchor's prediction, in input pixels.
struct Candidate {
  int anchor = 0;               ///< index over all levels, finest first, row-major within a level
  cv::Rect2f box;               ///< x, y, width, height [input px]
  int class_id = 0;             ///< the best class
  float score = 0.0f;           ///< its sigmoid score
  std::vector<float> coeffs;    ///< nm mask coefficients
};

/// Every anchor whose best class score is > min_score (all anchors for min_score < 0), from the raw head:
/// distance of side k = sum_i softmax(bins_k)_i * i, anchor point = (cell + 0.5), box = (anchor -/+ (l, t) /
/// (r, b)) * stride; score = sigmoid(logit). Ordered by anchor index.
/// @throws std::invalid_argument as check_head().
std::vector<Candidate> decode_raw_head(const HeadTensors& t, float min_score);

/// The same from an exporter's decoded output0 [1, 4 + nc + nm, anchors] (cx, cy, w, h in input px, nc
/// sigmoid scores, nm coefficients) given nm.
/// @throws std::invalid_argument if the shape does not fit (fewer than 4 + 1 + nm rows, not 3-D, N != 1).
std::vector<Candidate> decode_output0(const cv::Mat& output0, int num_coeffs, float min_score);

/// Greedy NMS per class over `candidates`: by score descending (ties: lower anchor first), a candidate is
/// dropped if its IoU with a kept one of the same class is > iou_threshold. At most max_detections kept,
/// best first. Empty input gives an empty result.
std::vector<Candidate> nms_per_class(std::vector<Candidate> candidates, float iou_threshold, int max_detections);

/// Intersection over union of two xywh boxes (0 when both are empty).
float iou(const cv::Rect2f& a, const cv::Rect2f& b);

/// A detection in image pixels.
struct Detection {
  int class_id = 0;
  float score = 0.0f;
  cv::Rect2f box;   ///< x, y, width, height [image px], clipped to the image
  cv::Rect box_px;  ///< the pixels `box` touches (at least 1 x 1, inside the image)
  cv::Mat mask;     ///< CV_8UC1 of box_px's size, 255 = object; empty when masks were not computed
  int anchor = 0;   ///< the candidate's anchor
};

/// `c` mapped to the image of `lb` (width x height) with its mask: m = sigmoid(coeffs · protos) at prototype
/// resolution, sampled bilinearly at the centres of box_px's pixels, > mask_threshold -> 255. The mask is
/// zero outside the box by construction (cropped to the box).
/// @pre protos is [1, nm, Hp, Wp] float with nm == c.coeffs.size(); width, height > 0.
Detection to_detection(const Candidate& c, const cv::Mat& protos, const Letterbox& lb, int width, int height,
                       float mask_threshold, bool with_mask = true);

}  // namespace cornfusion::segmentation
