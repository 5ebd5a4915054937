// Recorder and Player components (loaded from lib/components by class name) in real graphs:
// record -> file -> play gives the same messages (bytes) with their timing; bad files are errors that
// the player counts while it plays what it can. Containers without DDS (in-process delivery only).
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "cornfusion/recording/mcap.hpp"
#include "cornfusion/recording/ros2_bag.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/message_types.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "rosgraph_msgs/msg/Clock.h"
#include "sensor_msgs/msg/Imu.h"
#include "sensor_msgs/msg/PointCloud2.h"

namespace fs = std::filesystem;
using cornfusion::runtime::Component;
using cornfusion::runtime::ComponentContext;
using cornfusion::runtime::ComponentOptions;
using cornfusion::runtime::Container;
using cornfusion::runtime::ContainerOptions;
using cornfusion::runtime::ParamValues;
using cornfusion::runtime::Qos;
using namespace cornfusion::recording;
using namespace std::chrono_literals;

namespace {

constexpr const char* kRecorder = "cornfusion::recording::Recorder";
constexpr const char* kPlayer = "cornfusion::recording::Player";
constexpr uint64_t kT0 = 5'000'000'000;  // sim time of the first message [ns]
constexpr uint64_t kStep = 20'000'000;   // between messages [ns]

std::vector<uint8_t> cdr(const char* type, const void* m) {
  std::vector<uint8_t> b;
  cornfusion::runtime::find_message_type(type)->serialize(m, b);
  return b;
}

/// Publishes what the test tells it to, and /clock.
class Source : public Component {
 public:
  explicit Source(const ComponentContext& ctx) : Component(ctx) {
    clock = publisher<rosgraph_msgs::msg::Clock>("/clock");
    imu = publisher<sensor_msgs::msg::Imu>("/imu/data", Qos::reliable());
    cloud = publisher<sensor_msgs::msg::PointCloud2>("/lidar/points", Qos::sensor_data());
  }
  cornfusion::runtime::Publisher<rosgraph_msgs::msg::Clock> clock;
  cornfusion::runtime::Publisher<sensor_msgs::msg::Imu> imu;
  cornfusion::runtime::Publisher<sensor_msgs::msg::PointCloud2> cloud;
};

/// Keeps what arrives: CDR bytes, the graph's (sim) time and the wall time at arrival.
class Sink : public Component {
 public:
  struct Got {
    std::string topic;
    std::vector<uint8_t> bytes;
    int64_t sim_ns;
    std::chrono::steady_clock::time_point wall;
  };
  explicit Sink(const ComponentContext& ctx) : Component(ctx) {
    auto r = Qos::reliable();
    r.depth = 1000;  // nothing dropped however fast the player plays
    subscribe<sensor_msgs::msg::Imu>("/imu/data", r, [this](std::shared_ptr<const sensor_msgs::msg::Imu> m) {
      keep("/imu/data", cdr("sensor_msgs/msg/Imu", m.get()));
    });
    auto q = Qos::sensor_data();
    q.depth = 1000;
    subscribe<sensor_msgs::msg::PointCloud2>("/lidar/points", q, [this](std::shared_ptr<const sensor_msgs::msg::PointCloud2> m) {
      keep("/lidar/points", cdr("sensor_msgs/msg/PointCloud2", m.get()));
    });
  }
  std::vector<Got> got() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return got_;
  }
  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return got_.size();
  }

 private:
  void keep(const std::string& topic, std::vector<uint8_t> b) {
    std::lock_guard<std::mutex> lock(mutex_);
    got_.push_back({topic, std::move(b), now(), std::chrono::steady_clock::now()});
  }
  mutable std::mutex mutex_;
  std::vector<Got> got_;
};

ContainerOptions options(bool sim_time) {
  ContainerOptions o;
  o.dds.enabled = false;
  o.use_sim_time = sim_time;
  o.diagnostics_period_s = 0.0;
  return o;
}

