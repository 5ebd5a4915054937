// The Evaluator component: compares a graph's outputs with the simulator's ground truth, frame by frame,
// and writes the report files (report.hpp) into out_dir while it runs and when it is destroyed.
//
// Inputs (all stamped with the camera frame they describe; paired by exact stamp):
//   /ground_truth/instance_image (32SC1), /ground_truth/class_image (mono8), /ground_truth/frame (GroundTruth:
//   site and step for grouping), and every topic of instance_topics (corn_msgs/InstanceArray).
// A frame whose inputs are not all there while max_pending_frames newer frames are waiting is counted in
// frames_incomplete and dropped (never evaluated on partial inputs); so are those still waiting at the end.
// After scoring or dropping a frame it publishes a std_msgs/Header with the frame's stamp on ack_topic: the
// simulator's lockstep_topic, so a free-running evaluation waits for the slowest stage instead of dropping.
// Optional, scored against the GroundTruth objects of the same stamp (LiDAR sweep stamps) as they arrive, never
// holding up the acknowledgement: feature_topics (CornFeatures, ranging errors), stalk_topics (StalkArray, stalk
// clustering success per plant, stalk_scoring.hpp), stalk_track_topic (StalkTracks, track id stability and the
// tracker's odometry drift, row_scoring.hpp), row_topic (RowLines, lateral offset and heading errors, row_scoring.hpp).
// Outputs: out_dir/icp_frames.csv (one row per frame, series and counted truth leaf), ranging_frames.csv,
// stalk_frames.csv (one row per stalk frame, series and plant), stalk_tracks.csv (one row per track frame and
// plant seen), odometry_frames.csv (one row per track frame), row_frames.csv (one row per row frame),
// out_dir/summary.json, out_dir/report.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "corn_msgs/msg/CornFeatures.h"
#include "corn_msgs/msg/GroundTruth.h"
#include "corn_msgs/msg/InstanceArray.h"
#include "corn_msgs/msg/RowLines.h"
#include "corn_msgs/msg/StalkArray.h"
#include "corn_msgs/msg/StalkTracks.h"
#include "cornfusion/common/image.hpp"
#include "cornfusion/common/instances.hpp"
#include "cornfusion/common/message_error.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/evaluation/icp.hpp"
#include "cornfusion/evaluation/ranging_error.hpp"
#include "cornfusion/evaluation/plots.hpp"
#include "cornfusion/evaluation/report.hpp"
#include "cornfusion/evaluation/row_scoring.hpp"
#include "cornfusion/evaluation/stalk_scoring.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "sensor_msgs/msg/Image.h"
#include "std_msgs/msg/Header.h"

namespace cornfusion::evaluation {

struct EvaluatorParams {
  std::string scenario;                                        ///< name in the report
  std::string out_dir = "eval";                                ///< folder of the report files
  std::vector<std::string> instance_topics{"/segmentation/instances"};
  std::vector<std::string> instance_labels{"raw"};             ///< one per topic: the series' name in summary keys
  std::string group_by = "auto";                               ///< ICP groups: GroundTruth step, site, or none
  int icp_min_visible_px = IcpParams{}.min_visible_px;
  double icp_min_coverage = IcpParams{}.min_coverage;
  double icp_min_iou = IcpParams{}.min_iou;
  int icp_boundary_tolerance_px = IcpParams{}.boundary_tolerance_px;
  int max_pending_frames = 30;
  int write_every_n_frames = 10;
  std::string ack_topic = "/eval/frame_done";
  bool only_at_sites = false;
  bool icp_subject_only = false;
  std::vector<std::string> feature_topics;   ///< CornFeatures to score against the truth objects (ranging)
  std::vector<std::string> feature_labels;   ///< one per feature topic (summary keys range_err_cm.<label>)
  int max_pending_features = 100;
  std::vector<std::string> stalk_topics;     ///< StalkArray topics scored for stalk clustering success
  std::vector<std::string> stalk_labels;     ///< one per stalk topic (summary keys stalks_clustered.<label>)
  std::string stalk_track_topic;             ///< StalkTracks scored for track id stability ("" = none)
  double stalk_max_distance_m = 0.0;         ///< score plants whose stalk's true mean distance is at most this (0 = all)
  std::string row_topic;                     ///< RowLines scored against the field's rows ("" = none)
  double row_centre_y_m = 0.0;               ///< the true inter-row centre line: field y of it (along field x)

