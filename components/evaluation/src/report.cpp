#include "cornfusion/evaluation/report.hpp"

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

std::string pct(double v) {
  if (!std::isfinite(v)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f %%", v);
  return buf;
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
  }
  j["paper"] = {{"range_err_lab_beyond_30cm_cm", {{"fused", PaperFigures::kRangeErrLabFusedCm},
                                                  {"lidar", PaperFigures::kRangeErrLabLidarCm},
                                                  {"depth", PaperFigures::kRangeErrLabDepthCm}}},
                {"icp_lab_pct", PaperFigures::kIcpLabPct},
                {"icp_lab_max_pct", PaperFigures::kIcpLabMaxPct},
                {"icp_field_raw_pct", PaperFigures::kIcpFieldRawPct},
                {"icp_field_post_pct", PaperFigures::kIcpFieldPostPct}};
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
    o << "\nPaper (lab, beyond 30 cm, mean distance error): fused " << PaperFigures::kRangeErrLabFusedCm
      << " cm, LiDAR-only " << PaperFigures::kRangeErrLabLidarCm << " cm, depth-only " << PaperFigures::kRangeErrLabDepthCm
      << " cm.\n";
  }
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
