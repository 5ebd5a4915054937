// Writing an evaluation's results: per-frame CSV rows, summary.json with stable keys, a Markdown report.
// Plain files, no runtime: the Evaluator component and `corn eval` both use it.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "cornfusion/evaluation/icp.hpp"
#include "cornfusion/evaluation/ranging_error.hpp"
#include "cornfusion/evaluation/row_scoring.hpp"
#include "cornfusion/evaluation/stalk_scoring.hpp"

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
  static constexpr int kStalksTurntableClustered = 69;  ///< turntable: 69 of 72 positions (95.8 %)
  static constexpr int kStalksTurntableTotal = 72;
  static constexpr int kStalksFieldClustered = 26;      ///< field: all 26 plants
  static constexpr int kStalksFieldTotal = 26;
};

/// One stalk clustering series: the StalkArray of one topic (e.g. "fill_dbscan", "dbscan_3d").
struct StalkSeries {
  std::string label;
  std::string topic;
  StalkTally tally;
  std::size_t frames = 0;                     ///< stalk frames scored
  std::size_t instances_without_truth = 0;    ///< summed StalkFrameExtras
  std::size_t stalks_without_plant_stalk = 0;
};

/// One ranging series: the CornFeatures of one topic (e.g. "fused", "lidar", "depth").
struct RangingSeries {
  std::string label;
  std::string topic;
  RangingTally tally;
  std::size_t unmatched = 0;  ///< objects without a truth object (or non-finite)
  std::map<int, std::size_t> unranged;  ///< per group: truth objects of the scored frames without a ranged match
  std::vector<std::pair<double, double>> errors_vs_distance;  ///< per match (true mean [m], error [m]), for the plot
  ObjectFrameErrors object_frames;  ///< per (stamp, truth id), for the comparison on the common object-frames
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
  std::vector<StalkSeries> stalks;
  std::string track_topic;  ///< StalkTracks scored for id stability ("" = none)
  TrackTally tracks;
  OdometryTally odometry;  ///< the track topic's base_pose against the true pose
  std::string row_topic;   ///< RowLines scored against the field's rows ("" = none)
  RowTally rows;
};

/// summary.json: {"scenario", "frames_evaluated", "frames_incomplete", "icp_<label>_pct" per series,
/// "icp_<label>_counted", "range_err_cm": {<label>: {"below_30cm", "beyond_30cm", "all"}} (mean absolute error of
/// the mean distance), "hull_err_max_cm": {<label>: {...}} (largest feature-point error), "range_objects":
/// {<label>: n}, "range_unranged": {<label>: n} (truth objects no output matched), "range_err_common_cm":
/// {"object_frames": n, "beyond_30cm": {<label>: err}} (each series' mean absolute error on the object-frames beyond
/// 30 cm that every series ranged, common_set_errors()); with stalk series:
/// "stalks_clustered" / "stalks_total": {<label>: n} over (frame, plant) pairs,
/// "stalk_outcomes": {<label>: {clustered, missed, split, partial, merged}}, "stalk_groups_clustered" /
/// "stalk_groups_clustered_every_frame" / "stalk_groups_total": {<label>: n} over (group, plant) pairs (clustered in
/// more than half / all of the group's frames), "stalk_plants_clustered" / "stalk_plants_total": {<label>: n}
/// (plants clustered in at least one frame); with a track topic: "stalk_tracks": {frames, plants,
/// plants_with_one_id, id_switches, tracks_over_plants} and "odometry_drift": {frames, max_m, mean_m, final_m,
/// final_along_m, final_across_m, max_yaw_deg, final_yaw_deg}; with a row topic: "row_lines": {frames, valid,
/// lateral_err_mean_cm, lateral_err_rms_cm, lateral_err_max_cm, heading_err_mean_deg, heading_err_rms_deg,
/// heading_err_max_deg, quality_mean} (errors over the valid frames, absolute values); and "paper": {...}}; NaN
/// values are written as null.
std::string summary_json(const EvaluationResult& r);

/// report.md: the tables (per group and overall, ours beside the paper's).
std::string report_markdown(const EvaluationResult& r);

/// Writes `text` to `path` (creating parent folders). @throws std::runtime_error naming the path.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace cornfusion::evaluation