  static void describe(runtime::ParamBinder<EvaluatorParams>& p) {
    p.field("scenario", &EvaluatorParams::scenario, "scenario name printed in the report");
    p.field("out_dir", &EvaluatorParams::out_dir, "folder the report files are written to (created)");
    p.field("instance_topics", &EvaluatorParams::instance_topics, "InstanceArray topics to score (leaf ICP)");
    p.field("instance_labels", &EvaluatorParams::instance_labels,
            "one label per instance topic (summary keys icp_<label>_pct)");
    p.field("group_by", &EvaluatorParams::group_by,
            "ICP groups: GroundTruth step (curl pose, turntable step), site, none; auto = step if set, else site")
        .choices({"auto", "step", "site", "none"});
    p.field("icp_min_visible_px", &EvaluatorParams::icp_min_visible_px,
            "truth leaves with fewer visible pixels are not counted").range(1, 1000000);
    p.field("icp_min_coverage", &EvaluatorParams::icp_min_coverage,
            "share of a truth leaf's pixels one instance must hold").greater_than(0.0).max(1.0);
    p.field("icp_min_iou", &EvaluatorParams::icp_min_iou, "IoU that instance must have with the leaf")
        .greater_than(0.0).max(1.0);
    p.field("icp_boundary_tolerance_px", &EvaluatorParams::icp_boundary_tolerance_px,
            "instances are dilated by this for the coverage test (mask boundary tolerance) [px]").range(0, 50);
    p.field("max_pending_frames", &EvaluatorParams::max_pending_frames,
            "frames waiting for inputs before the oldest is dropped as incomplete").range(1, 10000);
    p.field("write_every_n_frames", &EvaluatorParams::write_every_n_frames,
            "rewrite summary.json and report.md every this many evaluated frames").range(1, 1000000);
    p.field("ack_topic", &EvaluatorParams::ack_topic,
            "std_msgs/Header with each frame's stamp once it is scored or dropped (the simulator's lockstep_topic)");
    p.field("only_at_sites", &EvaluatorParams::only_at_sites,
            "score only frames taken at a measurement site (GroundTruth site != 0; field_row: the robot standing)");
    p.field("icp_subject_only", &EvaluatorParams::icp_subject_only,
            "ICP of the experiment's subject only (GroundTruth.subject_instance_id: lab_leaf_curl's gripped leaf)");
    p.field("feature_topics", &EvaluatorParams::feature_topics,
            "CornFeatures topics whose leaves' and stalks' distances are scored against GroundTruth objects");
    p.field("feature_labels", &EvaluatorParams::feature_labels, "one label per feature topic (e.g. fused, lidar, depth)");
    p.field("max_pending_features", &EvaluatorParams::max_pending_features,
            "feature, stalk and track frames waiting for their truth frame before the oldest is dropped")
        .range(1, 100000);
    p.field("stalk_topics", &EvaluatorParams::stalk_topics,
            "StalkArray topics whose stalks are scored per plant against GroundTruth objects (clustering success)");
    p.field("stalk_labels", &EvaluatorParams::stalk_labels, "one label per stalk topic (e.g. fill_dbscan, dbscan_3d)");
    p.field("stalk_track_topic", &EvaluatorParams::stalk_track_topic,
            "StalkTracks topic scored for track id stability per plant (empty: none)");
    p.field("row_topic", &EvaluatorParams::row_topic,
            "RowLines topic scored against the field's true rows: lateral offset and heading errors (empty: none)");
    p.field("row_centre_y_m", &EvaluatorParams::row_centre_y_m,
            "the true inter-row centre line, parallel to the field's x axis at this y (sim field: 0) [m]")
        .range(-1000.0, 1000.0);
    p.field("stalk_max_distance_m", &EvaluatorParams::stalk_max_distance_m,
            "score only the plants whose stalk's true mean distance from base_link is at most this (0 = every plant "
            "in view; field_row: the 8 plants of the paper's protocol per site) [m]")
        .range(0.0, 1000.0);
    p.check("stalk_labels", [](const EvaluatorParams& v) {
      return v.stalk_labels.size() == v.stalk_topics.size()
                 ? std::string()
                 : "needs one label per stalk topic (" + std::to_string(v.stalk_topics.size()) + ")";
    });
    p.check("feature_labels", [](const EvaluatorParams& v) {
      return v.feature_labels.size() == v.feature_topics.size()
                 ? std::string()
                 : "needs one label per feature topic (" + std::to_string(v.feature_topics.size()) + ")";
    });
    p.check("instance_labels", [](const EvaluatorParams& v) {
      return v.instance_labels.size() == v.instance_topics.size()
                 ? std::string()
                 : "needs one label per instance topic (" + std::to_string(v.instance_topics.size()) + ")";
    });
  }
};

namespace {

/// The planar pose (x, y, yaw about z) of a Pose; nullopt if it is not finite or its quaternion is zero.
std::optional<Pose2> pose2(const geometry_msgs::msg::Pose& p) {
  const auto& q = p.orientation();
  const double n = std::sqrt(q.w() * q.w() + q.x() * q.x() + q.y() * q.y() + q.z() * q.z());
  if (!std::isfinite(n) || n < 1e-9 || !std::isfinite(p.position().x()) || !std::isfinite(p.position().y())) {
    return std::nullopt;
  }
  const double w = q.w() / n, x = q.x() / n, y = q.y() / n, z = q.z() / n;
  return Pose2{p.position().x(), p.position().y(), std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))};
}

}  // namespace

