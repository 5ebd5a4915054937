#include "cornfusion/leaf_postprocess/overlap_check.hpp"

#include <algorithm>
#include <map>

#include <opencv2/imgproc.hpp>

#include "cornfusion/leaf_postprocess/euclidean_cluster.hpp"
#include "cornfusion/leaf_postprocess/leaf_merge.hpp"
#include "cornfusion/common/param_validator.hpp"
#include "raster.hpp"

namespace cornfusion::leaf_postprocess {
namespace {

struct Sample {
  int col = 0, row = 0;  ///< in the instance's mask
  uint8_t label = 0;     ///< mask value
};

/// The fragment ids a label stands for (254: every id from index 253 on).
std::vector<uint32_t> ids_of_label(const std::vector<uint32_t>& ids, uint8_t label) {
  const std::size_t k = static_cast<std::size_t>(label) - 1;
  if (k >= ids.size()) return {};
  if (label < kMaxFragmentLabel) return {ids[k]};
  return {ids.begin() + static_cast<std::ptrdiff_t>(k), ids.end()};
}

Contour footprint_if_degenerate(Contour c) {
  if (c.size() >= 3) return c;
  float x0 = c.front().x, x1 = x0, y0 = c.front().y, y1 = y0;
  for (const cv::Point2f& p : c) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  return {{x0 - 0.5f, y0 - 0.5f}, {x1 + 0.5f, y0 - 0.5f}, {x1 + 0.5f, y1 + 0.5f}, {x0 - 0.5f, y1 + 0.5f}};
}

/// A leaf of `labels` (the group's fragment labels) and of the gap pixels in `gap_mask`, both in the
/// coordinates of `in.mask` at `in.box`.
common::Instance make_leaf(const common::Instance& in, const std::vector<uint8_t>& labels, const cv::Mat& gap_mask,
                           uint32_t id) {
  cv::Mat region = gap_mask.clone();
  std::vector<uint32_t> ids;
  for (const uint8_t l : labels) {
    region.setTo(255, in.mask == l);
    const std::vector<uint32_t> li = ids_of_label(in.fragment_ids, l);
    ids.insert(ids.end(), li.begin(), li.end());
  }
  std::sort(ids.begin(), ids.end());
  common::Instance out;
  out.id = id;
  out.object_class = in.object_class;
  out.score = in.score;
  out.fragment_ids = ids;
  const cv::Rect tight = cv::boundingRect(region);
  out.box = cv::Rect(tight.tl() + in.box.tl(), tight.size());
  const cv::Mat r = region(tight);
  std::vector<std::vector<cv::Point>> raw;
  cv::findContours(r.clone(), raw, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  std::stable_sort(raw.begin(), raw.end(), [](const auto& a, const auto& b) {
    return std::fabs(cv::contourArea(a)) > std::fabs(cv::contourArea(b));
  });
  for (const auto& c : raw) {
    Contour q;
    for (const cv::Point& p : c) q.emplace_back(static_cast<float>(p.x + out.box.x), static_cast<float>(p.y + out.box.y));
    out.contours.push_back(footprint_if_degenerate(std::move(q)));
  }
  // Labels renumbered to the new fragment_ids; the gap stays kGapLabel.
  out.mask = cv::Mat::zeros(r.size(), CV_8UC1);
  out.mask.setTo(kGapLabel, r != 0);
  const cv::Mat src = in.mask(tight);
  for (const uint8_t l : labels) {
    const std::vector<uint32_t> li = ids_of_label(in.fragment_ids, l);
    if (li.empty()) continue;
    const auto at = static_cast<std::size_t>(std::lower_bound(ids.begin(), ids.end(), li.front()) - ids.begin());
    out.mask.setTo(static_cast<uint8_t>(std::min<std::size_t>(at + 1, kMaxFragmentLabel)), src == l);
  }
  return out;
}

}  // namespace

void validate(const OverlapCheckParams& params) { common::validate_params(params, "OverlapCheckParams"); }

OverlapCheckResult check_overlap(const InstanceSet& in, const DepthFrame& depth, const OverlapCheckParams& p) {
  validate(p);
  detail::check_image_size(in);
  validate(depth, in.image_width, in.image_height);
  const cv::Size image(in.image_width, in.image_height);
  OverlapCheckResult result;
  result.instances.image_width = in.image_width;
  result.instances.image_height = in.image_height;
  result.instances.source = in.source;
  const int lo = static_cast<int>(std::ceil(p.min_depth_m * 1000.0));
  const int hi = static_cast<int>(std::floor(std::min(p.max_depth_m * 1000.0, 65535.0)));

  for (const common::Instance& inst : in.instances) {
    detail::instance_pixels(inst, image);  // validates box and mask
    if (inst.object_class != common::ObjectClass::kLeaf || inst.fragment_ids.size() < 2 || inst.mask.empty()) {
      result.instances.instances.push_back(inst);
      continue;
    }
    ++result.checked;
    // Depth points of the outline.
    std::vector<Eigen::Vector3f> points;
    std::vector<Sample> samples;
    for (int r = 0; r < inst.mask.rows; r += p.stride_px) {
      const int v = inst.box.y + r;
      const uint8_t* m = inst.mask.ptr<uint8_t>(r);
      const uint16_t* d = depth.depth_mm.ptr<uint16_t>(v);
      for (int c = 0; c < inst.mask.cols; c += p.stride_px) {
        const int u = inst.box.x + c;
        if (m[c] == 0 || d[u] == 0 || d[u] < lo || d[u] > hi) continue;
        points.push_back(back_project(depth, u, v, d[u] * 1e-3).cast<float>());
        samples.push_back({c, r, m[c]});
      }
    }
    const EuclideanClusters clusters = euclidean_clusters(points, p.cluster_tolerance_m);
    // Fragment points per cluster, and per (fragment label, cluster).
    std::vector<std::size_t> fragment_points(clusters.size.size(), 0);
    std::vector<double> z_sum(clusters.size.size(), 0.0);
    std::map<uint8_t, std::map<int, std::size_t>> votes;
    std::size_t total = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (samples[i].label == kGapLabel) continue;
      const int c = clusters.label[i];
      ++fragment_points[static_cast<std::size_t>(c)];
      z_sum[static_cast<std::size_t>(c)] += static_cast<double>(points[i].z());
      ++votes[samples[i].label][c];
      ++total;
    }
    const double need = std::max(static_cast<double>(p.min_surface_points), p.min_surface_fraction * static_cast<double>(total));
    std::vector<bool> surface(clusters.size.size(), false);
    bool any_surface = false;
    for (std::size_t c = 0; c < surface.size(); ++c) {
      surface[c] = fragment_points[c] > 0 && static_cast<double>(fragment_points[c]) >= need;
      any_surface = any_surface || surface[c];
    }
    if (!any_surface) ++result.without_depth;
    // Fragments to surfaces.
    std::vector<uint8_t> all_labels;
    for (int l = 1; l <= kMaxFragmentLabel; ++l) {
      if (!ids_of_label(inst.fragment_ids, static_cast<uint8_t>(l)).empty() && cv::countNonZero(inst.mask == l) > 0) {
        all_labels.push_back(static_cast<uint8_t>(l));
      }
    }
    std::map<int, std::vector<uint8_t>> groups;  // surface -> labels
    std::vector<uint8_t> unassigned;
    for (const uint8_t l : all_labels) {
      int best = -1;
      std::size_t best_votes = 0;
      for (const auto& [c, nv] : votes[l]) {
        if (!surface[static_cast<std::size_t>(c)]) continue;
        if (nv > best_votes || (nv == best_votes && best >= 0 && fragment_points[static_cast<std::size_t>(c)] >
                                                                  fragment_points[static_cast<std::size_t>(best)])) {
          best = c;
          best_votes = nv;
        }
      }
      (best >= 0 ? groups[best] : unassigned).push_back(l);
    }
    if (groups.size() <= 1) {
      result.instances.instances.push_back(inst);
      continue;
    }
    ++result.split;
    // The primary surface.
    const auto min_id = [&](const std::vector<uint8_t>& labels) {
      uint32_t m = UINT32_MAX;
      for (const uint8_t l : labels) {
        for (const uint32_t id : ids_of_label(inst.fragment_ids, l)) m = std::min(m, id);
      }
      return m;
    };
    std::vector<int> order;
    for (const auto& g : groups) order.push_back(g.first);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      const auto ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b);
      if (fragment_points[ua] != fragment_points[ub]) return fragment_points[ua] > fragment_points[ub];
      const double za = z_sum[ua] / static_cast<double>(fragment_points[ua]);
      const double zb = z_sum[ub] / static_cast<double>(fragment_points[ub]);
      if (za != zb) return za < zb;
      return min_id(groups[a]) < min_id(groups[b]);
    });
    groups[order.front()].insert(groups[order.front()].end(), unassigned.begin(), unassigned.end());
    const int stride = p.stride_px;
    const cv::Mat gap = inst.mask == kGapLabel;
    for (std::size_t k = 0; k < order.size(); ++k) {
      if (k > 0 && p.on_overlap == "keep_primary") {
        ++result.dropped_leaves;
        continue;
      }
      const int c = order[k];
      cv::Mat gm = cv::Mat::zeros(inst.mask.size(), CV_8UC1);
      for (std::size_t i = 0; i < samples.size(); ++i) {
        if (samples[i].label == kGapLabel && clusters.label[i] == c) gm.at<uint8_t>(samples[i].row, samples[i].col) = 255;
      }
      if (stride > 1) cv::dilate(gm, gm, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * stride - 1, 2 * stride - 1)));
      gm &= gap;
      std::vector<uint8_t> labels = groups[c];
      std::sort(labels.begin(), labels.end());
      const uint32_t group_min = min_id(labels);
      bool keeps_id = false;  // the primary keeps the input's id if that is one of its fragments
      for (const uint8_t l : labels) {
        const std::vector<uint32_t> li = ids_of_label(inst.fragment_ids, l);
        keeps_id = keeps_id || (k == 0 && std::count(li.begin(), li.end(), inst.id) > 0);
      }
      result.instances.instances.push_back(make_leaf(inst, labels, gm, keeps_id ? inst.id : group_min));
    }
  }
  return result;
}

}  // namespace cornfusion::leaf_postprocess
