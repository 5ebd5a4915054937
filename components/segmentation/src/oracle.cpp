#include "cornfusion/segmentation/oracle.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>

#include <opencv2/imgproc.hpp>

#include "cornfusion/segmentation/contours.hpp"
#include "cornfusion/segmentation/errors.hpp"

namespace cornfusion::segmentation {
namespace {

uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

std::string size_of(const cv::Mat& m) { return std::to_string(m.cols) + "x" + std::to_string(m.rows); }

void check_inputs(const cv::Mat& ids, const cv::Mat& cls, const cv::Mat& rgb) {
  using C = SegmentationErrorCode;
  if (ids.empty() || cls.empty() || rgb.empty()) throw SegmentationError(C::kEmptyImage, "oracle: an input image is empty");
  if (ids.type() != CV_32SC1) throw SegmentationError(C::kWrongImageType, "oracle: the instance image must be CV_32SC1 (32SC1)");
  if (cls.type() != CV_8UC1) throw SegmentationError(C::kWrongImageType, "oracle: the class image must be CV_8UC1 (mono8)");
  if (rgb.type() != CV_8UC3) throw SegmentationError(C::kWrongImageType, "oracle: the colour image must be CV_8UC3 (rgb8)");
  if (ids.size() != cls.size() || ids.size() != rgb.size()) {
    throw SegmentationError(C::kSizeMismatch, "oracle: instance image " + size_of(ids) + ", class image " + size_of(cls) +
                                                  ", colour image " + size_of(rgb) + " differ in size");
  }
}

struct Truth {
  uint8_t object_class = 0;
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // inclusive pixel bounds
};

/// A smooth random field over `size` with standard deviation `sigma` and correlation length `scale_px`.
cv::Mat smooth_noise(cv::Size size, double sigma, double scale_px, std::mt19937_64& rng) {
  const int gw = std::max(2, static_cast<int>(std::ceil(size.width / scale_px)) + 2);
  const int gh = std::max(2, static_cast<int>(std::ceil(size.height / scale_px)) + 2);
  std::normal_distribution<float> n01(0.0f, 1.0f);
  cv::Mat grid(gh, gw, CV_32F);
  for (int y = 0; y < gh; ++y) {
    for (int x = 0; x < gw; ++x) grid.at<float>(y, x) = n01(rng);
  }
  cv::Mat field;
  cv::resize(grid, field, size, 0.0, 0.0, cv::INTER_CUBIC);
  cv::Scalar mean, stddev;
  cv::meanStdDev(field, mean, stddev);
  if (stddev[0] > 1e-9) field = (field - mean[0]) * (sigma / stddev[0]);
  return field;
}

/// The mask with its boundary moved by `field` px (positive = outwards), via the signed distance to it.
cv::Mat jitter(const cv::Mat& mask, const cv::Mat& field) {
  cv::Mat inside, outside, inv;
  cv::distanceTransform(mask, inside, cv::DIST_L2, cv::DIST_MASK_3);  // 3x3 chamfer: within 5 % of Euclidean
  cv::bitwise_not(mask, inv);
  cv::distanceTransform(inv, outside, cv::DIST_L2, cv::DIST_MASK_3);
  cv::Mat out(mask.size(), CV_8UC1);
  for (int y = 0; y < mask.rows; ++y) {
    const uint8_t* m = mask.ptr<uint8_t>(y);
    const float* di = inside.ptr<float>(y);
    const float* dout = outside.ptr<float>(y);
    const float* n = field.ptr<float>(y);
    uint8_t* o = out.ptr<uint8_t>(y);
    for (int x = 0; x < mask.cols; ++x) {
      // Signed distance to the boundary between pixel centres: d - 0.5 inside, -(d - 0.5) outside.
      const float sd = m[x] ? di[x] - 0.5f : 0.5f - dout[x];
      o[x] = sd + n[x] > 0.0f ? 255 : 0;
    }
  }
  return out;
}

}  // namespace

uint32_t oracle_instance_id(uint32_t truth_id, uint32_t piece) {
  if (truth_id < (1u << 24) && piece < 256u) return truth_id * 256u + piece;
  return 0xFFFFFFFFu - (splitmix64((static_cast<uint64_t>(truth_id) << 8) ^ piece) & 0xFFFFu);
}

OracleResult oracle_segment(const cv::Mat& ids, const cv::Mat& cls, const cv::Mat& rgb, const OracleParams& p,
                            uint64_t seed, int64_t stamp_ns) {
  check_inputs(ids, cls, rgb);
  OracleResult result;
  result.set.image_width = ids.cols;
  result.set.image_height = ids.rows;
  result.set.source = "oracle";

  // The leaf / stalk instances present, with their bounds, by id.
  std::map<uint32_t, Truth> truth;
  for (int y = 0; y < ids.rows; ++y) {
    const int32_t* id = ids.ptr<int32_t>(y);
    const uint8_t* c = cls.ptr<uint8_t>(y);
    for (int x = 0; x < ids.cols; ++x) {
      if (id[x] <= 0 || (c[x] != 1 && c[x] != 2)) continue;
      auto [it, fresh] = truth.try_emplace(static_cast<uint32_t>(id[x]));
      Truth& t = it->second;
      if (fresh) {
        t = Truth{c[x], x, y, x, y};
      } else {
        t.x0 = std::min(t.x0, x);
        t.x1 = std::max(t.x1, x);
        t.y1 = y;
      }
    }
  }
  result.truth_instances = truth.size();

  const uint64_t frame_seed = splitmix64(splitmix64(seed) ^ static_cast<uint64_t>(stamp_ns));
  const int margin = static_cast<int>(std::ceil(4.0 * p.boundary_jitter_px)) + 2;
  const cv::Rect image(0, 0, ids.cols, ids.rows);
  std::uniform_real_distribution<double> u01(0.0, 1.0);

  for (const auto& [truth_id, t] : truth) {
    std::mt19937_64 rng(splitmix64(frame_seed ^ splitmix64(truth_id)));
    const bool leaf = t.object_class == 1;
    const cv::Rect region = cv::Rect(t.x0 - margin, t.y0 - margin, t.x1 - t.x0 + 1 + 2 * margin,
                                     t.y1 - t.y0 + 1 + 2 * margin) & image;
    cv::Mat mask;  // (an id has one class in the simulator's images: the class of its first pixel is taken)
    cv::compare(ids(region), static_cast<double>(truth_id), mask, cv::CMP_EQ);

    // 1. Leaf fragmentation at edge-on (thin) and saturated parts.
    bool fragmented = false;
    if (leaf && u01(rng) < p.leaf_fragment_probability) {
      cv::Mat cut = cv::Mat::zeros(mask.size(), CV_8UC1);
      // An opening with a disc of k px (odd, so that it is symmetric) removes the parts narrower than k.
      const int k = 2 * static_cast<int>(std::ceil((p.edge_on_width_px - 1.0) / 2.0)) + 1;
      if (k >= 3) {
        cv::Mat thick;
        cv::morphologyEx(mask, thick, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
        cut |= mask & ~thick;
      }
      if (p.saturation_level <= 255) {
        cv::Mat sat;
        const double s = p.saturation_level;
        cv::inRange(rgb(region), cv::Scalar(s, s, s), cv::Scalar(255, 255, 255), sat);
        cut |= sat & mask;
      }
      fragmented = cv::countNonZero(cut) > 0;
      mask &= ~cut;
    }
    // 2. Boundary jitter.
    const cv::Mat before = mask;
    const bool jittered = p.boundary_jitter_px > 0.0 && cv::countNonZero(mask) > 0;
    if (jittered) mask = jitter(mask, smooth_noise(mask.size(), p.boundary_jitter_px, p.jitter_scale_px, rng));
    // 3. Pieces (those below min_area_px are below the mask's resolution and never found), grouped into instances.
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
    std::vector<int> pieces;
    std::vector<bool> real(static_cast<std::size_t>(std::max(n, 1)), !jittered);  // overlaps the mask before jitter
    for (int y = 0; jittered && y < labels.rows; ++y) {
      const int32_t* l = labels.ptr<int32_t>(y);
      const uint8_t* b = before.ptr<uint8_t>(y);
      for (int x = 0; x < labels.cols; ++x) {
        if (l[x] > 0 && b[x]) real[static_cast<std::size_t>(l[x])] = true;
      }
    }
    for (int i = 1; i < n; ++i) {
      if (!real[static_cast<std::size_t>(i)]) continue;  // an island the jitter made beside the object
      if (stats.at<int>(i, cv::CC_STAT_AREA) < p.min_area_px) {
        ++result.missed;
      } else {
        pieces.push_back(i);
      }
    }
    if (pieces.empty()) continue;
    std::vector<std::vector<int>> groups;
    const bool split = (leaf && fragmented) || pieces.size() == 1 ||
                       u01(rng) < (leaf ? p.leaf_occlusion_split_probability : p.stalk_split_probability);
    if (split) {
      for (int i : pieces) groups.push_back({i});
    } else {
      groups.push_back(pieces);
    }
    if (leaf && groups.size() > 1) ++result.fragmented;
    // 4. Misses, per instance (a detection is found or not as a whole), by its total area.
    std::vector<std::vector<int>> found;
    for (auto& g : groups) {
      double area = 0.0;
      for (int i : g) area += stats.at<int>(i, cv::CC_STAT_AREA);
      const double r_small = u01(rng), r_any = u01(rng);
      if ((area < p.small_area_px && r_small < p.small_miss_probability) || r_any < p.miss_probability) {
        result.missed += g.size();
      } else {
        found.push_back(std::move(g));
      }
    }
    groups = std::move(found);
    // 5. class confusion, 6. score; the instance.
    std::normal_distribution<double> score(p.score_mean, p.score_sigma);
    uint32_t piece = 0;
    const auto bounds_of = [&stats](int i) {
      return cv::Rect(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                      stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    };
    for (const auto& g : groups) {
      cv::Rect bounds;
      for (int i : g) bounds = bounds.empty() ? bounds_of(i) : (bounds | bounds_of(i));
      cv::Mat crop = cv::Mat::zeros(bounds.size(), CV_8UC1);  // the group's pieces, in its bounds
      for (int i : g) {
        const cv::Rect b = bounds_of(i);
        crop(b - bounds.tl()).setTo(255, labels(b) == i);
      }
      common::Instance in;
      const bool confused = u01(rng) < p.class_confusion_probability;
      in.object_class = (leaf != confused) ? common::ObjectClass::kLeaf : common::ObjectClass::kStalk;
      in.score = static_cast<float>(std::clamp(score(rng), 0.05, 1.0));
      in.box = bounds + region.tl();
      in.contours = outer_contours(crop, in.box.tl());
      if (in.contours.empty()) continue;  // a piece thinner than a pixel everywhere
      if (p.masks) in.mask = crop;
      in.id = oracle_instance_id(truth_id, piece++);
      result.set.instances.push_back(std::move(in));
      result.truth_ids.push_back(truth_id);
    }
  }
  return result;
}

}  // namespace cornfusion::segmentation