class Evaluator : public runtime::Component {
 public:
  using Params = EvaluatorParams;
  explicit Evaluator(const runtime::ComponentContext& ctx) : Component(ctx), p_(params<Params>()) {
    icp_params_.min_visible_px = p_.icp_min_visible_px;
    icp_params_.min_coverage = p_.icp_min_coverage;
    icp_params_.min_iou = p_.icp_min_iou;
    icp_params_.boundary_tolerance_px = p_.icp_boundary_tolerance_px;
    validate(icp_params_);
    result_.scenario = p_.scenario;
    result_.group_name = p_.group_by == "none" ? "" : p_.group_by == "site" ? "site" : "step";
    for (std::size_t k = 0; k < p_.instance_topics.size(); ++k) {
      result_.icp.push_back(IcpSeries{p_.instance_labels[k], p_.instance_topics[k], {}});
    }
    csv_path_ = p_.out_dir + "/icp_frames.csv";
    write_text_file(csv_path_, "stamp_ns,site,step,series,truth_id,visible_px,coverage,iou,fragments,complete\n");
    csv_.open(csv_path_, std::ios::app);
    for (std::size_t k = 0; k < p_.feature_topics.size(); ++k) {
      result_.ranging.push_back(RangingSeries{p_.feature_labels[k], p_.feature_topics[k], RangingTally{}, 0, {}, {}, {}});
    }
    if (!p_.feature_topics.empty()) {
      write_text_file(p_.out_dir + "/ranging_frames.csv",
                      "stamp_ns,site,series,truth_id,class,true_mean_m,error_mean_m,error_hull_max_m\n");
      ranging_csv_.open(p_.out_dir + "/ranging_frames.csv", std::ios::app);
    }
    for (std::size_t k = 0; k < p_.stalk_topics.size(); ++k) {
      StalkSeries s;
      s.label = p_.stalk_labels[k];
      s.topic = p_.stalk_topics[k];
      result_.stalks.push_back(std::move(s));
    }
    if (!p_.stalk_topics.empty()) {
      write_text_file(p_.out_dir + "/stalk_frames.csv",
                      "stamp_ns,site,step,series,plant_id,instances,stalks_holding,instances_lost,foreign_instances,"
                      "stalk_id,outcome\n");
      stalk_csv_.open(p_.out_dir + "/stalk_frames.csv", std::ios::app);
    }
    result_.track_topic = p_.stalk_track_topic;
    if (!p_.stalk_track_topic.empty()) {
      write_text_file(p_.out_dir + "/stalk_tracks.csv", "stamp_ns,site,step,plant_id,track_id\n");
      track_csv_.open(p_.out_dir + "/stalk_tracks.csv", std::ios::app);
      write_text_file(p_.out_dir + "/odometry_frames.csv", "stamp_ns,site,along_m,across_m,distance_m,yaw_deg\n");
      odom_csv_.open(p_.out_dir + "/odometry_frames.csv", std::ios::app);
    }
    result_.row_topic = p_.row_topic;
    if (!p_.row_topic.empty()) {
      write_text_file(p_.out_dir + "/row_frames.csv",
                      "stamp_ns,site,valid,lateral_offset_m,true_lateral_offset_m,heading_deg,true_heading_deg,"
                      "quality,num_stalks\n");
      row_csv_.open(p_.out_dir + "/row_frames.csv", std::ios::app);
    }
    ack_pub_ = publisher<std_msgs::msg::Header>(p_.ack_topic, runtime::Qos::reliable());

    runtime::Qos q = runtime::Qos::sensor_data();
    q.depth = 100;
    subscribe<sensor_msgs::msg::Image>("/ground_truth/instance_image", q, [this](std::shared_ptr<const sensor_msgs::msg::Image> m) {
      pending(m->header().stamp()).ids = m;
      try_evaluate();
    });
    subscribe<sensor_msgs::msg::Image>("/ground_truth/class_image", q, [this](std::shared_ptr<const sensor_msgs::msg::Image> m) {
      pending(m->header().stamp()).cls = m;
      try_evaluate();
    });
    runtime::Qos r = runtime::Qos::reliable();
    r.depth = 100;
    subscribe<corn_msgs::msg::GroundTruth>("/ground_truth/frame", r, [this](std::shared_ptr<const corn_msgs::msg::GroundTruth> m) {
      if (!m->objects().empty() && needs_truth_objects()) on_truth_objects(m);
      pending(m->header().stamp()).truth = m;
      try_evaluate();
    });
    for (std::size_t k = 0; k < p_.feature_topics.size(); ++k) {
      subscribe<corn_msgs::msg::CornFeatures>(p_.feature_topics[k], q,
                                              [this, k](std::shared_ptr<const corn_msgs::msg::CornFeatures> m) {
                                                features_.push_back({k, m});
                                                score_features();
                                              });
    }
    for (std::size_t k = 0; k < p_.stalk_topics.size(); ++k) {
      subscribe<corn_msgs::msg::StalkArray>(p_.stalk_topics[k], r,
                                            [this, k](std::shared_ptr<const corn_msgs::msg::StalkArray> m) {
                                              stalk_frames_.push_back({k, m});
                                              score_stalk_frames();
                                            });
    }
    if (!p_.stalk_track_topic.empty()) {
      subscribe<corn_msgs::msg::StalkTracks>(p_.stalk_track_topic, r,
                                             [this](std::shared_ptr<const corn_msgs::msg::StalkTracks> m) {
                                               track_frames_.push_back(m);
                                               score_stalk_frames();
                                             });
    }
    if (!p_.row_topic.empty()) {
      subscribe<corn_msgs::msg::RowLines>(p_.row_topic, r, [this](std::shared_ptr<const corn_msgs::msg::RowLines> m) {
        row_frames_.push_back(m);
        score_stalk_frames();
      });
    }
    // Instance arrays: best effort accepts both reliable and best-effort publishers (stages differ).
    for (std::size_t k = 0; k < p_.instance_topics.size(); ++k) {
      subscribe<corn_msgs::msg::InstanceArray>(p_.instance_topics[k], q,
                                               [this, k](std::shared_ptr<const corn_msgs::msg::InstanceArray> m) {
                                                 Pending& f = pending(m->header().stamp());
                                                 f.instances[k] = m;
                                                 try_evaluate();
                                               });
    }
  }

