#include "cornfusion/evaluation/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace cornfusion::evaluation {
namespace {

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

constexpr double kDeg = 180.0 / M_PI;

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

void row_markdown(const EvaluationResult& r, std::ostringstream& o) {
  const std::string g = r.group_name.empty() ? "group" : r.group_name;
  if (!r.row_topic.empty()) {
    o << "\n## Row lines (" << r.row_topic << " against the field's rows; docs/algorithms/evaluation.md)\n\n"
      << "Errors = estimate − truth over the valid frames, absolute: lateral offset of the robot from the inter-row "
         "centre line, heading of the row.\n\n| " << g
      << " | frames | valid | lateral mean [cm] | lateral RMS [cm] | lateral max [cm] | heading mean [°] | "
         "heading RMS [°] | heading max [°] | quality |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    auto row = [&](const std::string& name, const RowTally::Cell& c) {
      o << "| " << name << " | " << c.frames << " | " << c.valid << " | " << fixed(100.0 * c.mean_abs_lateral_m(), 1)
        << " | " << fixed(100.0 * c.rms_lateral_m(), 1) << " | "
        << (c.valid > 0 ? fixed(100.0 * c.max_abs_lateral_m, 1) : "–") << " | " << fixed(kDeg * c.mean_abs_heading_rad(), 2)
        << " | " << fixed(kDeg * c.rms_heading_rad(), 2) << " | "
        << (c.valid > 0 ? fixed(kDeg * c.max_abs_heading_rad, 2) : "–") << " | " << fixed(c.mean_quality(), 2) << " |\n";
    };
    for (const auto& [grp, c] : r.rows.groups()) row(std::to_string(grp), c);
    row("**all**", r.rows.all());
  }
  if (!r.track_topic.empty() && r.odometry.all().frames > 0) {
    o << "\n## Tracking odometry (" << r.track_topic << " base_pose against the true pose, aligned at the first "
         "scored frame)\n\n| " << g
      << " | frames | drift mean [cm] | drift max [cm] | last: along [cm] | last: across [cm] | last: yaw [°] | "
         "yaw max [°] |\n|---|---:|---:|---:|---:|---:|---:|---:|\n";
    auto row = [&](const std::string& name, const OdometryTally::Cell& c) {
      o << "| " << name << " | " << c.frames << " | " << fixed(100.0 * c.mean_distance_m(), 1) << " | "
        << fixed(100.0 * c.max_distance_m, 1) << " | " << fixed(100.0 * c.last.along_m, 1) << " | "
        << fixed(100.0 * c.last.across_m, 1) << " | " << fixed(kDeg * c.last.yaw_rad, 2) << " | "
        << fixed(kDeg * c.max_abs_yaw_rad, 2) << " |\n";
    };
    for (const auto& [grp, c] : r.odometry.groups()) row(std::to_string(grp), c);
    row("**all**", r.odometry.all());
  }
}