uint64_t counter(const Component& c, const std::string& name) {
  const auto m = c.counters();
  return m.count(name) ? m.at(name) : 0;
}

struct Published {
  std::string topic;
  uint64_t log_time;
  std::vector<uint8_t> bytes;
};

class RecordPlayTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  }
  void SetUp() override {
    ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(kRecorder), nullptr)
        << "libcornfusion_recording_components.so not found in " << CORNFUSION_BINARY_DIR << "/lib/components";
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("cornfusion_test_record_play_" + std::string(info->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  /// Records `n` Imu and `n` PointCloud2 messages at sim times kT0 + k * kStep (the test drives /clock),
  /// through a Recorder in a sim-time graph. Returns what was published, in order.
  std::vector<Published> record(const std::string& file, int n, const std::string& compression = "zstd",
                                std::size_t chunk_kb = 16) {
    std::vector<Published> out;
    Container c(options(true));
    ComponentOptions so;
    so.name = "source";
    auto& src = c.add<Source>(so);
    ComponentOptions ro;
    ro.name = "recorder";
    ro.parameters = ParamValues{{"output", file},
                                {"topics", std::vector<std::string>{"/imu/data", "/lidar/points"}},
                                {"compression", compression},
                                {"chunk_size_kb", static_cast<int64_t>(chunk_kb)},
                                {"discovery_period_s", 0.01}};
    auto& rec = c.add(kRecorder, ro);
    c.start();
    // Both topics subscribed by the recorder (it looks for publishers every 10 ms).
    const auto subscribed = [&] {
      int subs = 0;
      for (const auto& e : c.endpoints()) subs += !e.is_publisher && (e.topic == "/imu/data" || e.topic == "/lidar/points");
      return subs == 2;
    };
    EXPECT_TRUE(Container::wait_for(subscribed, 10s));
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int k = 0; k < n; ++k) {
      const uint64_t t = kT0 + static_cast<uint64_t>(k) * kStep;
      rosgraph_msgs::msg::Clock clk;
      clk.clock().sec(static_cast<int32_t>(t / 1'000'000'000));
      clk.clock().nanosec(static_cast<uint32_t>(t % 1'000'000'000));
      src.clock.publish(std::move(clk));
      sensor_msgs::msg::Imu imu;
      imu.header().frame_id("imu_link");
      imu.header().stamp(clk.clock());
      imu.linear_acceleration().z(9.81 + u(rng));
      for (double& x : imu.orientation_covariance()) x = u(rng);
      sensor_msgs::msg::PointCloud2 pc;
      pc.header().frame_id("lidar");
      pc.width(static_cast<uint32_t>(50 + k));
      pc.height(1);
      pc.point_step(16);
      std::vector<uint8_t> data(static_cast<std::size_t>(16 * (50 + k)));
      for (auto& x : data) x = static_cast<uint8_t>(rng());
      pc.data(std::move(data));
      out.push_back({"/imu/data", t, cdr("sensor_msgs/msg/Imu", &imu)});
      out.push_back({"/lidar/points", t, cdr("sensor_msgs/msg/PointCloud2", &pc)});
      const uint64_t before = counter(rec, "messages");
      src.imu.publish(std::move(imu));
      src.cloud.publish(std::move(pc));
      // The recorder has both before the clock moves on: log times are exactly t.
      EXPECT_TRUE(Container::wait_for([&] { return counter(rec, "messages") == before + 2; }, 10s)) << "message " << k;
    }
    return out;  // the container (and the recorder: file closed) goes here
  }

  /// Plays `file` into a sim-time graph with a Sink; waits for `expect` messages (or the end).
  std::vector<Sink::Got> play(const std::string& file, double rate, std::size_t expect, ParamValues extra = {},
                              std::map<std::string, uint64_t>* player_counters = nullptr) {
    Container c(options(true));
    ComponentOptions sk;
    sk.name = "sink";
    auto& sink = c.add<Sink>(sk);
    ComponentOptions po;
    po.name = "player";
    po.parameters = ParamValues{{"file", file}, {"rate", rate}, {"start_delay_s", 0.0}};
    for (auto& e : extra) po.parameters.push_back(e);
    auto& player = c.add(kPlayer, po);
    c.start();
    EXPECT_TRUE(Container::wait_for([&] { return sink.size() >= expect && counter(player, "passes") >= 1; }, 60s))
        << "got " << sink.size() << " of " << expect;
    EXPECT_TRUE(Container::wait_for([&] { return sink.size() >= expect; }, 10s));
    if (player_counters) *player_counters = player.counters();
    c.shutdown(true);
    return sink.got();
  }

  fs::path dir_;
};

}  // namespace

// What was published is what is played: the same bytes, in order, each topic complete; the player's
// /clock is each message's log time when it arrives (never early), and the wall-time spacing is the
// recorded spacing / rate (never early; late by scheduling only).
TEST_F(RecordPlayTest, PlayBackGivesTheRecordedMessagesWithTheirTiming) {
  const std::string f = path("run.mcap");
  const int n = 40;
  const auto published = record(f, n);
  const McapInfo info = mcap_info(f);
  EXPECT_EQ(info.messages, 2u * n);
  EXPECT_TRUE(info.errors.empty());
  EXPECT_EQ(info.read.profile, "ros2");
  ASSERT_EQ(info.topics.size(), 2u);
  EXPECT_EQ(info.topics[0].topic, "/imu/data");
  EXPECT_EQ(info.topics[0].schema_name, "sensor_msgs/msg/Imu");
  EXPECT_EQ(info.topics[0].schema_encoding, "ros2msg");
  EXPECT_EQ(info.topics[0].message_encoding, "cdr");
  EXPECT_EQ(info.start_time, kT0);
  EXPECT_EQ(info.end_time, kT0 + (n - 1) * kStep);
  // The channels carry the publishers' QoS (rosbag2's offered_qos_profiles).
  const McapChannels ch = read_mcap_channels(f);
  for (const auto& [id, c] : ch.channels) {
    const auto q = parse_offered_qos_profiles(c.metadata.at(kOfferedQosKey));
    ASSERT_TRUE(q && q->size() == 1) << c.topic;
    EXPECT_EQ(q->front().reliable, c.topic == "/imu/data") << c.topic;
  }

  const double rate = 2.0;
  const auto got = play(f, rate, published.size());
  ASSERT_EQ(got.size(), published.size());
  for (const char* topic : {"/imu/data", "/lidar/points"}) {
    std::vector<const Published*> want;
    std::vector<const Sink::Got*> have;
    for (const auto& p : published) if (p.topic == topic) want.push_back(&p);
    for (const auto& g : got) if (g.topic == topic) have.push_back(&g);
    ASSERT_EQ(have.size(), want.size()) << topic;
    for (std::size_t k = 0; k < want.size(); ++k) {
      EXPECT_EQ(have[k]->bytes, want[k]->bytes) << topic << " message " << k;
      EXPECT_GE(have[k]->sim_ns, static_cast<int64_t>(want[k]->log_time)) << topic << " message " << k << " early in sim time";
      // Wall spacing from the first message: the recorded spacing / rate, give or take scheduling delay
      // (the first message's own delivery delay makes a later one look early by as much).
      const double expected_s = static_cast<double>(want[k]->log_time - want[0]->log_time) * 1e-9 / rate;
      const double actual_s = std::chrono::duration<double>(have[k]->wall - have[0]->wall).count();
      EXPECT_GE(actual_s, expected_s - 0.02) << topic << " message " << k << " early";
      EXPECT_LE(actual_s, expected_s + 0.5) << topic << " message " << k << " late";
    }
  }
}

TEST_F(RecordPlayTest, RecordAllTakesEveryPublishedTopic) {
  const std::string f = path("all.mcap");
  {
    Container c(options(false));
    ComponentOptions so;
    so.name = "source";
    auto& src = c.add<Source>(so);
    ComponentOptions ro;
    ro.name = "recorder";
    ro.parameters = ParamValues{{"output", f}, {"all", true}, {"exclude", std::vector<std::string>{"/clock"}},
                                {"discovery_period_s", 0.01}};
    auto& rec = c.add(kRecorder, ro);
    c.start();
    const auto subscribed = [&] {
      int subs = 0;
      for (const auto& e : c.endpoints()) subs += !e.is_publisher;
      return subs == 2;
    };
    ASSERT_TRUE(Container::wait_for(subscribed, 10s));
    src.imu.publish(sensor_msgs::msg::Imu());
    src.cloud.publish(sensor_msgs::msg::PointCloud2());
    ASSERT_TRUE(Container::wait_for([&] { return counter(rec, "messages") == 2; }, 10s));
  }
  const McapInfo info = mcap_info(f);
  EXPECT_EQ(info.messages, 2u);
  ASSERT_EQ(info.topics.size(), 2u);  // /clock excluded
  EXPECT_EQ(info.topics[1].topic, "/lidar/points");
}

TEST_F(RecordPlayTest, TruncatedRecordingPlaysItsCompleteChunks) {
  const std::string f = path("cut.mcap");
  const auto published = record(f, 30, "lz4", 4);  // 4 KiB chunks: several
  // Cut the file in the middle of its last third: no summary, no Footer, a partial chunk.
  const auto size = fs::file_size(f);
  fs::resize_file(f, size * 2 / 3);
  const McapInfo info = mcap_info(f);
  ASSERT_TRUE(info.read.truncated);
  ASSERT_GT(info.messages, 0u);
  ASSERT_LT(info.messages, published.size());
  std::map<std::string, uint64_t> counters;
  const auto got = play(f, 50.0, info.messages, {}, &counters);
  EXPECT_EQ(got.size(), info.messages);
  EXPECT_EQ(counters["truncated"], info.errors.empty() ? 0u : 1u);  // a cut inside a record is reported
  for (std::size_t k = 0; k < got.size(); ++k) {
    bool found = false;
    for (const auto& p : published) found = found || (p.topic == got[k].topic && p.bytes == got[k].bytes);
    EXPECT_TRUE(found) << "message " << k;
  }
}

TEST_F(RecordPlayTest, DamagedChunkIsCountedAndTheRestPlays) {
  const std::string f = path("damaged.mcap");
  record(f, 30, "none", 4);
  struct Chunks : McapVisitor {
    std::vector<McapChunkInfo> all;
    void on_chunk(const McapChunkInfo& c) override { all.push_back(c); }
  } chunks;
  read_mcap(f, chunks);
  ASSERT_GE(chunks.all.size(), 3u);
  {
    std::fstream io(f, std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(static_cast<std::streamoff>(chunks.all[1].offset + 60));
    io.put('\x7f');
  }
  const McapInfo info = mcap_info(f);
  ASSERT_FALSE(info.errors.empty());
  std::map<std::string, uint64_t> counters;
  const auto got = play(f, 50.0, info.messages, {}, &counters);
  EXPECT_EQ(got.size(), info.messages);
  EXPECT_GE(counters["crc_mismatch"], 1u);
}

TEST_F(RecordPlayTest, LoopPlaysAgainWithIncreasingClock) {
  const std::string f = path("loop.mcap");
  const auto published = record(f, 5);
  Container c(options(true));
  ComponentOptions sk;
  sk.name = "sink";
  auto& sink = c.add<Sink>(sk);
  ComponentOptions po;
  po.name = "player";
  po.parameters = ParamValues{{"file", f}, {"rate", 20.0}, {"start_delay_s", 0.0}, {"loop", true},
                              {"topics", std::vector<std::string>{"/imu/data"}}};
  auto& player = c.add(kPlayer, po);
  c.start();
  ASSERT_TRUE(Container::wait_for([&] { return sink.size() >= 15; }, 30s));
  c.shutdown(true);
  const auto got = sink.got();
  for (std::size_t k = 1; k < got.size(); ++k) {
    EXPECT_EQ(got[k].topic, "/imu/data");
    EXPECT_GE(got[k].sim_ns, got[k - 1].sim_ns) << "message " << k;
    EXPECT_EQ(got[k].bytes, published[2 * (k % 5)].bytes) << "message " << k;
  }
  EXPECT_GE(counter(player, "passes"), 2u);
  // Message 10 is the first of the third pass: two recording lengths (4 steps) later.
  EXPECT_GE(got[10].sim_ns, static_cast<int64_t>(kT0 + 8 * kStep));
}

TEST_F(RecordPlayTest, PlayerRejectsAFileThatIsNotMcap) {
  {
    std::ofstream out(path("not.mcap"));
    out << "not an mcap file";
  }
  Container c(options(true));
  ComponentOptions po;
  po.name = "player";
  po.parameters = ParamValues{{"file", path("not.mcap")}};
  try {
    c.add(kPlayer, po);
    ADD_FAILURE() << "a player on a text file";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("not an MCAP file"), std::string::npos) << e.what();
  }
  po.parameters = ParamValues{{"file", path("missing.mcap")}};
  EXPECT_THROW(c.add(kPlayer, po), std::exception);
}

TEST_F(RecordPlayTest, RecorderRejectsAnUnwritableOutput) {
  Container c(options(false));
  ComponentOptions ro;
  ro.name = "recorder";
  ro.parameters = ParamValues{{"output", path("no/such/dir/x.mcap")}, {"all", true}};
  EXPECT_THROW(c.add(kRecorder, ro), std::exception);
  ro.parameters = ParamValues{{"output", path("x.mcap")}};  // neither topics nor all
  EXPECT_THROW(c.add(kRecorder, ro), std::invalid_argument);
}

// A recorder killed with SIGKILL while recording (the helper process) leaves a file that reads up to its
// last complete chunk: no errors but the cut, and the messages read are 0, 1, 2, ... without a gap.
TEST_F(RecordPlayTest, KilledRecorderLeavesAReadableFile) {
  const std::string f = path("killed.mcap");
  pid_t pid = 0;
  char* const argv[] = {const_cast<char*>(KILL_HELPER), const_cast<char*>(f.c_str()), nullptr};
  ASSERT_EQ(posix_spawn(&pid, KILL_HELPER, nullptr, nullptr, argv, environ), 0);
  // Killed once several chunks (2 KiB each, flushed every 50 ms) are in the file.
  const bool grew = Container::wait_for([&] { std::error_code ec; return fs::file_size(f, ec) > 40000 && !ec; }, 60s);
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(grew) << "the helper did not record";
  ASSERT_TRUE(WIFSIGNALED(status));
  struct Read : McapVisitor {
    std::vector<std::string> frames;
    std::vector<McapErrc> errors;
    void on_message(const McapMessage& m) override {
      const auto msg = cornfusion::runtime::find_message_type("sensor_msgs/msg/Imu")->deserialize(m.data, m.size);
      frames.push_back(std::static_pointer_cast<const sensor_msgs::msg::Imu>(msg)->header().frame_id());
    }
    void on_error(const McapError& e) override { errors.push_back(e.code()); }
  } r;
  const McapReadResult res = read_mcap(f, r);
  EXPECT_TRUE(res.truncated);
  for (McapErrc e : r.errors) EXPECT_EQ(e, McapErrc::kTruncated);
  ASSERT_GT(r.frames.size(), 100u);
  for (std::size_t k = 0; k < r.frames.size(); ++k) ASSERT_EQ(r.frames[k], std::to_string(k));
  // And it plays.
  const auto got = play(f, 100.0, r.frames.size());
  EXPECT_EQ(got.size(), r.frames.size());
}
