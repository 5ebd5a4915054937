#include "cornfusion/leaf_postprocess/leaf_merge.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "cornfusion/leaf_postprocess/error.hpp"
#include "cornfusion/leaf_postprocess/region_cells.hpp"
#include "cornfusion/common/param_validator.hpp"
#include "raster.hpp"

namespace cornfusion::leaf_postprocess {
namespace {

struct UnionFind {
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), std::size_t{0}); }
  std::size_t find(std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void unite(std::size_t a, std::size_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);  // the root is the smallest index
  }
  std::vector<std::size_t> parent;
};

/// Bounding box of a region's rings (float pixels); empty rect for an empty region.
cv::Rect2d bounds(const Region& r) {
  bool any = false;
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  for (const Contour& c : r.rings) {
    for (const cv::Point2f& p : c) {
      if (!any) {
        x0 = x1 = p.x;
        y0 = y1 = p.y;
        any = true;
      }
      x0 = std::min(x0, static_cast<double>(p.x));
      y0 = std::min(y0, static_cast<double>(p.y));
      x1 = std::max(x1, static_cast<double>(p.x));
      y1 = std::max(y1, static_cast<double>(p.y));
    }
  }
  return any ? cv::Rect2d(x0, y0, x1 - x0, y1 - y0) : cv::Rect2d();
}

bool boxes_touch(const cv::Rect2d& a, const cv::Rect2d& b) {
  return a.x <= b.x + b.width && b.x <= a.x + a.width && a.y <= b.y + b.height && b.y <= a.y + a.height;
}

/// The geometry of an instance: its contours, or its mask's outer contours when it has none.
std::vector<Contour> geometry_of(const common::Instance& in, const detail::PlacedMask& px) {
  if (!in.contours.empty() || px.mask.empty()) return in.contours;
  std::vector<std::vector<cv::Point>> raw;
  cv::findContours(px.mask.clone(), raw, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  std::vector<Contour> out;
  for (const auto& r : raw) {
    Contour c;
    for (const cv::Point& p : r) c.emplace_back(static_cast<float>(p.x + px.origin.x), static_cast<float>(p.y + px.origin.y));
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace

void validate(const LeafMergeParams& params) { common::validate_params(params, "LeafMergeParams"); }

ExpansionOptions expansion_options(const LeafMergeParams& p, double radius_px) {
  ExpansionOptions o;
  o.method = p.method == "circles" ? OffsetMethod::kCircles : OffsetMethod::kExactOffset;
  o.radius_px = radius_px;
  o.point_spacing_px = p.point_spacing_px;
  o.arc_tolerance_px = p.arc_tolerance_px;
  o.max_circles = static_cast<std::size_t>(p.max_circles_per_fragment);
  return o;
}

namespace {

constexpr double kCoverCellPx = 2.0;  // cell of the expanded regions' covers [px]

/// The non-zero cells of cv::getStructuringElement(MORPH_ELLIPSE, 2 reach + 1) (the disc cv::dilate
/// would use), as row runs of offsets from its centre: dy, dx0..dx1.
struct KernelRun {
  int dy, dx0, dx1;
};

std::vector<KernelRun> ellipse_runs(int reach) {
  if (reach <= 0) return {{0, 0, 0}};
  const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * reach + 1, 2 * reach + 1));
  std::vector<KernelRun> runs;
  for (int y = 0; y < k.rows; ++y) {
    const uint8_t* row = k.ptr<uint8_t>(y);
    for (int x = 0; x < k.cols; ++x) {
      if (row[x] == 0) continue;
      const int x0 = x;
      while (x + 1 < k.cols && row[x + 1] != 0) ++x;
      runs.push_back({y - reach, x0 - reach, x - reach});
    }
  }
  return runs;
}

/// A placed mask with, per row, the number of its non-zero pixels left of each column (CV_32SC1,
/// rows x (cols + 1)): whether a row run holds a pixel is one subtraction.
struct RowCounts {
  cv::Rect rect;
  cv::Mat counts;
  bool any(int v, int u0, int u1) const {  // image row v, image columns [u0, u1]
    const int y = v - rect.y;
    if (y < 0 || y >= rect.height) return false;
    const int x0 = std::max(u0 - rect.x, 0), x1 = std::min(u1 - rect.x, rect.width - 1);
    if (x0 > x1) return false;
    const int32_t* c = counts.ptr<int32_t>(y);
    return c[x1 + 1] != c[x0];
  }
};

RowCounts row_counts(const detail::PlacedMask& m) {
  RowCounts r{cv::Rect(m.origin, m.mask.size()), cv::Mat(m.mask.rows, m.mask.cols + 1, CV_32SC1)};
  for (int y = 0; y < m.mask.rows; ++y) {
    const uint8_t* src = m.mask.ptr<uint8_t>(y);
    int32_t* c = r.counts.ptr<int32_t>(y);
    c[0] = 0;
    for (int x = 0; x < m.mask.cols; ++x) c[x + 1] = c[x] + (src[x] != 0 ? 1 : 0);
  }
  return r;
}

/// Median valid depth [m] of `a`'s pixels within `runs` (ellipse_runs(reach)) of `b`'s pixels, i.e. under
/// `b`'s mask dilated by that disc (-1 with fewer than 5 samples). Only `a`'s pixels with a valid depth are
/// tested, each against the disc's rows: no raster of the dilation. `z`: scratch.
double depth_near(const detail::PlacedMask& a, const RowCounts& b, int reach, const std::vector<KernelRun>& runs,
                  const DepthFrame& depth, double min_m, double max_m, std::vector<double>& z) {
  const cv::Rect ra(a.origin, a.mask.size()), rb = b.rect;
  const cv::Rect near_b(rb.x - reach, rb.y - reach, rb.width + 2 * reach, rb.height + 2 * reach);
  const cv::Rect roi = ra & near_b & cv::Rect(0, 0, depth.depth_mm.cols, depth.depth_mm.rows);
  if (roi.area() <= 0) return -1.0;
  z.clear();
  for (int v = roi.y; v < roi.y + roi.height; ++v) {
    const uint8_t* am = a.mask.ptr<uint8_t>(v - ra.y) + (roi.x - ra.x);
    const uint16_t* d = depth.depth_mm.ptr<uint16_t>(v) + roi.x;
    for (int k = 0; k < roi.width; ++k) {
      if (am[k] == 0 || d[k] == 0) continue;
      const double m = d[k] * 1e-3;
      if (!(m >= min_m && m <= max_m)) continue;
      const int u = roi.x + k;
      const bool near = std::any_of(runs.begin(), runs.end(),
                                    [&](const KernelRun& r) { return b.any(v + r.dy, u + r.dx0, u + r.dx1); });
      if (near) z.push_back(m);
    }
  }
  if (z.size() < 5) return -1.0;
  std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2), z.end());
  return z[z.size() / 2];
}