std::string pct(double v) {
  if (!std::isfinite(v)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f %%", v);
  return buf;
}

std::string ratio(std::size_t k, std::size_t n) {
  if (n == 0) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%zu/%zu (%.1f %%)", k, n, 100.0 * static_cast<double>(k) / static_cast<double>(n));
  return buf;
}

void stalk_markdown(const EvaluationResult& r, std::ostringstream& o) {
  const std::string g = r.group_name.empty() ? "group" : r.group_name;
  o << "\n## Stalk clustering (one output stalk holds all of a plant's stalk instances and no other plant's; "
       "docs/algorithms/evaluation.md)\n\n";
  o << "Per " << g << ": plant-frames clustered.\n\n| " << g;
  for (const StalkSeries& s : r.stalks) o << " | " << s.label << " (" << s.topic << ")";
  o << " | plant-frames |\n|---";
  for (std::size_t k = 0; k < r.stalks.size(); ++k) o << "|---:";
  o << "|---:|\n";
  std::set<int> groups;
  for (const StalkSeries& s : r.stalks) {
    for (const auto& [grp, c] : s.tally.groups()) groups.insert(grp);
  }
  for (int grp : groups) {
    o << "| " << grp;
    std::size_t n = 0;
    for (const StalkSeries& s : r.stalks) {
      const auto it = s.tally.groups().find(grp);
      o << " | " << (it == s.tally.groups().end() ? std::string("–") : ratio(it->second.clustered, it->second.frames));
      if (it != s.tally.groups().end()) n = std::max(n, it->second.frames);
    }
    o << " | " << n << " |\n";
  }
  o << "| **all**";
  std::size_t n_all = 0;
  for (const StalkSeries& s : r.stalks) {
    o << " | **" << ratio(s.tally.all().clustered, s.tally.all().frames) << "**";
    n_all = std::max(n_all, s.tally.all().frames);
  }
  o << " | " << n_all << " |\n\n";
  o << "| figure";
  for (const StalkSeries& s : r.stalks) o << " | " << s.label;
  o << " |\n|---";
  for (std::size_t k = 0; k < r.stalks.size(); ++k) o << "|---:";
  o << "|\n| " << g << "-plants clustered in most of their frames";
  for (const StalkSeries& s : r.stalks) o << " | " << ratio(s.tally.group_plants_clustered_majority(), s.tally.group_plants().size());
  o << " |\n| " << g << "-plants clustered in every frame";
  for (const StalkSeries& s : r.stalks) o << " | " << ratio(s.tally.group_plants_clustered_every_frame(), s.tally.group_plants().size());
  o << " |\n| plants clustered in at least one frame";
  for (const StalkSeries& s : r.stalks) o << " | " << ratio(s.tally.plants_clustered_once(), s.tally.plants().size());
  for (std::size_t k = 1; k < kStalkOutcomes; ++k) {
    o << " |\n| plant-frames " << to_string(static_cast<StalkOutcome>(k));
    for (const StalkSeries& s : r.stalks) o << " | " << s.tally.outcome(static_cast<StalkOutcome>(k));
  }
  o << " |\n| stalk frames scored";
  for (const StalkSeries& s : r.stalks) o << " | " << s.frames;
  o << " |\n| output stalks without a truth stalk instance";
  for (const StalkSeries& s : r.stalks) o << " | " << s.stalks_without_plant_stalk;
  o << " |\n\n";
  const StalkSeries& first = r.stalks.front();
  if (first.tally.plants().size() > 1) {
    o << "Per plant (" << first.label << "): frames clustered";
    if (!r.track_topic.empty()) o << ", track ids";
    o << ".\n\n| plant | clustered | track ids |\n|---:|---:|---|\n";
    for (const auto& [plant, c] : first.tally.plants()) {
      o << "| " << plant << " | " << ratio(c.clustered, c.frames) << " | ";
      const auto ids = r.tracks.ids_of_plant().find(plant);
      if (ids != r.tracks.ids_of_plant().end()) {
        bool comma = false;
        for (uint32_t id : ids->second) {
          o << (comma ? ", " : "") << id;
          comma = true;
        }
      } else {
        o << "–";
      }
      o << " |\n";
    }
    o << "\n";
  }
  if (!r.track_topic.empty()) {
    o << "Track ids (" << r.track_topic << ", " << r.tracks.frames() << " frames): " << r.tracks.plants()
      << " plants tracked, " << r.tracks.plants_with_one_id() << " with one id throughout, " << r.tracks.id_switches()
      << " id switches, " << r.tracks.tracks_over_plants() << " track ids given to more than one plant.\n\n";
  }
  o << "Paper: turntable " << PaperFigures::kStalksTurntableClustered << "/" << PaperFigures::kStalksTurntableTotal
    << " positions (95.8 %); field " << PaperFigures::kStalksFieldClustered << "/" << PaperFigures::kStalksFieldTotal
    << " plants.\n";
}

/// The ranging series' errors on the object-frames every one of them ranged.
CommonSetErrors common_errors(const EvaluationResult& r) {
  std::vector<const ObjectFrameErrors*> series;
  for (const RangingSeries& s : r.ranging) series.push_back(&s.object_frames);
  return common_set_errors(series);
}

}  // namespace

