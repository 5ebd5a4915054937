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
  j["paper"] = {{"icp_lab_pct", PaperFigures::kIcpLabPct},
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