  ~Evaluator() override {
    // Frames still waiting for an input at the end were not scored either.
    result_.frames_incomplete += pending_.size();
    try {
      write_reports(/*with_plots=*/true);
    } catch (const std::exception& e) {
      logger().error(std::string("could not write the report: ") + e.what());
    }
  }

 private:
  struct Pending {
    std::shared_ptr<const sensor_msgs::msg::Image> ids, cls;
    std::shared_ptr<const corn_msgs::msg::GroundTruth> truth;
    std::vector<std::shared_ptr<const corn_msgs::msg::InstanceArray>> instances;
    bool complete() const {
      if (!ids || !cls || !truth) return false;
      for (const auto& i : instances) {
        if (!i) return false;
      }
      return true;
    }
  };

  Pending& pending(const builtin_interfaces::msg::Time& stamp) {
    const int64_t t = common::to_nanoseconds(stamp);
    auto [it, fresh] = pending_.try_emplace(t);
    if (fresh) it->second.instances.resize(p_.instance_topics.size());
    return it->second;
  }

  void try_evaluate() {
    for (auto it = pending_.begin(); it != pending_.end();) {
      if (!it->second.complete()) {
        ++it;
        continue;
      }
      evaluate(it->first, it->second);
      ack(it->first);
      it = pending_.erase(it);
    }
    while (pending_.size() > static_cast<std::size_t>(p_.max_pending_frames)) {
      ack(pending_.begin()->first);
      pending_.erase(pending_.begin());
      ++result_.frames_incomplete;
      count("frames_incomplete");
    }
  }

