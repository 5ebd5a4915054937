#include "cornfusion/evaluation/icp.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace cornfusion::evaluation {

void validate(const IcpParams& p) {
  if (p.min_visible_px < 1) throw std::invalid_argument("IcpParams.min_visible_px must be >= 1");
  if (!(p.min_coverage > 0.0 && p.min_coverage <= 1.0))
    throw std::invalid_argument("IcpParams.min_coverage must be in (0, 1], got " + std::to_string(p.min_coverage));
  if (!(p.min_iou > 0.0 && p.min_iou <= 1.0))
    throw std::invalid_argument("IcpParams.min_iou must be in (0, 1], got " + std::to_string(p.min_iou));
  if (p.boundary_tolerance_px < 0 || p.boundary_tolerance_px > 50)
    throw std::invalid_argument("IcpParams.boundary_tolerance_px must be in [0, 50], got " +
                                std::to_string(p.boundary_tolerance_px));
}

namespace {

/// The instance's region as a full-image CV_8UC1 mask (255 inside).
cv::Mat region_of(const common::Instance& in, cv::Size size) {
  cv::Mat m = cv::Mat::zeros(size, CV_8UC1);
  if (!in.mask.empty()) {
    const cv::Rect r = in.box & cv::Rect(0, 0, size.width, size.height);
    if (r.area() > 0 && in.mask.cols == in.box.width && in.mask.rows == in.box.height) {
      const cv::Mat src = in.mask(cv::Rect(r.x - in.box.x, r.y - in.box.y, r.width, r.height));
      cv::Mat dst = m(r);
      dst.setTo(255, src != 0);
    }
    return m;
  }
  for (const auto& c : in.contours) {  // one at a time: the union of the contours
    std::vector<cv::Point> p;
    p.reserve(c.size());
    for (const auto& q : c) p.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
    const std::vector<std::vector<cv::Point>> one{std::move(p)};
    cv::fillPoly(m, one, cv::Scalar(255));
  }
  return m;
}

}  // namespace

std::vector<LeafRecognition> recognise_leaves(const cv::Mat& truth_ids, const cv::Mat& truth_class,
                                              const common::InstanceSet& predicted, const IcpParams& params) {
  validate(params);
  if (truth_ids.type() != CV_32SC1) throw std::invalid_argument("recognise_leaves: truth_ids must be CV_32SC1");
  if (truth_class.type() != CV_8UC1) throw std::invalid_argument("recognise_leaves: truth_class must be CV_8UC1");
  if (truth_ids.size() != truth_class.size())
    throw std::invalid_argument("recognise_leaves: truth_ids and truth_class differ in size");
  if (predicted.image_width != truth_ids.cols || predicted.image_height != truth_ids.rows) {
    throw std::invalid_argument("recognise_leaves: predictions are for a " + std::to_string(predicted.image_width) + "x" +
                                std::to_string(predicted.image_height) + " image, truth is " +
                                std::to_string(truth_ids.cols) + "x" + std::to_string(truth_ids.rows));
  }
  const cv::Size size = truth_ids.size();
  // Truth leaves: pixel counts per id.
  std::map<int32_t, int> visible;
  for (int v = 0; v < size.height; ++v) {
    const auto* id = truth_ids.ptr<int32_t>(v);
    const auto* cls = truth_class.ptr<uint8_t>(v);
    for (int u = 0; u < size.width; ++u) {
      if (cls[u] == static_cast<uint8_t>(common::ObjectClass::kLeaf) && id[u] > 0) ++visible[id[u]];
    }
  }
  std::map<int32_t, std::size_t> slot;  // counted leaves -> index in `out`
  std::vector<LeafRecognition> out;
  for (const auto& [id, px] : visible) {
    if (px < params.min_visible_px) continue;
    slot[id] = out.size();
    LeafRecognition r;
    r.truth_id = static_cast<uint32_t>(id);
    r.visible_px = px;
    out.push_back(r);
  }
  if (out.empty()) return out;
  // Per predicted leaf instance: its area and its overlap with every counted truth leaf.
  for (std::size_t k = 0; k < predicted.instances.size(); ++k) {
    const common::Instance& in = predicted.instances[k];
    if (in.object_class != common::ObjectClass::kLeaf) continue;
    const cv::Mat region = region_of(in, size);
    cv::Mat grown = region;  // shares the pixels only while there is no tolerance
    if (params.boundary_tolerance_px > 0) {
      grown = cv::Mat();
      const int side = 2 * params.boundary_tolerance_px + 1;
      cv::dilate(region, grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(side, side)));
    }
    int area = 0;
    std::map<int32_t, int> inter, covered;
    for (int v = 0; v < size.height; ++v) {
      const auto* m = region.ptr<uint8_t>(v);
      const auto* g = grown.ptr<uint8_t>(v);
      const auto* id = truth_ids.ptr<int32_t>(v);
      for (int u = 0; u < size.width; ++u) {
        if (g[u] == 0) continue;
        const bool counted = slot.count(id[u]) != 0;
        if (counted) ++covered[id[u]];
        if (m[u] == 0) continue;
        ++area;
        if (counted) ++inter[id[u]];
      }
    }
    for (const auto& [id, c] : covered) {
      LeafRecognition& r = out[slot[id]];
      const int n = inter.count(id) != 0 ? inter.at(id) : 0;
      const double coverage = static_cast<double>(c) / r.visible_px;
      const double iou = static_cast<double>(n) / static_cast<double>(area + r.visible_px - n);
      if (coverage >= 0.10) ++r.fragments;
      if (coverage > r.best_coverage) {
        r.best_coverage = coverage;
        r.best_iou = iou;
        r.best_instance = static_cast<int>(k);
      }
      if (coverage >= params.min_coverage && iou >= params.min_iou) r.complete = true;
    }
  }
  return out;
}

void IcpTally::add(const std::vector<LeafRecognition>& frame, int group) {
  auto& g = groups_[group];
  for (const LeafRecognition& r : frame) {
    ++counted_;
    ++g.first;
    if (r.complete) {
      ++complete_;
      ++g.second;
    }
  }
}

double IcpTally::icp_pct() const {
  return counted_ == 0 ? std::numeric_limits<double>::quiet_NaN()
                       : 100.0 * static_cast<double>(complete_) / static_cast<double>(counted_);
}

double IcpTally::icp_pct(int group) const {
  const auto it = groups_.find(group);
  if (it == groups_.end() || it->second.first == 0) return std::numeric_limits<double>::quiet_NaN();
  return 100.0 * static_cast<double>(it->second.second) / static_cast<double>(it->second.first);
}

}  // namespace cornfusion::evaluation
