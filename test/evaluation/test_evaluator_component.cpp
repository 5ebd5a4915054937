// The Evaluator component in a container: frames published by a test source (truth images, GroundTruth,
// two instance series) are paired by stamp and scored, incomplete frames are counted, and the report
// files hold the expected figures.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <tuple>
#include <utility>
#include <vector>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "corn_msgs/msg/GroundTruth.h"
#include "corn_msgs/msg/InstanceArray.h"
#include "corn_msgs/msg/StalkArray.h"
#include "corn_msgs/msg/StalkTracks.h"
#include "cornfusion/common/image.hpp"
#include "cornfusion/common/instances.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "sensor_msgs/msg/Image.h"

namespace {

using cornfusion::common::Instance;
using cornfusion::common::InstanceSet;
using cornfusion::common::ObjectClass;
using cornfusion::runtime::Component;
using cornfusion::runtime::ComponentContext;
using cornfusion::runtime::ComponentOptions;
using cornfusion::runtime::Container;
using cornfusion::runtime::ContainerOptions;
using cornfusion::runtime::ParamValues;
using cornfusion::runtime::Qos;

constexpr int kW = 64, kH = 48;
constexpr const char* kClass = "cornfusion::evaluation::Evaluator";

/// Publishes, per frame k (stamp k ms): one truth leaf (id 5, the left half of the image, 768 px) and two
/// series: "raw" recognises it in frame 0 only (two halves in frame 1, nothing in frame 2), "post" in frames
/// 0 and 1. Frame 3 has no "post" message: it must be counted incomplete, not scored.
class Source : public Component {
 public:
  explicit Source(const ComponentContext& ctx) : Component(ctx) {
    ids_ = publisher<sensor_msgs::msg::Image>("/ground_truth/instance_image", Qos::sensor_data());
    cls_ = publisher<sensor_msgs::msg::Image>("/ground_truth/class_image", Qos::sensor_data());
    gt_ = publisher<corn_msgs::msg::GroundTruth>("/ground_truth/frame", Qos::reliable());
    raw_ = publisher<corn_msgs::msg::InstanceArray>("/raw", Qos::reliable());
    post_ = publisher<corn_msgs::msg::InstanceArray>("/post", Qos::reliable());
  }
  void publish_frame(int k, int raw_parts, int post_parts, bool with_post) {
    std_msgs::msg::Header h;
    h.stamp(cornfusion::common::from_nanoseconds(int64_t{k} * 1'000'000));
    cv::Mat ids = cv::Mat::zeros(kH, kW, CV_32SC1), cls = cv::Mat::zeros(kH, kW, CV_8UC1);
    ids(cv::Rect(0, 0, 32, 24)).setTo(5);
    cls(cv::Rect(0, 0, 32, 24)).setTo(1);
    ids_.publish(cornfusion::common::from_mat(ids, "32SC1", h));
    cls_.publish(cornfusion::common::from_mat(cls, "mono8", h));
    corn_msgs::msg::GroundTruth gt;
    gt.header(h);
    gt.site(static_cast<uint32_t>(1 + k % 2));
    gt_.publish(std::move(gt));
    raw_.publish(cornfusion::common::to_msg(series(raw_parts), h));
    if (with_post) post_.publish(cornfusion::common::to_msg(series(post_parts), h));
  }

 private:
  /// 0: nothing; 1: the leaf whole; 2: its two halves as two instances.
  static InstanceSet series(int parts) {
    InstanceSet s;
    s.image_width = kW;
    s.image_height = kH;
    auto rect = [](int x0, int x1, uint32_t id) {
      Instance in;
      in.id = id;
      in.object_class = ObjectClass::kLeaf;
      in.score = 0.9f;
      in.box = cv::Rect(x0, 0, x1 - x0 + 1, 24);
      const auto a = static_cast<float>(x0), b = static_cast<float>(x1);
      in.contours = {{{a, 0.f}, {b, 0.f}, {b, 23.f}, {a, 23.f}}};
      return in;
    };
    if (parts == 1) s.instances = {rect(0, 31, 1)};
    if (parts == 2) s.instances = {rect(0, 15, 1), rect(16, 31, 2)};
    return s;
  }
  cornfusion::runtime::Publisher<sensor_msgs::msg::Image> ids_, cls_;
  cornfusion::runtime::Publisher<corn_msgs::msg::GroundTruth> gt_;
  cornfusion::runtime::Publisher<corn_msgs::msg::InstanceArray> raw_, post_;
};

class EvaluatorComponentTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  }
  void SetUp() override {
    ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(kClass), nullptr)
        << "libcornfusion_evaluation_components.so not found in " << CORNFUSION_BINARY_DIR << "/lib/components";
    out_ = std::filesystem::temp_directory_path() /
           ("cornfusion_eval_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(out_);
  }
  void TearDown() override { std::filesystem::remove_all(out_); }
  std::filesystem::path out_;
};