  bool needs_truth_objects() const {
    return !p_.feature_topics.empty() || !p_.stalk_topics.empty() || !p_.stalk_track_topic.empty() ||
           !p_.row_topic.empty();
  }

  /// The group of a frame: GroundTruth step, site, or none, as group_by says.
  int group_of(int site, int step) const {
    return p_.group_by == "none" ? 0 : p_.group_by == "site" ? site : p_.group_by == "step" ? step : (step != 0 ? step : site);
  }

  std::map<uint32_t, TruthInstance> truth_instances(const corn_msgs::msg::GroundTruth& g) const {
    std::map<uint32_t, TruthInstance> t;
    for (const auto& o : g.objects()) {
      const bool in_range = p_.stalk_max_distance_m <= 0.0 || o.mean_distance_m() <= p_.stalk_max_distance_m;
      t[o.instance_id()] = TruthInstance{o.object_class(), o.plant_id(), in_range};
    }
    return t;
  }

  /// Scores every waiting stalk and track frame whose truth frame is there; drops the oldest beyond the bound.
  void score_stalk_frames() {
    for (auto it = stalk_frames_.begin(); it != stalk_frames_.end();) {
      const auto& [k, f] = *it;
      const int64_t t = common::to_nanoseconds(f->header().stamp());
      const auto truth = truth_objects_.find(t);
      if (truth == truth_objects_.end()) {
        ++it;
        continue;
      }
      const int site = static_cast<int>(truth->second->site()), step = static_cast<int>(truth->second->step());
      if (!(p_.only_at_sites && site == 0)) {
        std::vector<OutputStalk> stalks;
        for (const auto& s : f->stalks()) stalks.push_back(OutputStalk{s.id(), s.fragment_ids()});
        StalkFrameExtras extras;
        const auto scores = score_stalks(f->instance_ids_in(), stalks, truth_instances(*truth->second), &extras);
        StalkSeries& series = result_.stalks[k];
        series.tally.add(scores, group_of(site, step));
        ++series.frames;
        series.instances_without_truth += extras.instances_without_truth;
        series.stalks_without_plant_stalk += extras.stalks_without_plant_stalk;
        if (extras.instances_without_truth > 0) count("stalk_instances_without_truth_" + series.label, extras.instances_without_truth);
        for (const PlantStalkScore& s : scores) {
          stalk_csv_ << t << ',' << site << ',' << step << ',' << series.label << ',' << s.plant_id << ',' << s.instances
                     << ',' << s.stalks_holding << ',' << s.instances_lost << ',' << s.foreign_instances << ','
                     << s.stalk_id << ',' << to_string(s.outcome) << '\n';
        }
        stalk_csv_.flush();
        count("stalk_frames_scored");
      }
      it = stalk_frames_.erase(it);
    }
    for (auto it = track_frames_.begin(); it != track_frames_.end();) {
      const int64_t t = common::to_nanoseconds((*it)->header().stamp());
      const auto truth = truth_objects_.find(t);
      if (truth == truth_objects_.end()) {
        ++it;
        continue;
      }
      const int site = static_cast<int>(truth->second->site()), step = static_cast<int>(truth->second->step());
      if (!(p_.only_at_sites && site == 0)) {
        std::vector<SeenTrack> seen;
        for (const auto& tr : (*it)->tracks()) {
          if (tr.frames_since_seen() == 0) seen.push_back(SeenTrack{tr.track_id(), tr.fragment_ids()});
        }
        for (const auto& [plant, id] : result_.tracks.add(seen, truth_instances(*truth->second))) {
          track_csv_ << t << ',' << site << ',' << step << ',' << plant << ',' << id << '\n';
        }
        track_csv_.flush();
        const auto odom = pose2((*it)->base_pose());
        const auto robot = pose2(truth->second->robot_pose());
        if (odom && robot) {
          const OdometryTally::Error e = result_.odometry.add(*odom, *robot, site);
          odom_csv_ << t << ',' << site << ',' << e.along_m << ',' << e.across_m << ',' << e.distance_m << ','
                    << e.yaw_rad * 180.0 / M_PI << '\n';
          odom_csv_.flush();
        } else {
          count("track_frames_bad_pose");
        }
        count("track_frames_scored");
      }
      it = track_frames_.erase(it);
    }
    for (auto it = row_frames_.begin(); it != row_frames_.end();) {
      const corn_msgs::msg::RowLines& m = **it;
      const int64_t t = common::to_nanoseconds(m.header().stamp());
      const auto truth = truth_objects_.find(t);
      if (truth == truth_objects_.end()) {
        ++it;
        continue;
      }
      const int site = static_cast<int>(truth->second->site());
      const auto robot = pose2(truth->second->robot_pose());
      if (!robot) {
        count("row_frames_bad_pose");
      } else if (!(p_.only_at_sites && site == 0)) {
        const RowFrameScore s =
            score_rows(RowEstimate{m.valid(), m.lateral_offset_m(), m.heading_rad(), m.quality()}, *robot, p_.row_centre_y_m);
        result_.rows.add(s, site);
        row_csv_ << t << ',' << site << ',' << (s.valid ? 1 : 0) << ',' << m.lateral_offset_m() << ','
                 << s.true_lateral_offset_m << ',' << m.heading_rad() * 180.0 / M_PI << ','
                 << s.true_heading_rad * 180.0 / M_PI << ',' << s.quality << ',' << m.num_stalks() << '\n';
        row_csv_.flush();
        count("row_frames_scored");
      }
      it = row_frames_.erase(it);
    }
    while (row_frames_.size() > static_cast<std::size_t>(p_.max_pending_features)) {
      row_frames_.erase(row_frames_.begin());
      count("row_frames_without_truth");
    }
    while (stalk_frames_.size() > static_cast<std::size_t>(p_.max_pending_features)) {
      stalk_frames_.erase(stalk_frames_.begin());
      count("stalk_frames_without_truth");
    }
    while (track_frames_.size() > static_cast<std::size_t>(p_.max_pending_features)) {
      track_frames_.erase(track_frames_.begin());
      count("track_frames_without_truth");
    }
  }

