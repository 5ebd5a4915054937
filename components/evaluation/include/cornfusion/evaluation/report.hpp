// Writing an evaluation's results: per-frame CSV rows, summary.json with stable keys, a Markdown report.
// Plain files, no runtime: the Evaluator component and `corn eval` both use it.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "cornfusion/evaluation/icp.hpp"
#include "cornfusion/evaluation/ranging_error.hpp"

namespace cornfusion::evaluation {

/// The paper's figures printed beside ours (paper sections 3.1-3.4).
struct PaperFigures {
  static constexpr double kIcpLabPct = 95.61;        ///< lab leaf curl, average over 13 poses
  static constexpr double kIcpLabMaxPct = 95.89;
  static constexpr double kIcpFieldRawPct = 80.4;    ///< field, YOLOv8 alone
  static constexpr double kIcpFieldPostPct = 86.4;   ///< field, after the equidistant expansion
  static constexpr double kRangeErrLabFusedCm = 0.51; ///< lab, beyond 30 cm: fused / LiDAR-only / depth-only
  static constexpr double kRangeErrLabLidarCm = 3.5;
  static constexpr double kRangeErrLabDepthCm = 4.1;
};

/// One ranging series: the CornFeatures of one topic (e.g. "fused", "lidar", "depth").
struct RangingSeries {
  std::string label;
  std::string topic;
  RangingTally tally;
  std::size_t unmatched = 0;  ///< objects without a truth object (or non-finite)
};

/// One ICP series: the instances of one topic (e.g. "raw" = the segmenter, "post" = after merging).
struct IcpSeries {
  std::string label;
  std::string topic;
  IcpTally tally;
};

/// What an evaluation run produced so far.
struct EvaluationResult {
  std::string scenario;
  std::string group_name;          ///< what the ICP groups are ("pose", "site", or "" for none)
  std::size_t frames_evaluated = 0;
  std::size_t frames_incomplete = 0;  ///< camera frames for which an input never arrived
  std::vector<IcpSeries> icp;
  std::vector<RangingSeries> ranging;
};

/// summary.json: {"scenario", "frames_evaluated", "frames_incomplete", "icp_<label>_pct" per series,
/// "icp_<label>_counted", "range_err_cm": {<label>: {"below_30cm", "beyond_30cm", "all"}} (mean absolute error of
/// the mean distance), "hull_err_max_cm": {<label>: {...}} (largest feature-point error), "range_objects":
/// {<label>: n}, and "paper": {...}}; NaN values are written as null.
std::string summary_json(const EvaluationResult& r);

/// report.md: the tables (per group and overall, ours beside the paper's).
std::string report_markdown(const EvaluationResult& r);

/// Writes `text` to `path` (creating parent folders). @throws std::runtime_error naming the path.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace cornfusion::evaluation
