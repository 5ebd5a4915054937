// The Segmenter component's parameters (components/segmentation/component.cpp): both backends' settings and
// the oracle's error model, declared for the runtime (describe()) and convertible to OracleParams. In a header
// so that programs which read a launch file's Segmenter parameters (corn-oracle-sweep, bench_pipeline) build them
// with the same declaration instead of listing the fields again. No runtime include: describe() is a template.
#pragma once

#include <cstdint>
#include <string>

#include "cornfusion/segmentation/oracle.hpp"

namespace cornfusion::segmentation {

struct SegmenterParams {
  std::string backend = "yolov8_onnx";
  // ---- yolov8_onnx --------------------------------------------------------------------------------------
  std::string model_path;
  std::string class_map_file;
  int imgsz = 0;
  double confidence_threshold = 0.25;
  double nms_iou_threshold = 0.45;
  double mask_threshold = 0.5;
  int max_detections = 300;
  std::string head = "auto";
  // ---- both -----------------------------------------------------------------------------------------------
  bool publish_masks = true;
  // ---- oracle ---------------------------------------------------------------------------------------------
  int64_t seed = 1;
  int pair_queue_frames = 8;
  double leaf_fragment_probability = OracleParams{}.leaf_fragment_probability;
  double edge_on_width_px = OracleParams{}.edge_on_width_px;
  int saturation_level = OracleParams{}.saturation_level;
  double stalk_split_probability = OracleParams{}.stalk_split_probability;
  double leaf_occlusion_split_probability = OracleParams{}.leaf_occlusion_split_probability;
  double boundary_jitter_px = OracleParams{}.boundary_jitter_px;
  double jitter_scale_px = OracleParams{}.jitter_scale_px;
  double min_area_px = OracleParams{}.min_area_px;
  double small_area_px = OracleParams{}.small_area_px;
  double small_miss_probability = OracleParams{}.small_miss_probability;
  double miss_probability = OracleParams{}.miss_probability;
  double class_confusion_probability = OracleParams{}.class_confusion_probability;
  double score_mean = OracleParams{}.score_mean;
  double score_sigma = OracleParams{}.score_sigma;

  template <typename B>
  static void describe(B& p) {
    using P = SegmenterParams;
    p.field("backend", &P::backend, "yolov8_onnx (a YOLOv8-seg model) or oracle (ground truth + error model)")
        .choices({"yolov8_onnx", "oracle"});
    p.field("model_path", &P::model_path, "yolov8_onnx: the Ultralytics YOLOv8-seg .onnx export (relative to the working directory)");
    p.field("class_map_file", &P::class_map_file, "yolov8_onnx: YAML mapping model classes to leaf / stalk (config/segmentation/)");
    p.field("imgsz", &P::imgsz, "yolov8_onnx: square network input [px]; 0 = the model's metadata imgsz").range(0, 4096);
    p.field("confidence_threshold", &P::confidence_threshold, "yolov8_onnx: minimum class score (exclusive)").range(0.0, 1.0);
    p.field("nms_iou_threshold", &P::nms_iou_threshold, "yolov8_onnx: per-class NMS IoU above which the weaker box goes")
        .range(0.0, 1.0);
    p.field("mask_threshold", &P::mask_threshold, "yolov8_onnx: mask pixel = sigmoid(coeffs . protos) > this").range(0.0, 1.0);
    p.field("max_detections", &P::max_detections, "yolov8_onnx: detections kept after NMS").range(1, 100000);
    p.field("head", &P::head, "yolov8_onnx: decode the raw per-stride head tensors, the exporter's output0, or auto (raw if found)")
        .choices({"auto", "raw", "decoded"});
    p.field("publish_masks", &P::publish_masks, "attach each instance's mask (mono8, box-sized) to the message");
    p.field("seed", &P::seed, "oracle: seed of the error model (with the frame stamp)").min(0);
    p.field("pair_queue_frames", &P::pair_queue_frames, "oracle: frame stamps waiting for their other images").range(1, 1000);
    p.field("leaf_fragment_probability", &P::leaf_fragment_probability,
            "oracle: a leaf with edge-on or saturated parts breaks there").range(0.0, 1.0);
    p.field("edge_on_width_px", &P::edge_on_width_px,
            "oracle: leaf parts narrower than this (rounded up to an odd count) are edge-on [px]").range(0.0, 100.0);
    p.field("saturation_level", &P::saturation_level, "oracle: every channel >= this = saturated (256 = off)").range(1, 256);
    p.field("stalk_split_probability", &P::stalk_split_probability,
            "oracle: a stalk cut by leaves in front is found as one instance per piece").range(0.0, 1.0);
    p.field("leaf_occlusion_split_probability", &P::leaf_occlusion_split_probability,
            "oracle: an unfragmented leaf cut into pieces by something in front is found as one instance per piece")
        .range(0.0, 1.0);
    p.field("boundary_jitter_px", &P::boundary_jitter_px, "oracle: standard deviation of the boundary displacement [px]")
        .range(0.0, 50.0);
    p.field("jitter_scale_px", &P::jitter_scale_px, "oracle: correlation length of the displacement [px]").greater_than(0.0).max(1000.0);
    p.field("min_area_px", &P::min_area_px, "oracle: pieces smaller are never found (below the mask resolution) [px]").range(0.0, 1e7);
    p.field("small_area_px", &P::small_area_px, "oracle: instances (all their pieces) smaller are missed with small_miss_probability [px]").range(0.0, 1e7);
    p.field("small_miss_probability", &P::small_miss_probability, "oracle: miss probability of a small instance").range(0.0, 1.0);
    p.field("miss_probability", &P::miss_probability, "oracle: miss probability of any instance").range(0.0, 1.0);
    p.field("class_confusion_probability", &P::class_confusion_probability, "oracle: leaf <-> stalk swap probability")
        .range(0.0, 1.0);
    p.field("score_mean", &P::score_mean, "oracle: mean score of a found instance").range(0.0, 1.0);
    p.field("score_sigma", &P::score_sigma, "oracle: standard deviation of the score").range(0.0, 1.0);
    p.check("model_path", [](const P& v) -> std::string {
      return v.backend != "yolov8_onnx" || !v.model_path.empty() ? "" : "backend yolov8_onnx needs a model_path";
    });
    p.check("class_map_file", [](const P& v) -> std::string {
      return v.backend != "yolov8_onnx" || !v.class_map_file.empty() ? "" : "backend yolov8_onnx needs a class_map_file";
    });
  }

  OracleParams oracle() const {
    OracleParams o;
    o.leaf_fragment_probability = leaf_fragment_probability;
    o.edge_on_width_px = edge_on_width_px;
    o.saturation_level = saturation_level;
    o.stalk_split_probability = stalk_split_probability;
    o.leaf_occlusion_split_probability = leaf_occlusion_split_probability;
    o.boundary_jitter_px = boundary_jitter_px;
    o.jitter_scale_px = jitter_scale_px;
    o.min_area_px = min_area_px;
    o.small_area_px = small_area_px;
    o.small_miss_probability = small_miss_probability;
    o.miss_probability = miss_probability;
    o.class_confusion_probability = class_confusion_probability;
    o.score_mean = score_mean;
    o.score_sigma = score_sigma;
    o.masks = publish_masks;
    return o;
  }
};

}  // namespace cornfusion::segmentation