  void evaluate(int64_t stamp_ns, const Pending& f) {
    cv::Mat ids, cls;
    try {
      ids = common::to_mat(*f.ids);
      cls = common::to_mat(*f.cls);
      if (ids.type() != CV_32SC1 || cls.type() != CV_8UC1 || ids.size() != cls.size()) {
        throw common::MessageError(common::MessageErrorCode::kUnsupportedEncoding,
                                   "truth images must be 32SC1 ids and mono8 classes of one size");
      }
    } catch (const common::MessageError& e) {
      count(std::string("malformed_truth_") + common::to_string(e.code()));
      logger().warn(std::string("frame not evaluated, bad truth image: ") + e.what());
      return;
    }
    const int site = static_cast<int>(f.truth->site()), step = static_cast<int>(f.truth->step());
    if (p_.only_at_sites && site == 0) {
      count("frames_between_sites");
      return;
    }
    const int group = group_of(site, step);
    if (p_.group_by == "auto" && result_.frames_evaluated == 0) result_.group_name = step != 0 ? "step" : "site";
    for (std::size_t k = 0; k < f.instances.size(); ++k) {
      std::vector<LeafRecognition> leaves;
      try {
        leaves = recognise_leaves(ids, cls, common::from_msg(*f.instances[k]), icp_params_);
        if (p_.icp_subject_only) {
          const uint32_t subject = f.truth->subject_instance_id();
          leaves.erase(std::remove_if(leaves.begin(), leaves.end(),
                                      [subject](const LeafRecognition& l) { return l.truth_id != subject; }),
                       leaves.end());
        }
      } catch (const common::MessageError& e) {
        count(std::string("malformed_instances_") + common::to_string(e.code()));
        logger().warn("frame not scored for " + p_.instance_topics[k] + ": " + e.what());
        continue;
      } catch (const std::invalid_argument& e) {
        count("mismatched_instances");
        logger().warn("frame not scored for " + p_.instance_topics[k] + ": " + e.what());
        continue;
      }
      result_.icp[k].tally.add(leaves, group);
      for (const LeafRecognition& l : leaves) {
        csv_ << stamp_ns << ',' << site << ',' << step << ',' << result_.icp[k].label << ',' << l.truth_id << ','
             << l.visible_px << ',' << l.best_coverage << ',' << l.best_iou << ',' << l.fragments << ','
             << (l.complete ? 1 : 0) << '\n';
      }
    }
    csv_.flush();
    ++result_.frames_evaluated;
    count("frames_evaluated");
    if (result_.frames_evaluated % static_cast<std::size_t>(p_.write_every_n_frames) == 0) write_reports();
  }

