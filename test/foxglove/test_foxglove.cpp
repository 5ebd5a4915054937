// The Foxglove WebSocket bridge (components/foxglove): protocol messages and frames; the Bridge component in
// a graph, with websocketpp clients: subprotocol, serverInfo, advertise with ros2msg schemas, subscribe,
// message data; a stalled client (its socket no longer read) does not slow the publisher: every message is
// published and handled while that client's frames are dropped, and a healthy client still gets them all.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include <websocketpp/client.hpp>
#include <websocketpp/config/asio_no_tls_client.hpp>

#include "cornfusion/foxglove/protocol.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/message_types.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "rosgraph_msgs/msg/Clock.h"
#include "sensor_msgs/msg/Imu.h"
#include "sensor_msgs/msg/PointCloud2.h"

using json = nlohmann::json;
using namespace cornfusion;
using namespace std::chrono_literals;

namespace {

constexpr const char* kBridge = "cornfusion::foxglove::Bridge";

using WsClient = websocketpp::client<websocketpp::config::asio_client>;

/// A Foxglove client: connects with the subprotocol, keeps text messages and binary frames.
class Client {
 public:
  explicit Client(uint16_t port, const std::string& subprotocol = foxglove::kSubprotocol) {
    c_.clear_access_channels(websocketpp::log::alevel::all);
    c_.clear_error_channels(websocketpp::log::elevel::all);
    c_.init_asio();
    c_.set_open_handler([this](websocketpp::connection_hdl) { set([&] { open_ = true; }); });
    c_.set_fail_handler([this](websocketpp::connection_hdl) { set([&] { failed_ = true; }); });
    c_.set_close_handler([this](websocketpp::connection_hdl) { set([&] { closed_ = true; }); });
    c_.set_message_handler([this](websocketpp::connection_hdl, WsClient::message_ptr m) {
      set([&] {
        if (m->get_opcode() == websocketpp::frame::opcode::text) {
          texts_.push_back(json::parse(m->get_payload()));
        } else {
          const std::string& p = m->get_payload();
          frames_.emplace_back(p.begin(), p.end());
        }
      });
    });
    websocketpp::lib::error_code ec;
    con_ = c_.get_connection("ws://127.0.0.1:" + std::to_string(port), ec);
    if (ec) throw std::runtime_error(ec.message());
    if (!subprotocol.empty()) con_->add_subprotocol(subprotocol);
    c_.connect(con_);
    thread_ = std::thread([this] { c_.run(); });
  }
  ~Client() {
    c_.stop();
    if (thread_.joinable()) thread_.join();
  }

  /// Stops reading: the I/O thread ends, the socket stays open and unread (a stalled client).
  void stall() {
    c_.stop();
    if (thread_.joinable()) thread_.join();
  }
  void send(const json& j) {
    websocketpp::lib::error_code ec;
    c_.send(con_->get_handle(), j.dump(), websocketpp::frame::opcode::text, ec);
  }
  template <typename P>
  bool wait(P pred, std::chrono::milliseconds timeout = 10s) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return pred(); });
  }
  // State: read inside wait()'s predicate (under the lock) or through the copies below.
  bool open_ = false, failed_ = false, closed_ = false;
  std::vector<json> texts_;
  std::vector<std::vector<uint8_t>> frames_;
  std::vector<json> texts() {
    std::lock_guard<std::mutex> lock(mutex_);
    return texts_;
  }
  std::vector<std::vector<uint8_t>> frames() {
    std::lock_guard<std::mutex> lock(mutex_);
    return frames_;
  }

 private:
  template <typename F>
  void set(F f) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      f();
    }
    cv_.notify_all();
  }
  WsClient c_;
  WsClient::connection_ptr con_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable cv_;
};

class Source : public runtime::Component {
 public:
  explicit Source(const runtime::ComponentContext& ctx) : Component(ctx) {
    imu = publisher<sensor_msgs::msg::Imu>("/imu/data", runtime::Qos::sensor_data());
    cloud = publisher<sensor_msgs::msg::PointCloud2>("/lidar/points", runtime::Qos::sensor_data());
  }
  runtime::Publisher<sensor_msgs::msg::Imu> imu;
  runtime::Publisher<sensor_msgs::msg::PointCloud2> cloud;
};