/// Whether the two placed masks touch (8-neighbours) or overlap.
bool touching(const detail::PlacedMask& a, const detail::PlacedMask& b) {
  const cv::Rect ra(a.origin, a.mask.size()), rb(b.origin, b.mask.size());
  const cv::Rect grown(ra.x - 1, ra.y - 1, ra.width + 2, ra.height + 2);
  const cv::Rect roi = grown & rb;
  if (roi.area() <= 0) return false;
  for (int v = roi.y; v < roi.y + roi.height; ++v) {
    const uint8_t* bm = b.mask.ptr<uint8_t>(v - rb.y);
    for (int u = roi.x; u < roi.x + roi.width; ++u) {
      if (bm[u - rb.x] == 0) continue;
      for (int dv = -1; dv <= 1; ++dv) {
        const int y = v + dv - ra.y;
        if (y < 0 || y >= ra.height) continue;
        const uint8_t* am = a.mask.ptr<uint8_t>(y);
        for (int du = -1; du <= 1; ++du) {
          const int x = u + du - ra.x;
          if (x >= 0 && x < ra.width && am[x] != 0) return true;
        }
      }
    }
  }
  return false;
}

cv::Rect grown(const cv::Rect& r, int by) { return cv::Rect(r.x - by, r.y - by, r.width + 2 * by, r.height + 2 * by); }

/// Copies the placed mask's pixels into `canvas` (CV_8UC1 zeros) placed at `at`.
void paint(const detail::PlacedMask& m, const cv::Rect& at, cv::Mat& canvas) {
  const cv::Rect src(m.origin, m.mask.size());
  const cv::Rect both = src & at;
  if (both.area() <= 0) return;
  m.mask(both - src.tl()).copyTo(canvas(both - at.tl()));
}

