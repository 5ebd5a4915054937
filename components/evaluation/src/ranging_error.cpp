#include "cornfusion/evaluation/ranging_error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <unordered_set>

namespace cornfusion::evaluation {

std::vector<RangingMatch> match_ranging(const std::vector<RangedDistances>& measured,
                                        const std::vector<RangedDistances>& truth, std::size_t* unmatched) {
  std::unordered_map<uint32_t, const RangedDistances*> by_id;
  for (const RangedDistances& t : truth) by_id[t.id] = &t;
  std::vector<RangingMatch> out;
  std::size_t missed = 0;
  for (const RangedDistances& m : measured) {
    const auto it = by_id.find(truth_id_of(m.id));
    const bool finite = std::isfinite(m.mean_m) && std::isfinite(m.left_m) && std::isfinite(m.right_m) &&
                        std::isfinite(m.top_m) && std::isfinite(m.bottom_m);
    if (it == by_id.end() || !finite || !std::isfinite(it->second->mean_m)) {
      ++missed;
      continue;
    }
    const RangedDistances& t = *it->second;
    RangingMatch r;
    r.truth_id = t.id;
    r.object_class = t.object_class;
    r.true_mean_m = t.mean_m;
    r.error_mean_m = m.mean_m - t.mean_m;
    r.true_feature_m = {t.left_m, t.right_m, t.top_m, t.bottom_m};
    r.error_feature_m = {m.left_m - t.left_m, m.right_m - t.right_m, m.top_m - t.top_m, m.bottom_m - t.bottom_m};
    r.error_hull_max_m = std::max({std::abs(r.error_feature_m[kLeft]), std::abs(r.error_feature_m[kRight]),
                                   std::abs(r.error_feature_m[kTop]), std::abs(r.error_feature_m[kBottom])});
    out.push_back(r);
  }
  if (unmatched != nullptr) *unmatched = missed;
  return out;
}

std::size_t count_unranged(const std::vector<RangingMatch>& matches, const std::vector<RangedDistances>& truth) {
  std::unordered_set<uint32_t> ranged;
  for (const RangingMatch& m : matches) ranged.insert(m.truth_id);
  std::size_t n = 0;
  for (const RangedDistances& t : truth) {
    if (std::isfinite(t.mean_m) && !ranged.count(t.id)) ++n;
  }
  return n;
}

double RangingTally::Cell::mean_abs_error_m() const {
  return n == 0 ? std::numeric_limits<double>::quiet_NaN() : abs_mean_sum_m / static_cast<double>(n);
}

void RangingTally::add(const std::vector<RangingMatch>& matches, int group) {
  for (const RangingMatch& m : matches) {
    for (Cell* c : {&all_, m.true_mean_m < split_m_ ? &below_ : &beyond_, &groups_[group]}) {
      ++c->n;
      c->abs_mean_sum_m += std::abs(m.error_mean_m);
      c->hull_max_m = std::max(c->hull_max_m, m.error_hull_max_m);
      c->true_mean_sum_m += m.true_mean_m;
      c->measured_mean_sum_m += m.true_mean_m + m.error_mean_m;
      for (std::size_t f = 0; f < 4; ++f) {
        c->true_feature_sum_m[f] += m.true_feature_m[f];
        c->measured_feature_sum_m[f] += m.true_feature_m[f] + m.error_feature_m[f];
        c->abs_feature_sum_m[f] += std::abs(m.error_feature_m[f]);
      }
    }
  }
}

void ObjectFrameErrors::add(int64_t stamp_ns, const std::vector<RangingMatch>& matches) {
  for (const RangingMatch& m : matches) {
    Entry& e = entries_[{stamp_ns, m.truth_id}];
    e.abs_error_sum_m += std::abs(m.error_mean_m);
    ++e.n;
    e.true_mean_m = m.true_mean_m;
  }
}

CommonSetErrors common_set_errors(const std::vector<const ObjectFrameErrors*>& series, double split_m) {
  CommonSetErrors out;
  out.mean_abs_error_m.assign(series.size(), std::numeric_limits<double>::quiet_NaN());
  if (series.empty() || series.front() == nullptr) return out;
  std::vector<double> sums(series.size(), 0.0);
  for (const auto& [key, first] : series.front()->entries()) {
    if (!(first.true_mean_m >= split_m)) continue;
    bool everywhere = true;
    std::vector<double> per(series.size(), 0.0);
    for (std::size_t k = 0; k < series.size() && everywhere; ++k) {
      const auto& map = series[k]->entries();
      const auto it = map.find(key);
      everywhere = it != map.end() && it->second.n > 0;
      if (everywhere) per[k] = it->second.abs_error_sum_m / static_cast<double>(it->second.n);
    }
    if (!everywhere) continue;
    ++out.object_frames;
    for (std::size_t k = 0; k < series.size(); ++k) sums[k] += per[k];
  }
  if (out.object_frames > 0) {
    for (std::size_t k = 0; k < series.size(); ++k) out.mean_abs_error_m[k] = sums[k] / static_cast<double>(out.object_frames);
  }
  return out;
}

}  // namespace cornfusion::evaluation