  /// Truth frames with per-object truth, kept until the features of their stamp are scored.
  void on_truth_objects(const std::shared_ptr<const corn_msgs::msg::GroundTruth>& m) {
    truth_objects_[common::to_nanoseconds(m->header().stamp())] = m;
    while (truth_objects_.size() > 400) truth_objects_.erase(truth_objects_.begin());
    score_features();
    score_stalk_frames();
  }

  static RangedDistances distances(uint32_t id, uint8_t cls, double mean, const corn_msgs::msg::HullFeatures& h) {
    RangedDistances d;
    d.id = id;
    d.object_class = cls;
    d.mean_m = mean;
    d.left_m = h.left_distance_m();
    d.right_m = h.right_distance_m();
    d.top_m = h.top_distance_m();
    d.bottom_m = h.bottom_distance_m();
    return d;
  }

  /// Scores every waiting feature frame whose truth frame is there; drops the oldest beyond the bound.
  void score_features() {
    for (auto it = features_.begin(); it != features_.end();) {
      const auto& [k, f] = *it;
      const int64_t t = common::to_nanoseconds(f->header().stamp());
      const auto truth = truth_objects_.find(t);
      if (truth == truth_objects_.end()) {
        ++it;
        continue;
      }
      const int site = static_cast<int>(truth->second->site());
      if (!(p_.only_at_sites && site == 0)) {
        std::vector<RangedDistances> measured, expected;
        for (const auto* list : {&f->leaves(), &f->stalks()}) {
          for (const auto& c : *list) measured.push_back(distances(c.id(), c.object_class(), c.mean_distance_m(), c.hull()));
        }
        for (const auto& o : truth->second->objects()) {
          expected.push_back(distances(o.instance_id(), o.object_class(), o.mean_distance_m(), o.hull()));
        }
        std::size_t unmatched = 0;
        const std::vector<RangingMatch> matches = match_ranging(measured, expected, &unmatched);
        RangingSeries& series = result_.ranging[k];
        series.tally.add(matches, site);
        series.object_frames.add(t, matches);
        series.unmatched += unmatched;
        const std::size_t unranged = count_unranged(matches, expected);
        series.unranged[site] += unranged;
        if (unranged > 0) count("ranging_unranged_" + series.label, unranged);
        if (unmatched > 0) count("ranging_unmatched_" + series.label, unmatched);
        for (const RangingMatch& m : matches) {
          if (series.errors_vs_distance.size() < kMaxPlotPoints) series.errors_vs_distance.emplace_back(m.true_mean_m, m.error_mean_m);
          ranging_csv_ << t << ',' << site << ',' << series.label << ',' << m.truth_id << ',' << int{m.object_class} << ','
                       << m.true_mean_m << ',' << m.error_mean_m << ',' << m.error_hull_max_m << '\n';
        }
        ranging_csv_.flush();
        count("feature_frames_scored");
      }
      it = features_.erase(it);
    }
    // Features whose truth frame is older than every kept truth frame never get one.
    while (features_.size() > static_cast<std::size_t>(p_.max_pending_features)) {
      features_.erase(features_.begin());
      count("feature_frames_without_truth");
    }
  }

