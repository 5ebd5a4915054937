// The oracle backend: leaf / stalk instances from the simulator's ground truth, passed through a YOLO-like
// error model, so the post-processing stages can be studied on known truth (DESIGN §5 step 3).
//
// Inputs of one frame: the instance image (CV_32SC1, instance id per pixel, 0 = nothing; soil patches have
// ids too), the class image (CV_8UC1: 0 soil / nothing, 1 leaf, 2 stalk) and the colour image (CV_8UC3 RGB).
// Per truth instance (a leaf or stalk id present in the image), in this order:
//   1. leaf fragmentation: with leaf_fragment_probability, the leaf's parts narrower than edge_on_width_px
//      (rounded up to an odd pixel count; seen edge-on: curled or folded) and its saturated pixels (every
//      channel >= saturation_level) are cut out, which breaks the leaf where they cross it;
//   2. boundary jitter: the mask's boundary moves by a smooth random field of standard deviation
//      boundary_jitter_px and correlation length jitter_scale_px (islands it makes beside the object go);
//   3. pieces: the connected pieces of what is left; pieces below min_area_px are never found (below the mask's
//      resolution); a fragmented leaf's pieces are separate instances; an unfragmented leaf seen in several
//      pieces (something in front of it) and a stalk (cut by leaves in front of it) are one instance per piece
//      with leaf_occlusion_split_probability / stalk_split_probability, else one instance with one contour per
//      piece (a YOLO mask is per object, not per visible part);
//   4. misses, per instance (a detection is found or not as a whole): an instance whose pieces total below
//      small_area_px is missed with small_miss_probability, any instance with miss_probability;
//   5. class confusion: leaf <-> stalk with class_confusion_probability;
//   6. score: normal(score_mean, score_sigma) clamped to [0.05, 1].
// Randomness: one stream per (seed, frame stamp, truth id), so a frame is reproducible on its own and one
// instance's draws do not depend on the others.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "cornfusion/common/instances.hpp"

namespace cornfusion::segmentation {

struct OracleParams {
  double leaf_fragment_probability = 0.15;  ///< a leaf with edge-on / saturated parts breaks there
  double edge_on_width_px = 5.0;            ///< leaf parts narrower than this (odd) are "edge-on" [px]
  int saturation_level = 250;               ///< a pixel with every channel >= this is saturated (256 = off)
  double stalk_split_probability = 0.7;     ///< a stalk cut into pieces by leaves is found as one per piece
  double leaf_occlusion_split_probability = 0.1;  ///< an unfragmented leaf cut by an occluder: one per piece
  double boundary_jitter_px = 1.0;          ///< standard deviation of the boundary displacement [px]
  double jitter_scale_px = 8.0;             ///< correlation length of the displacement [px]
  double min_area_px = 20.0;                ///< pieces smaller than this are never found (mask resolution) [px]
  double small_area_px = 150.0;             ///< instances smaller than this are missed with small_miss_probability [px]
  double small_miss_probability = 0.5;      ///< miss probability of a small instance
  double miss_probability = 0.02;           ///< miss probability of any instance
  double class_confusion_probability = 0.02;  ///< a found instance gets the other class
  double score_mean = 0.85;                 ///< mean confidence of a found instance
  double score_sigma = 0.08;                ///< its standard deviation
  bool masks = true;                        ///< attach each instance's mask (cropped to its box)
};

/// The oracle's instances and where each came from.
struct OracleResult {
  common::InstanceSet set;                  ///< source "oracle"; instance ids: see oracle_instance_id()
  std::vector<uint32_t> truth_ids;          ///< per instance of `set`: the truth instance id it came from
  std::size_t truth_instances = 0;          ///< leaf / stalk truth instances in the image
  std::size_t missed = 0;                   ///< pieces dropped by the miss model (too small, or in a missed instance)
  std::size_t fragmented = 0;               ///< leaves that broke into several instances
};

/// The id of the `piece`-th output instance of truth instance `truth_id` (piece 0..255): truth_id * 256 + piece,
/// so that truth_id = id / 256 can be recovered from a published message. Truth ids >= 2^24 do not fit: those
/// instances get ids counting down from 0xFFFFFFFF instead (the simulator's ids are far below).
uint32_t oracle_instance_id(uint32_t truth_id, uint32_t piece);

/// The error model above over one frame. `stamp_ns` and `seed` select the random streams.
/// An image without leaves or stalks gives an empty set.
/// @throws SegmentationError kEmptyImage (an empty image), kWrongImageType (instance image not CV_32SC1,
/// class image not CV_8UC1, colour not CV_8UC3), kSizeMismatch (the three differ in size).
OracleResult oracle_segment(const cv::Mat& instance_image, const cv::Mat& class_image, const cv::Mat& color_rgb,
                            const OracleParams& params, uint64_t seed, int64_t stamp_ns);

}  // namespace cornfusion::segmentation
