// The yolov8_onnx backend: an Ultralytics YOLOv8-seg ONNX export run through OpenCV DNN, decoded in C++.
//
// OpenCV 4.6 cannot run the exporter's box-decoding head (../shared/data/yolov8n-seg/README.md), so by
// default the network is asked only for the raw per-stride head tensors (the last convolutions of
// /model.N/cv2.i, cv3.i, cv4.i) and the prototypes (the last /model.N/proto layer): OpenCV computes the
// layers up to those and never reaches the failing head, and the stock export needs no preparation.
// decode_raw_head() does what the head would (DFL, anchors, strides). A model whose decoded output0 OpenCV
// can run may use it instead (head = "decoded").
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "cornfusion/common/instances.hpp"
#include "cornfusion/segmentation/yolo_decode.hpp"

namespace cornfusion::segmentation {

struct YoloOptions {
  std::string model_path;               ///< the .onnx file
  int imgsz = 0;                        ///< square network input [px]; 0 = the model's metadata imgsz, else 640
  float confidence_threshold = 0.25f;   ///< a detection's best class score must exceed this
  float nms_iou_threshold = 0.45f;      ///< per-class NMS drops a box overlapping a better one by more
  float mask_threshold = 0.5f;          ///< mask pixel = sigmoid(coeffs · protos) > this
  int max_detections = 300;             ///< kept after NMS, best first
  std::string head = "auto";            ///< "raw" (per-stride tensors), "decoded" (output0), "auto" (raw if found)
  std::vector<std::string> class_names; ///< the model's classes if its ONNX metadata has no "names"
  bool masks = true;                    ///< compute masks (contours need them)
};

/// Wall times of one detect() call [ms].
struct YoloTimings {
  double preprocess_ms = 0.0;  ///< letterbox + blob
  double forward_ms = 0.0;     ///< OpenCV DNN forward
  double decode_ms = 0.0;      ///< boxes, threshold, NMS, masks
};

struct YoloOutput {
  std::vector<Detection> detections;  ///< best first, in image pixels, masks cropped to their boxes
  YoloTimings timings;
};

class YoloSegmenter {
 public:
  /// Loads the model and checks it with one forward pass on a grey input.
  /// @throws SegmentationError kModelFile (missing / unreadable / not loadable by OpenCV), kModelLayout (no
  /// YOLOv8-seg head of the requested kind, class count differing from its names, no names at all and
  /// none given); std::invalid_argument for a head other than auto / raw / decoded.
  explicit YoloSegmenter(const YoloOptions& options);
  ~YoloSegmenter();
  YoloSegmenter(YoloSegmenter&&) noexcept;
  YoloSegmenter& operator=(YoloSegmenter&&) noexcept;

  /// Detections in `image` (CV_8UC3, RGB as Ultralytics expects; `bgr` = true for BGR images).
  /// No detection above the threshold gives an empty list.
  /// @throws SegmentationError kEmptyImage, kWrongImageType.
  YoloOutput detect(const cv::Mat& image, bool bgr = false);

  /// The raw head tensors for `image` (raw head only; for tests and benchmarks), with the letterbox used.
  /// @throws SegmentationError as detect(), kModelLayout when the model runs with head = "decoded".
  HeadTensors forward_raw(const cv::Mat& image, Letterbox* letterbox = nullptr, bool bgr = false);
  /// Outputs of arbitrary layers (by OpenCV layer name) for `image` (tests compare against the graph's own decoding).
  std::vector<cv::Mat> forward_layers(const cv::Mat& image, const std::vector<std::string>& layer_names, bool bgr = false);

  const std::vector<std::string>& class_names() const noexcept;
  int input_size() const noexcept;
  bool raw_head() const noexcept;   ///< true when decoding the per-stride tensors
  const HeadLayout& layout() const noexcept;  ///< raw head only (levels = 0 otherwise)
  const std::vector<std::string>& head_layer_names() const noexcept;  ///< the OpenCV layers forwarded

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The InstanceSet of `detections` for an image of width x height: each detection whose model class maps to
/// leaf or stalk (object_class_of[class_id]; kUnknown or out of range = dropped) becomes an instance with
/// id 1, 2, ... in order, its score, box_px, the outer contours of its mask and (when `keep_masks`) the mask.
/// A detection whose mask has no contour (empty or thinner than a pixel) is dropped; `dropped_empty` (if not
/// null) counts them.
common::InstanceSet to_instance_set(const std::vector<Detection>& detections,
                                    const std::vector<common::ObjectClass>& object_class_of, int width, int height,
                                    bool keep_masks, std::size_t* dropped_empty = nullptr);

}  // namespace cornfusion::segmentation