/// A port nobody listens on now (bind to 0, read it, close).
uint16_t free_port() {
  asio::io_context io;
  asio::ip::tcp::acceptor a(io, asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  return a.local_endpoint().port();
}

uint64_t counter(const runtime::Component& c, const std::string& name) {
  const auto m = c.counters();
  return m.count(name) ? m.at(name) : 0;
}

uint32_t le32(const std::vector<uint8_t>& f, std::size_t at) {
  uint32_t v;
  std::memcpy(&v, f.data() + at, 4);
  return v;
}

class BridgeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  }
  void SetUp() override {
    ASSERT_NE(runtime::ComponentRegistry::instance().find(kBridge), nullptr);
    runtime::ContainerOptions o;
    o.dds.enabled = false;
    o.diagnostics_period_s = 0.0;
    c_ = std::make_unique<runtime::Container>(o);
    runtime::ComponentOptions so;
    so.name = "source";
    src_ = &c_->add<Source>(so);
    port_ = free_port();
    runtime::ComponentOptions bo;
    bo.name = "bridge";
    bo.parameters = {{"port", static_cast<int64_t>(port_)}, {"discovery_period_s", 0.01}, {"max_client_queue_kb", int64_t{512}}};
    bridge_ = &c_->add(kBridge, bo);
    c_->start();
  }
  void TearDown() override { c_.reset(); }

  /// Connects, waits for serverInfo and both channels, subscribes (id `sub`) to `topic`.
  uint32_t subscribe(Client& cl, const std::string& topic, uint32_t sub) {
    EXPECT_TRUE(cl.wait([&] {
      std::size_t channels = 0;
      for (const json& t : cl.texts_) {
        if (t.value("op", "") == "advertise") channels += t["channels"].size();
      }
      return channels == 2;
    }));
    uint32_t id = 0;
    for (const json& t : cl.texts()) {
      if (t.value("op", "") != "advertise") continue;
      for (const json& ch : t["channels"]) {
        if (ch["topic"] == topic) id = ch["id"];
      }
    }
    cl.send({{"op", "subscribe"}, {"subscriptions", {{{"id", sub}, {"channelId", id}}}}});
    return id;
  }

  std::unique_ptr<runtime::Container> c_;
  Source* src_ = nullptr;
  runtime::Component* bridge_ = nullptr;
  uint16_t port_ = 0;
};

}  // namespace

TEST(FoxgloveProtocol, ServerMessagesAreTheProtocolsJson) {
  const json info = json::parse(foxglove::server_info_json("cornfusion", {"time"}, "s1"));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["capabilities"], json({"time"}));
  foxglove::ChannelInfo c;
  c.id = 3;
  c.topic = "/imu/data";
  c.schema_name = "sensor_msgs/msg/Imu";
  c.schema = "float64 x\n";
  const json adv = json::parse(foxglove::advertise_json({c}));
  EXPECT_EQ(adv["op"], "advertise");
  EXPECT_EQ(adv["channels"][0], json({{"id", 3}, {"topic", "/imu/data"}, {"encoding", "cdr"}, {"schemaName", "sensor_msgs/msg/Imu"},
                                      {"schema", "float64 x\n"}, {"schemaEncoding", "ros2msg"}}));
  EXPECT_EQ(json::parse(foxglove::unadvertise_json({3}))["channelIds"], json({3}));
  EXPECT_EQ(json::parse(foxglove::status_json(2, "x"))["level"], 2);
}

TEST(FoxgloveProtocol, ParsesSubscribeAndUnsubscribe) {
  const auto s = foxglove::parse_client_op(R"({"op":"subscribe","subscriptions":[{"id":7,"channelId":2}]})");
  EXPECT_EQ(s.kind, foxglove::ClientOp::Kind::kSubscribe);
  ASSERT_EQ(s.subscribe.size(), 1u);
  EXPECT_EQ(s.subscribe[0], std::make_pair(7u, 2u));
  const auto u = foxglove::parse_client_op(R"({"op":"unsubscribe","subscriptionIds":[7,8]})");
  EXPECT_EQ(u.unsubscribe, std::vector<uint32_t>({7, 8}));
  EXPECT_EQ(foxglove::parse_client_op(R"({"op":"advertise","channels":[]})").kind, foxglove::ClientOp::Kind::kOther);
  for (const char* bad : {"not json", "[1]", R"({"op":1})", R"({"op":"subscribe"})",
                          R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":2}]})",
                          R"({"op":"unsubscribe","subscriptionIds":["a"]})"}) {
    EXPECT_THROW(foxglove::parse_client_op(bad), std::invalid_argument) << bad;
  }
}

TEST(FoxgloveProtocol, BinaryFramesAreLittleEndian) {
  const uint8_t payload[] = {9, 8};
  const auto f = foxglove::message_data_frame(0x01020304u, 0x1122334455667788ull, payload, 2);
  EXPECT_EQ(f, std::vector<uint8_t>({0x01, 4, 3, 2, 1, 0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11, 9, 8}));
  EXPECT_EQ(foxglove::time_frame(1), std::vector<uint8_t>({0x02, 1, 0, 0, 0, 0, 0, 0, 0}));
}