cv::Mat disc(int radius) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

/// The gap the closing would fill between a and b: the pixels of closing(a ∪ b) (disc of radius rc) that are
/// in neither, within ra of a and within rb of b (OpenCV elliptic discs). Counts them, those with a valid
/// depth, those farther than `behind_m`, and their median depth into `c`. `z`: scratch.
void measure_gap(const detail::PlacedMask& a, int ra, const detail::PlacedMask& b, int rb, int rc,
                 const DepthFrame& depth, double behind_m, double min_m, double max_m, std::vector<double>& z,
                 LinkCandidate& c) {
  const cv::Rect image(0, 0, depth.depth_mm.cols, depth.depth_mm.rows);
  const cv::Rect lens = grown(cv::Rect(a.origin, a.mask.size()), ra) & grown(cv::Rect(b.origin, b.mask.size()), rb) & image;
  if (lens.area() <= 0) return;
  const cv::Rect at = grown(lens, std::max({ra, rb, 2 * rc}) + 1);  // every pixel the lens' results depend on
  cv::Mat ma = cv::Mat::zeros(at.size(), CV_8UC1), mb = cv::Mat::zeros(at.size(), CV_8UC1);
  paint(a, at, ma);
  paint(b, at, mb);
  cv::Mat both = ma | mb, closed, da, db;
  cv::morphologyEx(both, closed, cv::MORPH_CLOSE, disc(rc));
  cv::dilate(ma, da, disc(ra));
  cv::dilate(mb, db, disc(rb));
  const cv::Rect in = lens - at.tl();
  z.clear();
  for (int y = in.y; y < in.y + in.height; ++y) {
    const uint8_t *cl = closed.ptr<uint8_t>(y), *bo = both.ptr<uint8_t>(y), *pa = da.ptr<uint8_t>(y),
                  *pb = db.ptr<uint8_t>(y);
    const uint16_t* d = depth.depth_mm.ptr<uint16_t>(y + at.y);
    for (int x = in.x; x < in.x + in.width; ++x) {
      if (cl[x] == 0 || bo[x] != 0 || pa[x] == 0 || pb[x] == 0) continue;
      ++c.gap_px;
      const double m = d[x + at.x] * 1e-3;
      if (d[x + at.x] == 0 || !(m >= min_m && m <= max_m)) continue;
      z.push_back(m);
      if (m > behind_m) ++c.gap_behind_px;
    }
  }
  c.gap_valid_px = z.size();
  if (z.empty()) return;
  std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2), z.end());
  c.gap_median_depth_m = z[z.size() / 2];
}

}  // namespace