  void ack(int64_t stamp_ns) {
    std_msgs::msg::Header h;
    h.stamp(common::from_nanoseconds(stamp_ns));
    ack_pub_.publish(std::move(h));
  }

  /// The text reports (also every write_every_n_frames frames, so a killed run leaves one); the plots only at the
  /// end (`with_plots`): redrawing up to kMaxPlotPoints points per series every few frames would be wasted work.
  void write_reports(bool with_plots = false) {
    write_text_file(p_.out_dir + "/summary.json", summary_json(result_));
    write_text_file(p_.out_dir + "/report.md", report_markdown(result_));
    if (!with_plots) return;
    try {
      write_plots(result_, p_.out_dir);
    } catch (const std::exception& e) {
      count("plot_errors");
      logger().warn(std::string("plots: ") + e.what());
    }
  }
  /// The ranging plot keeps this many matches per series (the CSV keeps all).
  static constexpr std::size_t kMaxPlotPoints = 50000;

  Params p_;
  IcpParams icp_params_;
  EvaluationResult result_;
  std::map<int64_t, Pending> pending_;
  std::string csv_path_;
  std::ofstream csv_;
  runtime::Publisher<std_msgs::msg::Header> ack_pub_;
  std::map<int64_t, std::shared_ptr<const corn_msgs::msg::GroundTruth>> truth_objects_;
  std::vector<std::pair<std::size_t, std::shared_ptr<const corn_msgs::msg::CornFeatures>>> features_;
  std::ofstream ranging_csv_;
  std::vector<std::pair<std::size_t, std::shared_ptr<const corn_msgs::msg::StalkArray>>> stalk_frames_;
  std::vector<std::shared_ptr<const corn_msgs::msg::StalkTracks>> track_frames_;
  std::vector<std::shared_ptr<const corn_msgs::msg::RowLines>> row_frames_;
  std::ofstream stalk_csv_, track_csv_, odom_csv_, row_csv_;
};

}  // namespace cornfusion::evaluation

CORNFUSION_REGISTER_COMPONENT(cornfusion::evaluation::Evaluator)