TEST_F(BridgeTest, ClientWithoutTheSubprotocolIsRefused) {
  Client cl(port_, "");
  ASSERT_TRUE(cl.wait([&] { return cl.failed_ || cl.open_ || cl.closed_; }));
  EXPECT_FALSE(cl.open_);
}

TEST_F(BridgeTest, AdvertisesWithSchemasAndSendsSubscribedMessages) {
  Client cl(port_);
  ASSERT_TRUE(cl.wait([&] { return cl.open_; }));
  subscribe(cl, "/imu/data", 42);
  const auto texts = cl.texts();
  ASSERT_FALSE(texts.empty());
  EXPECT_EQ(texts.front()["op"], "serverInfo");  // first, then the channels
  EXPECT_EQ(texts.front()["capabilities"], json::array());  // wall time: no "time"
  for (const json& t : texts) {
    if (t.value("op", "") != "advertise") continue;
    for (const json& ch : t["channels"]) {
      EXPECT_EQ(ch["encoding"], "cdr");
      EXPECT_EQ(ch["schemaEncoding"], "ros2msg");
      EXPECT_EQ(ch["schema"], runtime::find_message_type(ch["schemaName"].get<std::string>())->definition);
    }
  }
  sensor_msgs::msg::Imu imu;
  imu.header().frame_id("imu_link");
  imu.linear_acceleration().z(9.81);
  std::vector<uint8_t> expected;
  runtime::find_message_type("sensor_msgs/msg/Imu")->serialize(&imu, expected);
  // The subscription takes effect on the bridge's I/O thread, after the send: publish until frames come.
  bool got = false;
  for (int i = 0; i < 500 && !got; ++i) {
    src_->imu.publish(sensor_msgs::msg::Imu(imu));
    src_->cloud.publish(sensor_msgs::msg::PointCloud2());  // not subscribed: never sent
    got = cl.wait([&] { return !cl.frames_.empty(); }, 20ms);
  }
  ASSERT_TRUE(got);
  for (const auto& f : cl.frames()) {
    ASSERT_GE(f.size(), 13u);
    EXPECT_EQ(f[0], 0x01);
    EXPECT_EQ(le32(f, 1), 42u);  // our subscription id: the Imu channel only
    EXPECT_EQ(std::vector<uint8_t>(f.begin() + 13, f.end()), expected);
  }
}

