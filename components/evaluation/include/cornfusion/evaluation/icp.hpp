// Leaf ICP ("instance complete percentage", paper 3.1): in how many of the frames a leaf is in view, is it
// recognised completely, as one instance? Computed against the simulator's ground-truth instance image.
//
// Definition (docs/algorithms/evaluation.md). For one frame and one truth leaf L with |L| visible pixels
// (|L| >= min_visible_px; smaller leaves are not counted):
//   a predicted instance P "covers" L by  c(P, L) = |P⁺ ∩ L| / |L|, P⁺ = P dilated by boundary_tolerance_px (a
//   mask boundary a pixel or two off — YOLO's mask resolution is 1/4 of the input — is not a miss, while a
//   fragment gap or a missed part wider than twice the tolerance still is);
//   L is recognised completely as one instance  iff  some predicted leaf instance P has
//     c(P, L) >= min_coverage   (the instance holds almost all of the leaf: fragments fail), and
//     |P ∩ L| / |P ∪ L| >= min_iou   (it is not a blob of several leaves, nor much larger than L; undilated P).
// P's region is the union of its filled contours (vertices rounded to pixels, as cv::fillPoly draws them),
// or its mask where the instance carries one. Truth pixels are those whose instance id is L's id.
//   ICP = (number of (frame, leaf) pairs recognised completely) / (number of (frame, leaf) pairs counted).
// Paper figures: 95.61 % in the lab (13 curl poses), 80.4 % raw → 86.4 % after post-processing in the field.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "cornfusion/common/instances.hpp"

namespace cornfusion::evaluation {

struct IcpParams {
  int min_visible_px = 300;     ///< a truth leaf with fewer visible pixels is not counted (too small to judge)
  double min_coverage = 0.80;   ///< of the truth leaf's pixels inside one predicted instance
  double min_iou = 0.50;        ///< of that instance with the truth leaf
  int boundary_tolerance_px = 2;  ///< predictions are dilated by this for the coverage (0 = exact pixels)
};

/// @throws std::invalid_argument naming the field: min_visible_px < 1, coverage or IoU outside (0, 1],
///         boundary_tolerance_px outside [0, 50].
void validate(const IcpParams& p);

/// How one truth leaf was recognised in one frame.
struct LeafRecognition {
  uint32_t truth_id = 0;
  int visible_px = 0;
  int best_instance = -1;        ///< index into the predictions of the instance with the largest coverage (-1: none)
  double best_coverage = 0.0;    ///< c(P, L) of that instance
  double best_iou = 0.0;         ///< its IoU with L
  int fragments = 0;             ///< predicted leaf instances each holding >= 10 % of L
  bool complete = false;         ///< the definition above
};

/// Every truth leaf of one frame with at least min_visible_px pixels, in increasing id order.
/// `truth_ids`: CV_32SC1 instance ids; `truth_class`: CV_8UC1 object classes (1 = leaf), same size;
/// `predicted`: its image size must equal theirs. Only predicted instances of class leaf are matched.
/// @throws std::invalid_argument on wrong types or sizes, or invalid params.
std::vector<LeafRecognition> recognise_leaves(const cv::Mat& truth_ids, const cv::Mat& truth_class,
                                              const common::InstanceSet& predicted, const IcpParams& params);

/// Running ICP over frames, optionally grouped (e.g. by curl pose or site).
class IcpTally {
 public:
  void add(const std::vector<LeafRecognition>& frame, int group = 0);
  std::size_t counted() const { return counted_; }
  std::size_t complete() const { return complete_; }
  /// complete / counted in percent; NaN when nothing was counted.
  double icp_pct() const;
  /// Per group: {counted, complete}.
  const std::map<int, std::pair<std::size_t, std::size_t>>& groups() const { return groups_; }
  double icp_pct(int group) const;

 private:
  std::size_t counted_ = 0, complete_ = 0;
  std::map<int, std::pair<std::size_t, std::size_t>> groups_;
};

}  // namespace cornfusion::evaluation