std::string summary_json(const EvaluationResult& r) {
  nlohmann::json j;
  j["scenario"] = r.scenario;
  j["frames_evaluated"] = r.frames_evaluated;
  j["frames_incomplete"] = r.frames_incomplete;
  for (const IcpSeries& s : r.icp) {
    j["icp_" + s.label + "_pct"] = number_or_null(s.tally.icp_pct());
    j["icp_" + s.label + "_counted"] = s.tally.counted();
  }
  for (const RangingSeries& s : r.ranging) {
    const auto& t = s.tally;
    j["range_err_cm"][s.label] = {{"below_30cm", number_or_null(100.0 * t.below().mean_abs_error_m())},
                                  {"beyond_30cm", number_or_null(100.0 * t.beyond().mean_abs_error_m())},
                                  {"all", number_or_null(100.0 * t.all().mean_abs_error_m())}};
    auto hull = [](const RangingTally::Cell& c) { return c.n == 0 ? nlohmann::json(nullptr) : nlohmann::json(100.0 * c.hull_max_m); };
    j["hull_err_max_cm"][s.label] = {{"below_30cm", hull(t.below())}, {"beyond_30cm", hull(t.beyond())}, {"all", hull(t.all())}};
    j["range_objects"][s.label] = t.all().n;
    std::size_t unranged = 0;
    for (const auto& [g, n] : s.unranged) unranged += n;
    j["range_unranged"][s.label] = unranged;
  }
  if (!r.ranging.empty()) {
    const CommonSetErrors common = common_errors(r);
    j["range_err_common_cm"]["object_frames"] = common.object_frames;
    for (std::size_t k = 0; k < r.ranging.size(); ++k) {
      j["range_err_common_cm"]["beyond_30cm"][r.ranging[k].label] = number_or_null(100.0 * common.mean_abs_error_m[k]);
    }
  }
  for (const StalkSeries& s : r.stalks) {
    const StalkTally& t = s.tally;
    j["stalks_clustered"][s.label] = t.all().clustered;
    j["stalks_total"][s.label] = t.all().frames;
    nlohmann::json outcomes;
    for (std::size_t o = 0; o < kStalkOutcomes; ++o) {
      outcomes[to_string(static_cast<StalkOutcome>(o))] = t.outcome(static_cast<StalkOutcome>(o));
    }
    j["stalk_outcomes"][s.label] = outcomes;
    j["stalk_groups_clustered"][s.label] = t.group_plants_clustered_majority();
    j["stalk_groups_clustered_every_frame"][s.label] = t.group_plants_clustered_every_frame();
    j["stalk_groups_total"][s.label] = t.group_plants().size();
    j["stalk_plants_clustered"][s.label] = t.plants_clustered_once();
    j["stalk_plants_total"][s.label] = t.plants().size();
  }
  if (!r.track_topic.empty()) {
    j["stalk_tracks"] = {{"frames", r.tracks.frames()},
                         {"plants", r.tracks.plants()},
                         {"plants_with_one_id", r.tracks.plants_with_one_id()},
                         {"id_switches", r.tracks.id_switches()},
                         {"tracks_over_plants", r.tracks.tracks_over_plants()}};
  }
  if (!r.track_topic.empty()) {
    const OdometryTally::Cell& c = r.odometry.all();
    const bool any = c.frames > 0;
    j["odometry_drift"] = {{"frames", c.frames},
                           {"max_m", any ? nlohmann::json(c.max_distance_m) : nlohmann::json(nullptr)},
                           {"mean_m", number_or_null(c.mean_distance_m())},
                           {"final_m", any ? nlohmann::json(c.last.distance_m) : nlohmann::json(nullptr)},
                           {"final_along_m", any ? nlohmann::json(c.last.along_m) : nlohmann::json(nullptr)},
                           {"final_across_m", any ? nlohmann::json(c.last.across_m) : nlohmann::json(nullptr)},
                           {"max_yaw_deg", any ? nlohmann::json(c.max_abs_yaw_rad * kDeg) : nlohmann::json(nullptr)},
                           {"final_yaw_deg", any ? nlohmann::json(c.last.yaw_rad * kDeg) : nlohmann::json(nullptr)}};
  }
  if (!r.row_topic.empty()) {
    const RowTally::Cell& c = r.rows.all();
    const bool any = c.valid > 0;
    j["row_lines"] = {{"frames", c.frames},
                      {"valid", c.valid},
                      {"lateral_err_mean_cm", number_or_null(100.0 * c.mean_abs_lateral_m())},
                      {"lateral_err_rms_cm", number_or_null(100.0 * c.rms_lateral_m())},
                      {"lateral_err_max_cm", any ? nlohmann::json(100.0 * c.max_abs_lateral_m) : nlohmann::json(nullptr)},
                      {"heading_err_mean_deg", number_or_null(kDeg * c.mean_abs_heading_rad())},
                      {"heading_err_rms_deg", number_or_null(kDeg * c.rms_heading_rad())},
                      {"heading_err_max_deg", any ? nlohmann::json(kDeg * c.max_abs_heading_rad) : nlohmann::json(nullptr)},
                      {"quality_mean", number_or_null(c.mean_quality())}};
  }
  j["paper"] = {{"range_err_lab_beyond_30cm_cm", {{"fused", PaperFigures::kRangeErrLabFusedCm},
                                                  {"lidar", PaperFigures::kRangeErrLabLidarCm},
                                                  {"depth", PaperFigures::kRangeErrLabDepthCm}}},
                {"icp_lab_pct", PaperFigures::kIcpLabPct},
                {"icp_lab_max_pct", PaperFigures::kIcpLabMaxPct},
                {"icp_field_raw_pct", PaperFigures::kIcpFieldRawPct},
                {"icp_field_post_pct", PaperFigures::kIcpFieldPostPct},
                {"stalks_turntable_clustered", PaperFigures::kStalksTurntableClustered},
                {"stalks_turntable_total", PaperFigures::kStalksTurntableTotal},
                {"stalks_field_clustered", PaperFigures::kStalksFieldClustered},
                {"stalks_field_total", PaperFigures::kStalksFieldTotal}};
  return j.dump(2) + "\n";
}