TEST_F(BridgeTest, BadClientMessagesGetAStatusAndAreCounted) {
  Client cl(port_);
  ASSERT_TRUE(cl.wait([&] { return cl.open_; }));
  cl.send(json("not an operation"));
  cl.send({{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", 999}}}}});
  ASSERT_TRUE(cl.wait([&] {
    int statuses = 0;
    for (const json& t : cl.texts_) statuses += t.value("op", "") == "status";
    return statuses == 2;
  }));
  EXPECT_TRUE(runtime::Container::wait_for([&] { return counter(*bridge_, "bad_client_messages") == 2; }, 10s));
}

// A client that stops reading: its socket's buffers fill, its queue reaches max_client_queue_kb, its frames
// are dropped. The publisher publishes all N messages and the bridge handles all N (nothing waits on the
// stalled socket); a healthy client subscribed to the same topic receives every one.
TEST_F(BridgeTest, StalledClientDropsAndNeverStallsThePublisher) {
  Client stalled(port_);
  Client healthy(port_);
  ASSERT_TRUE(stalled.wait([&] { return stalled.open_; }));
  ASSERT_TRUE(healthy.wait([&] { return healthy.open_; }));
  subscribe(stalled, "/lidar/points", 1);
  subscribe(healthy, "/lidar/points", 2);
  // Both subscriptions active: a probe message reaches both.
  sensor_msgs::msg::PointCloud2 probe;
  bool both = false;
  for (int i = 0; i < 500 && !both; ++i) {
    src_->cloud.publish(sensor_msgs::msg::PointCloud2(probe));
    both = stalled.wait([&] { return !stalled.frames_.empty(); }, 20ms) &&
           healthy.wait([&] { return !healthy.frames_.empty(); }, 20ms);
  }
  ASSERT_TRUE(both);
  stalled.stall();
  const std::size_t healthy_before = healthy.frames().size();
  const uint64_t in_before = counter(*bridge_, "messages_in");
  // N messages of 256 KiB: 50 MiB in all, far beyond a 512 KiB queue and the socket buffers.
  const int n = 200;
  sensor_msgs::msg::PointCloud2 big;
  big.data(std::vector<uint8_t>(256 * 1024, 0xAB));
  for (int i = 0; i < n; ++i) {
    big.width(static_cast<uint32_t>(i));
    src_->cloud.publish(sensor_msgs::msg::PointCloud2(big));  // returns: the publisher is never blocked
    // Pace by the healthy client (it reads): the bridge sends each message before the next one.
    ASSERT_TRUE(healthy.wait([&] { return healthy.frames_.size() >= healthy_before + static_cast<std::size_t>(i) + 1; }, 20s))
        << "message " << i;
  }
  EXPECT_EQ(counter(*bridge_, "messages_in") - in_before, static_cast<uint64_t>(n));  // every message handled
  EXPECT_TRUE(runtime::Container::wait_for([&] { return counter(*bridge_, "client_drops") > 0; }, 10s))
      << "the stalled client's frames were never dropped";
  // A probe published before `both` held may still reach the healthy client after healthy_before was taken (one
  // did on a loaded machine): the big messages are its last n frames, in publishing order.
  ASSERT_TRUE(healthy.wait([&] { return healthy.frames_.size() >= healthy_before + static_cast<std::size_t>(n); }, 20s));
  const auto frames = healthy.frames();
  for (int i = 0; i < n; ++i) {
    const auto& f = frames[frames.size() - static_cast<std::size_t>(n) + static_cast<std::size_t>(i)];
    EXPECT_EQ(le32(f, 1), 2u);
    EXPECT_GT(f.size(), 13u + 256 * 1024) << "message " << i;  // the whole cloud
  }
}

// Under sim time: serverInfo has the "time" capability and Time frames carry the graph's /clock.
TEST(BridgeSimTime, SendsTimeFramesWithTheSimClock) {
  runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  runtime::ContainerOptions o;
  o.dds.enabled = false;
  o.diagnostics_period_s = 0.0;
  o.use_sim_time = true;
  runtime::Container c(o);
  struct ClockSource : runtime::Component {
    explicit ClockSource(const runtime::ComponentContext& ctx) : Component(ctx) { pub = publisher<rosgraph_msgs::msg::Clock>("/clock"); }
    runtime::Publisher<rosgraph_msgs::msg::Clock> pub;
  };
  runtime::ComponentOptions so;
  so.name = "clock";
  auto& clk = c.add_factory([](const runtime::ComponentContext& ctx) { return std::make_unique<ClockSource>(ctx); }, so);
  const uint16_t port = free_port();
  runtime::ComponentOptions bo;
  bo.name = "bridge";
  bo.parameters = {{"port", static_cast<int64_t>(port)}, {"time_period_s", 0.01}};
  c.add(kBridge, bo);
  c.start();
  rosgraph_msgs::msg::Clock t;
  t.clock().sec(1234);
  t.clock().nanosec(5678);
  static_cast<ClockSource&>(clk).pub.publish(std::move(t));
  Client cl(port);
  ASSERT_TRUE(cl.wait([&] {
    for (const auto& f : cl.frames_) {
      uint64_t ts = 0;
      if (f.size() == 9 && f[0] == 0x02) std::memcpy(&ts, f.data() + 1, 8);
      if (ts == 1234000005678ull) return true;
    }
    return false;
  }));
  const auto texts = cl.texts();
  ASSERT_FALSE(texts.empty());
  EXPECT_EQ(texts.front()["capabilities"], json({"time"}));
}

TEST_F(BridgeTest, UnsubscribeStopsTheChannel) {
  Client cl(port_);
  ASSERT_TRUE(cl.wait([&] { return cl.open_; }));
  subscribe(cl, "/imu/data", 5);
  subscribe(cl, "/lidar/points", 6);
  const auto count = [&](uint32_t sub) {
    std::size_t n = 0;
    for (const auto& f : cl.frames_) n += f.size() >= 13 && le32(f, 1) == sub;
    return n;
  };
  // Publishes both topics until `pred` holds (under the client's lock).
  const auto publish_until = [&](auto pred) {
    for (int i = 0; i < 2000; ++i) {
      src_->imu.publish(sensor_msgs::msg::Imu());
      src_->cloud.publish(sensor_msgs::msg::PointCloud2());
      if (cl.wait(pred, 5ms)) return true;
    }
    return false;
  };
  ASSERT_TRUE(publish_until([&] { return count(5) > 0 && count(6) > 0; }));
  std::size_t base = 0;
  ASSERT_TRUE(cl.wait([&] { base = count(6); return true; }));
  cl.send({{"op", "unsubscribe"}, {"subscriptionIds", {5}}});
  ASSERT_TRUE(publish_until([&] { return count(6) >= base + 10; }));  // what was in flight has arrived
  std::size_t imu_after = 0;
  std::size_t cloud_after = 0;
  ASSERT_TRUE(cl.wait([&] { imu_after = count(5); cloud_after = count(6); return true; }));
  ASSERT_TRUE(publish_until([&] { return count(6) >= cloud_after + 30; }));
  EXPECT_TRUE(cl.wait([&] { return count(5) == imu_after; }, 0ms)) << "frames for the unsubscribed channel";
}