LeafMergeResult merge_leaves(const InstanceSet& in, const LeafMergeParams& p, const DepthFrame* depth) {
  validate(p);
  detail::check_image_size(in);
  const bool metric = p.radius_m > 0.0;
  if (metric && depth == nullptr) throw std::invalid_argument("merge_leaves: radius_m > 0 needs a depth frame");
  if (depth != nullptr) validate(*depth, in.image_width, in.image_height);
  const bool gate = p.max_depth_step_m > 0.0 && depth != nullptr;
  const bool inflated = p.outline == "inflated";
  const cv::Size image(in.image_width, in.image_height);
  const std::size_t n = in.instances.size();

  LeafMergeResult result;
  result.instances.image_width = in.image_width;
  result.instances.image_height = in.image_height;
  result.instances.source = in.source;
  result.radius_px.assign(n, 0.0);

  std::vector<detail::PlacedMask> pixels(n);
  std::vector<std::vector<Contour>> geometry(n);
  std::vector<Region> expanded(n);
  std::vector<cv::Rect2d> box(n);
  std::vector<CellCover> cover(n);  // settles most pairs before intersect()
  std::vector<bool> leaf(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    const common::Instance& inst = in.instances[i];
    pixels[i] = detail::instance_pixels(inst, image);  // validates box / mask / contours of every instance
    if (inst.object_class != common::ObjectClass::kLeaf) continue;
    geometry[i] = geometry_of(inst, pixels[i]);
    if (geometry[i].empty()) continue;  // nothing to expand: passes through
    leaf[i] = true;
    ++result.leaf_fragments;
    double r = p.radius_px;
    if (metric) {
      const double z = pixels[i].mask.empty()
                           ? 0.0
                           : median_depth_m(*depth, pixels[i].mask, pixels[i].origin, p.min_depth_m, p.max_depth_m);
      if (z > 0.0) {
        r = std::clamp(depth->fx_px * p.radius_m / z, p.min_radius_px, p.max_radius_px);
      } else {
        ++result.fragments_without_depth;
      }
    }
    result.radius_px[i] = r;
    ExpansionStats stats;
    expanded[i] = expand(geometry[i], expansion_options(p, r), &stats);
    result.spacing_widened += stats.spacing_widened ? 1 : 0;
    box[i] = bounds(expanded[i]);
    cover[i] = cell_cover(expanded[i], kCoverCellPx);
  }

  // The depth rules' per-fragment row counts, and the disc of the last reach asked for.
  const bool gap_rule = p.max_gap_depth_step_m > 0.0 && depth != nullptr;
  const bool need_depth = p.require_contact_depth && depth != nullptr;
  std::vector<RowCounts> counts(gate || gap_rule || need_depth ? n : 0);
  for (std::size_t i = 0; i < counts.size(); ++i) {
    if (leaf[i] && !pixels[i].mask.empty()) counts[i] = row_counts(pixels[i]);
  }
  std::vector<KernelRun> runs;
  int runs_reach = -1;
  std::vector<double> z;  // depth samples, reused

  // Every overlapping pair is decided on its own (a pair already joined through others too: the candidates
  // and counters describe pairs, not clusters).
  UnionFind uf(n);
  using Decision = LinkCandidate::Decision;
  for (std::size_t i = 0; i < n; ++i) {
    if (!leaf[i]) continue;
    for (std::size_t j = i + 1; j < n; ++j) {
      if (!leaf[j] || !boxes_touch(box[i], box[j])) continue;
      const std::optional<bool> settled = overlap_exceeds(cover[i], cover[j], p.min_overlap_px2);
      if (!(settled ? *settled : area_px2(intersect(expanded[i], expanded[j])) > p.min_overlap_px2)) continue;
      LinkCandidate c;
      c.i = i;
      c.j = j;
      const bool masks = !pixels[i].mask.empty() && !pixels[j].mask.empty();
      if (p.keep_touching_apart && masks && touching(pixels[i], pixels[j])) {
        c.decision = Decision::kTouching;
      } else if ((gate || gap_rule || need_depth) && masks) {
        const int reach = static_cast<int>(std::ceil(result.radius_px[i] + result.radius_px[j]));
        if (reach != runs_reach) {
          runs = ellipse_runs(reach);
          runs_reach = reach;
        }
        c.contact_depth_i_m = depth_near(pixels[i], counts[j], reach, runs, *depth, p.min_depth_m, p.max_depth_m, z);
        c.contact_depth_j_m = depth_near(pixels[j], counts[i], reach, runs, *depth, p.min_depth_m, p.max_depth_m, z);
        const double zi = c.contact_depth_i_m, zj = c.contact_depth_j_m;
        if (need_depth && !(zi > 0.0 && zj > 0.0)) {
          c.decision = Decision::kNoContactDepth;
        } else if (gate && zi > 0.0 && zj > 0.0 && std::abs(zi - zj) > p.max_depth_step_m) {
          c.decision = Decision::kDepthStep;
        } else if (gap_rule && std::max(zi, zj) > 0.0) {
          const int ri = static_cast<int>(std::ceil(result.radius_px[i]));
          const int rj = static_cast<int>(std::ceil(result.radius_px[j]));
          measure_gap(pixels[i], ri, pixels[j], rj, std::max(ri, rj), *depth, std::max(zi, zj) + p.max_gap_depth_step_m,
                      p.min_depth_m, p.max_depth_m, z, c);
          const std::size_t behind = c.gap_behind_px + (p.gap_holes_behind ? c.gap_px - c.gap_valid_px : 0);
          const std::size_t all = p.gap_holes_behind ? c.gap_px : c.gap_valid_px;
          if (all >= 5 && static_cast<double>(behind) > p.max_gap_behind_fraction * static_cast<double>(all)) {
            c.decision = Decision::kGapBehind;
          }
        }
      }
      switch (c.decision) {
        case Decision::kLinked: uf.unite(i, j); break;
        case Decision::kTouching: ++result.links_refused_touching; break;
        case Decision::kDepthStep: ++result.links_refused_by_depth; break;
        case Decision::kGapBehind: ++result.links_refused_gap_behind; break;
        case Decision::kNoContactDepth: ++result.links_refused_no_depth; break;
      }
      result.candidates.push_back(c);
    }
  }
  std::vector<std::vector<std::size_t>> members(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (leaf[i]) members[uf.find(i)].push_back(i);
  }

  const cv::Rect full(0, 0, image.width, image.height);
  for (std::size_t i = 0; i < n; ++i) {
    const common::Instance& inst = in.instances[i];
    if (!leaf[i]) {
      result.instances.instances.push_back(inst);
      continue;
    }
    if (uf.find(i) != i) continue;  // emitted with its cluster's first fragment
    const std::vector<std::size_t>& m = members[i];
    if (m.size() == 1 && !inflated) {
      result.instances.instances.push_back(inst);
      continue;
    }
    // The outline.
    Region outline;
    if (inflated) {
      std::vector<Region> parts;
      for (const std::size_t k : m) parts.push_back(expanded[k]);
      outline = unite(parts);
    } else {
      double rc = 0.0;
      for (const std::size_t k : m) rc = std::max(rc, result.radius_px[k]);
      std::vector<Region> parts;
      std::vector<Contour> fragments;
      for (const std::size_t k : m) {
        parts.push_back(result.radius_px[k] == rc ? expanded[k] : expand(geometry[k], expansion_options(p, rc)));
        fragments.insert(fragments.end(), geometry[k].begin(), geometry[k].end());
      }
      outline = unite({region_of(fragments), shrink(unite(parts), rc, p.arc_tolerance_px)});
    }
    common::Instance out;
    out.object_class = common::ObjectClass::kLeaf;
    out.id = inst.id;
    out.score = inst.score;
    std::vector<uint32_t> ids;
    for (const std::size_t k : m) {
      const common::Instance& f = in.instances[k];
      out.id = std::min(out.id, f.id);
      out.score = std::max(out.score, f.score);
      if (f.fragment_ids.empty()) {
        ids.push_back(f.id);
      } else {
        ids.insert(ids.end(), f.fragment_ids.begin(), f.fragment_ids.end());
      }
    }
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    out.fragment_ids = ids;
    out.contours = outer_rings(outline);
    if (out.contours.empty()) {  // degenerate fragments (no area): keep their own geometry
      for (const std::size_t k : m) out.contours.insert(out.contours.end(), geometry[k].begin(), geometry[k].end());
    }
    out.box = detail::contour_bounds(out.contours, full);
    if (out.box.empty()) out.box = cv::Rect(0, 0, 1, 1);
    out.mask = cv::Mat::zeros(out.box.size(), CV_8UC1);
    detail::fill_contours(out.contours, out.mask, out.box.tl(), kGapLabel);
    for (const std::size_t k : m) {
      const common::Instance& f = in.instances[k];
      const uint32_t key = f.fragment_ids.empty() || std::count(f.fragment_ids.begin(), f.fragment_ids.end(), f.id)
                               ? f.id
                               : f.fragment_ids.front();
      const auto at = static_cast<std::size_t>(std::lower_bound(ids.begin(), ids.end(), key) - ids.begin());
      const auto label = static_cast<uint8_t>(std::min<std::size_t>(at + 1, kMaxFragmentLabel));
      const detail::PlacedMask& px = pixels[k];
      if (px.mask.empty()) continue;
      const cv::Rect src(px.origin, px.mask.size());
      const cv::Rect common_rect = src & out.box;
      if (common_rect.empty()) continue;
      cv::Mat dst = out.mask(cv::Rect(common_rect.tl() - out.box.tl(), common_rect.size()));
      const cv::Mat from = px.mask(cv::Rect(common_rect.tl() - px.origin, common_rect.size()));
      dst.setTo(label, from != 0);
    }
    if (m.size() >= 2) ++result.merged_leaves;
    result.instances.instances.push_back(std::move(out));
  }
  return result;
}

}  // namespace cornfusion::leaf_postprocess