std::string report_markdown(const EvaluationResult& r) {
  std::ostringstream o;
  o << "# Evaluation: " << r.scenario << "\n\n";
  o << "Camera frames evaluated: " << r.frames_evaluated;
  if (r.frames_incomplete > 0) o << " (" << r.frames_incomplete << " more with an input missing, not evaluated)";
  o << "\n\n";
  if (!r.icp.empty()) {
    o << "## Leaf ICP (complete as one instance; definition in docs/algorithms/evaluation.md)\n\n";
    std::set<int> groups;
    for (const IcpSeries& s : r.icp) {
      for (const auto& [g, counts] : s.tally.groups()) groups.insert(g);
    }
    o << "| " << (r.group_name.empty() ? "group" : r.group_name);
    for (const IcpSeries& s : r.icp) o << " | " << s.label << " (" << s.topic << ")";
    o << " | leaf-frames |\n|---";
    for (std::size_t k = 0; k < r.icp.size(); ++k) o << "|---:";
    o << "|---:|\n";
    if (!r.group_name.empty()) {
      for (int g : groups) {
        o << "| " << g;
        std::size_t n = 0;
        for (const IcpSeries& s : r.icp) {
          o << " | " << pct(s.tally.icp_pct(g));
          const auto it = s.tally.groups().find(g);
          if (it != s.tally.groups().end()) n = it->second.first;
        }
        o << " | " << n << " |\n";
      }
    }
    o << "| **all**";
    for (const IcpSeries& s : r.icp) o << " | **" << pct(s.tally.icp_pct()) << "**";
    o << " | " << (r.icp.empty() ? 0 : r.icp.front().tally.counted()) << " |\n\n";
    o << "Paper: lab leaf curl " << PaperFigures::kIcpLabPct << " % average (" << PaperFigures::kIcpLabMaxPct
      << " % max); field " << PaperFigures::kIcpFieldRawPct << " % raw → " << PaperFigures::kIcpFieldPostPct
      << " % after post-processing.\n";
  }
  if (!r.ranging.empty()) {
    o << "\n## Ranging: mean distance per group (truth vs measured), mean absolute error\n\n";
    o << "| " << (r.group_name.empty() ? "group" : r.group_name) << " | truth [cm]";
    for (const RangingSeries& s : r.ranging) o << " | " << s.label << " [cm] | err [cm]";
    o << " | objects |\n|---|---:";
    for (std::size_t k = 0; k < r.ranging.size(); ++k) o << "|---:|---:";
    o << "|---:|\n";
    std::set<int> groups;
    for (const RangingSeries& s : r.ranging) {
      for (const auto& [g, c] : s.tally.groups()) groups.insert(g);
    }
    auto cm = [](double m) {
      if (!std::isfinite(m)) return std::string("–");
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.2f", 100.0 * m);
      return std::string(buf);
    };
    for (int g : groups) {
      const RangingTally::Cell* first = nullptr;
      for (const RangingSeries& s : r.ranging) {
        const auto it = s.tally.groups().find(g);
        if (it != s.tally.groups().end() && first == nullptr) first = &it->second;
      }
      o << "| " << g << " | " << (first ? cm(first->true_mean_sum_m / static_cast<double>(first->n)) : "–");
      for (const RangingSeries& s : r.ranging) {
        const auto it = s.tally.groups().find(g);
        if (it == s.tally.groups().end()) {
          o << " | – | –";
        } else {
          o << " | " << cm(it->second.measured_mean_sum_m / static_cast<double>(it->second.n)) << " | "
            << cm(it->second.mean_abs_error_m());
        }
      }
      o << " | " << (first ? first->n : 0) << " |\n";
    }
    o << "\n| split | " ;
    for (const RangingSeries& s : r.ranging) o << s.label << " err [cm] | " << s.label << " hull max [cm] | ";
    o << "\n|---|";
    for (std::size_t k = 0; k < r.ranging.size(); ++k) o << "---:|---:|";
    o << "\n";
    for (int split = 0; split < 2; ++split) {
      o << "| " << (split == 0 ? "below 30 cm" : "beyond 30 cm") << " | ";
      for (const RangingSeries& s : r.ranging) {
        const auto& c = split == 0 ? s.tally.below() : s.tally.beyond();
        o << cm(c.mean_abs_error_m()) << " | " << (c.n == 0 ? std::string("–") : cm(c.hull_max_m)) << " | ";
      }
      o << "\n";
    }
    const CommonSetErrors common = common_errors(r);
    o << "\nOn the " << common.object_frames << " object-frames beyond 30 cm that every series ranged (the series range "
      << "different subsets): mean distance error";
    for (std::size_t k = 0; k < r.ranging.size(); ++k) {
      o << (k == 0 ? " " : ", ") << r.ranging[k].label << " " << cm(common.mean_abs_error_m[k]) << " cm";
    }
    o << ".\n";
    // Tables 2-3's feature-point columns: per group, the mean distance of each hull extreme, truth and measured.
    o << "\n### Hull feature points per " << (r.group_name.empty() ? "group" : r.group_name)
      << " (mean distance of the extreme point, truth vs measured, mean absolute error)\n\n| "
      << (r.group_name.empty() ? "group" : r.group_name) << " | point | truth [cm]";
    for (const RangingSeries& s : r.ranging) o << " | " << s.label << " [cm] | err [cm]";
    o << " |\n|---|---|---:";
    for (std::size_t k = 0; k < r.ranging.size(); ++k) o << "|---:|---:";
    o << "|\n";
    static const char* kFeatureNames[4] = {"left", "right", "top", "bottom"};
    for (int g : groups) {
      for (std::size_t f = 0; f < 4; ++f) {
        const RangingTally::Cell* first = nullptr;
        for (const RangingSeries& s : r.ranging) {
          const auto it = s.tally.groups().find(g);
          if (it != s.tally.groups().end() && first == nullptr) first = &it->second;
        }
        o << "| " << g << " | " << kFeatureNames[f] << " | "
          << (first ? cm(first->true_feature_sum_m[f] / static_cast<double>(first->n)) : "–");
        for (const RangingSeries& s : r.ranging) {
          const auto it = s.tally.groups().find(g);
          if (it == s.tally.groups().end() || it->second.n == 0) {
            o << " | – | –";
          } else {
            const double n = static_cast<double>(it->second.n);
            o << " | " << cm(it->second.measured_feature_sum_m[f] / n) << " | " << cm(it->second.abs_feature_sum_m[f] / n);
          }
        }
        o << " |\n";
      }
    }
    o << "\nTruth objects of the scored frames that were not ranged at all (no output matched them):";
    for (const RangingSeries& s : r.ranging) {
      std::size_t total = 0;
      std::string per;
      for (const auto& [g, n] : s.unranged) {
        total += n;
        if (n > 0) per += (per.empty() ? "" : ", ") + r.group_name + " " + std::to_string(g) + ": " + std::to_string(n);
      }
      o << " " << s.label << " " << total << (per.empty() ? "" : " (" + per + ")") << ";";
    }
    o << "\n";
    o << "\nPaper (lab, beyond 30 cm, mean distance error): fused " << PaperFigures::kRangeErrLabFusedCm
      << " cm, LiDAR-only " << PaperFigures::kRangeErrLabLidarCm << " cm, depth-only " << PaperFigures::kRangeErrLabDepthCm
      << " cm.\n";
  }
  if (!r.stalks.empty()) stalk_markdown(r, o);
  row_markdown(r, o);
  return o.str();
}

void write_text_file(const std::string& path, const std::string& text) {
  const std::filesystem::path p(path);
  std::error_code ec;
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << text;
  if (!f.flush()) throw std::runtime_error("cannot write " + path);
}

}  // namespace cornfusion::evaluation