std::string read(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST_F(EvaluatorComponentTest, ScoresPairedFramesAndCountsIncompleteOnes) {
  {
    ContainerOptions o;
    o.dds.enabled = false;
    o.diagnostics_period_s = 0.0;
    Container c(o);
    ComponentOptions so;
    so.name = "source";
    auto& source = static_cast<Source&>(
        c.add_factory([](const ComponentContext& ctx) { return std::make_unique<Source>(ctx); }, so));
    ComponentOptions eo;
    eo.name = "evaluator";
    eo.parameters = ParamValues{{"scenario", std::string("unit")},
                                {"out_dir", out_.string()},
                                {"instance_topics", std::vector<std::string>{"/raw", "/post"}},
                                {"instance_labels", std::vector<std::string>{"raw", "post"}},
                                {"group_by", std::string("site")},
                                {"max_pending_frames", int64_t{2}}};
    auto& evaluator = c.add(kClass, eo);
    c.start();
    source.publish_frame(0, 1, 1, true);
    source.publish_frame(1, 2, 1, true);
    source.publish_frame(2, 0, 1, true);
    source.publish_frame(3, 1, 1, false);  // never complete: dropped once 2 newer frames wait
    source.publish_frame(4, 1, 1, false);
    source.publish_frame(5, 1, 1, false);
    auto counter = [&](const char* name) {
      const auto m = evaluator.counters();
      return m.count(name) != 0 ? m.at(name) : uint64_t{0};
    };
    ASSERT_TRUE(Container::wait_for([&] { return counter("frames_evaluated") == 3 && counter("frames_incomplete") >= 1; },
                                    std::chrono::seconds(20)));
    c.shutdown(true);
  }  // the Evaluator writes its report when destroyed
  const auto summary = nlohmann::json::parse(read(out_ / "summary.json"));
  EXPECT_EQ(summary["scenario"], "unit");
  EXPECT_EQ(summary["frames_evaluated"], 3);
  EXPECT_GE(summary["frames_incomplete"].get<int>(), 1);
  EXPECT_NEAR(summary["icp_raw_pct"].get<double>(), 100.0 / 3.0, 1e-9);
  EXPECT_NEAR(summary["icp_post_pct"].get<double>(), 100.0, 1e-9);
  EXPECT_EQ(summary["icp_raw_counted"], 3);
  EXPECT_DOUBLE_EQ(summary["paper"]["icp_field_raw_pct"].get<double>(), 80.4);
  // One CSV row per frame, series and leaf: 3 frames x 2 series. A half covers 18 of 32 columns within the
  // 2 px boundary tolerance: coverage 0.5625, IoU 0.5.
  const std::string csv = read(out_ / "icp_frames.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 6);
  EXPECT_NE(csv.find("1000000,2,0,raw,5,768,0.5625,0.5,2,0"), std::string::npos) << csv;
  // The report's table has the two sites and the overall line.
  const std::string md = read(out_ / "report.md");
  EXPECT_NE(md.find("| site | raw (/raw) | post (/post) | leaf-frames |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 1 | 50.0 % | 100.0 % | 2 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| **all** | **33.3 %** | **100.0 %** | 3 |"), std::string::npos) << md;
}

/// Stalk scoring: per frame k (stamp k ms, site 1 + k % 2) a GroundTruth with plant 1's stalk (truth id 10), plant
/// 2's stalk (20) and a leaf (11); two StalkArray series with known outcomes (oracle ids truth * 256 + piece):
///   "fill": frame 0 both plants clustered; frame 1 plant 1 split in two stalks; frame 2 one stalk holding both.
///   "base": frame 0 plant 1 split, plant 2 clustered; frames 1, 2 no stalk (both missed).
/// StalkTracks: plant 1 always track 1; plant 2 track 2, then 3 (one id switch).
class StalkSource : public Component {
 public:
  explicit StalkSource(const ComponentContext& ctx) : Component(ctx) {
    gt_ = publisher<corn_msgs::msg::GroundTruth>("/ground_truth/frame", Qos::reliable());
    fill_ = publisher<corn_msgs::msg::StalkArray>("/fill", Qos::reliable());
    base_ = publisher<corn_msgs::msg::StalkArray>("/base", Qos::reliable());
    tracks_ = publisher<corn_msgs::msg::StalkTracks>("/tracks", Qos::reliable());
  }
  static constexpr uint32_t kP1a = 10 * 256, kP1b = 10 * 256 + 1, kP2 = 20 * 256;
  void publish_frame(int k) {
    std_msgs::msg::Header h;
    h.stamp(cornfusion::common::from_nanoseconds(int64_t{k} * 1'000'000));
    corn_msgs::msg::GroundTruth gt;
    gt.header(h);
    gt.site(static_cast<uint32_t>(1 + k % 2));
    for (const auto& [truth_id, cls, plant] : {std::tuple<uint32_t, uint8_t, uint32_t>{10, 2, 1}, {20, 2, 2}, {11, 1, 1}}) {
      corn_msgs::msg::GroundTruthObject o;
      o.instance_id(truth_id);
      o.object_class(cls);
      o.plant_id(plant);
      gt.objects().push_back(o);
    }
    gt_.publish(std::move(gt));
    const std::vector<std::vector<uint32_t>> fill = k == 0   ? std::vector<std::vector<uint32_t>>{{kP1a, kP1b}, {kP2}}
                                                    : k == 1 ? std::vector<std::vector<uint32_t>>{{kP1a}, {kP1b}, {kP2}}
                                                             : std::vector<std::vector<uint32_t>>{{kP1a, kP1b, kP2}};
    const std::vector<std::vector<uint32_t>> base =
        k == 0 ? std::vector<std::vector<uint32_t>>{{kP1a}, {kP1b}, {kP2}} : std::vector<std::vector<uint32_t>>{};
    fill_.publish(array(h, fill));
    base_.publish(array(h, base));
    corn_msgs::msg::StalkTracks t;
    t.header(h);
    for (const auto& [track, fragments] : {std::pair<uint32_t, std::vector<uint32_t>>{1, {kP1a, kP1b}},
                                           {k == 0 ? 2u : 3u, {kP2}}}) {
      corn_msgs::msg::StalkTrack tr;
      tr.track_id(track);
      tr.stalk_id(fragments.front());
      tr.fragment_ids(fragments);
      t.tracks().push_back(tr);
    }
    corn_msgs::msg::StalkTrack old;  // a track not seen in this frame: not scored
    old.track_id(9);
    old.frames_since_seen(4);
    t.tracks().push_back(old);
    tracks_.publish(std::move(t));
  }

 private:
  static corn_msgs::msg::StalkArray array(const std_msgs::msg::Header& h, const std::vector<std::vector<uint32_t>>& stalks) {
    corn_msgs::msg::StalkArray a;
    a.header(h);
    a.instance_ids_in({kP1a, kP1b, kP2});
    for (const auto& f : stalks) {
      corn_msgs::msg::Stalk s;
      s.id(f.front());
      s.fragment_ids(f);
      a.stalks().push_back(s);
    }
    return a;
  }
  cornfusion::runtime::Publisher<corn_msgs::msg::GroundTruth> gt_;
  cornfusion::runtime::Publisher<corn_msgs::msg::StalkArray> fill_, base_;
  cornfusion::runtime::Publisher<corn_msgs::msg::StalkTracks> tracks_;
};

TEST_F(EvaluatorComponentTest, ScoresStalkClusteringAndTrackIds) {
  {
    ContainerOptions o;
    o.dds.enabled = false;
    o.diagnostics_period_s = 0.0;
    Container c(o);
    ComponentOptions eo;
    eo.name = "evaluator";
    eo.parameters = ParamValues{{"scenario", std::string("unit")},
                                {"out_dir", out_.string()},
                                {"stalk_topics", std::vector<std::string>{"/fill", "/base"}},
                                {"stalk_labels", std::vector<std::string>{"fill", "base"}},
                                {"stalk_track_topic", std::string("/tracks")},
                                {"group_by", std::string("site")}};
    auto& evaluator = c.add(kClass, eo);
    ComponentOptions so;
    so.name = "source";
    auto& source = static_cast<StalkSource&>(
        c.add_factory([](const ComponentContext& ctx) { return std::make_unique<StalkSource>(ctx); }, so));
    c.start();
    for (int k = 0; k < 3; ++k) source.publish_frame(k);
    auto counter = [&](const char* name) {
      const auto m = evaluator.counters();
      return m.count(name) != 0 ? m.at(name) : uint64_t{0};
    };
    ASSERT_TRUE(Container::wait_for([&] { return counter("stalk_frames_scored") == 6 && counter("track_frames_scored") == 3; },
                                    std::chrono::seconds(20)));
    c.shutdown(true);
  }
  const auto summary = nlohmann::json::parse(read(out_ / "summary.json"));
  EXPECT_EQ(summary["stalks_total"]["fill"], 6);
  EXPECT_EQ(summary["stalks_clustered"]["fill"], 3);  // frame 0: both; frame 1: plant 2
  EXPECT_EQ(summary["stalks_clustered"]["base"], 1);  // frame 0: plant 2
  EXPECT_EQ(summary["stalk_outcomes"]["fill"]["split"], 1);
  EXPECT_EQ(summary["stalk_outcomes"]["fill"]["merged"], 2);
  EXPECT_EQ(summary["stalk_outcomes"]["base"]["missed"], 4);
  EXPECT_EQ(summary["stalk_outcomes"]["base"]["split"], 1);
  // (site, plant): fill (1, 1) 1/2, (1, 2) 1/2, (2, 1) 0/1, (2, 2) 1/1.
  EXPECT_EQ(summary["stalk_groups_total"]["fill"], 4);
  EXPECT_EQ(summary["stalk_groups_clustered"]["fill"], 1);
  EXPECT_EQ(summary["stalk_groups_clustered_every_frame"]["fill"], 1);
  EXPECT_EQ(summary["stalk_plants_clustered"]["fill"], 2);
  EXPECT_EQ(summary["stalk_plants_clustered"]["base"], 1);
  EXPECT_EQ(summary["stalk_plants_total"]["base"], 2);
  EXPECT_EQ(summary["stalk_tracks"]["plants"], 2);
  EXPECT_EQ(summary["stalk_tracks"]["plants_with_one_id"], 1);
  EXPECT_EQ(summary["stalk_tracks"]["id_switches"], 1);
  EXPECT_EQ(summary["stalk_tracks"]["frames"], 3);
  EXPECT_EQ(summary["paper"]["stalks_turntable_clustered"], 69);
  const std::string csv = read(out_ / "stalk_frames.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 12);  // 3 frames x 2 series x 2 plants
  EXPECT_NE(csv.find("1000000,2,0,fill,1,2,2,0,0,0,split"), std::string::npos) << csv;
  EXPECT_NE(csv.find("2000000,1,0,fill,2,1,1,0,2,2560,merged"), std::string::npos) << csv;
  const std::string tracks = read(out_ / "stalk_tracks.csv");
  EXPECT_NE(tracks.find("1000000,2,0,2,3"), std::string::npos) << tracks;
  const std::string md = read(out_ / "report.md");
  EXPECT_NE(md.find("| site | fill (/fill) | base (/base) | plant-frames |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 2 | 1/2 (50.0 %) | 0/2 (0.0 %) | 2 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| **all** | **3/6 (50.0 %)** | **1/6 (16.7 %)** | 6 |"), std::string::npos) << md;
  EXPECT_NE(md.find("1 id switches"), std::string::npos) << md;
}

TEST_F(EvaluatorComponentTest, RefusesLabelsThatDoNotMatchTheTopics) {
  ContainerOptions o;
  o.dds.enabled = false;
  Container c(o);
  ComponentOptions eo;
  eo.name = "evaluator";
  eo.parameters = ParamValues{{"out_dir", out_.string()},
                              {"instance_topics", std::vector<std::string>{"/a", "/b"}},
                              {"instance_labels", std::vector<std::string>{"a"}}};
  EXPECT_THROW(c.add(kClass, eo), std::exception);
  eo.parameters = ParamValues{{"out_dir", out_.string()},
                              {"stalk_topics", std::vector<std::string>{"/a", "/b"}},
                              {"stalk_labels", std::vector<std::string>{"a"}}};
  EXPECT_THROW(c.add(kClass, eo), std::exception);
}

}  // namespace
