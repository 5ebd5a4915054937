// Transport behaviour: zero-copy in process, serialisation only for remote readers, identical
// sequences in one process / two processes / two network-namespace "hosts", 16 MB samples,
// no double delivery, transient-local late joiners.
#include <gtest/gtest.h>

#include <sys/types.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <numeric>
#include <string>

#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/shm_cleanup.hpp"
#include "subprocess.hpp"
#include "tf2_msgs/msg/TFMessage.h"
#include "toys.hpp"

namespace cornfusion::test {
namespace {

using namespace std::chrono_literals;
using runtime::ComponentOptions;
using runtime::Container;
using runtime::ContainerOptions;

const std::string kPeer = CORNFUSION_RUNTIME_PEER;

ContainerOptions options(uint32_t domain, bool dds = true) {
  ContainerOptions o;
  o.process_name = "test";
  o.dds.enabled = dds;
  o.dds.domain_id = domain;
  o.diagnostics_period_s = 0.0;
  return o;
}

ComponentOptions named(const std::string& name, std::map<std::string, std::string> remaps = {},
                       runtime::ParamValues params = {}) {
  ComponentOptions o;
  o.name = name;
  o.ns = "/toy";
  o.remaps = std::move(remaps);
  o.parameters = std::move(params);
  return o;
}

std::vector<int32_t> iota_secs(int n, int factor = 1) {
  std::vector<int32_t> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) v[static_cast<std::size_t>(i)] = (i + 1) * factor;
  return v;
}

std::vector<int32_t> received(const Subprocess& p) {
  std::vector<int32_t> out;
  for (const auto& l : p.lines()) {
    if (l.rfind("RECV ", 0) == 0) out.push_back(std::atoi(l.c_str() + 5));
  }
  return out;
}

bool has_line(const Subprocess& p, const std::string& prefix) {
  const auto lines = p.lines();
  return std::any_of(lines.begin(), lines.end(), [&](const std::string& l) { return l.rfind(prefix, 0) == 0; });
}

/// Publishes from the test thread (not a component).
class Injector : public runtime::Component {
 public:
  explicit Injector(const runtime::ComponentContext& ctx) : Component(ctx) {
    pub = publisher<std_msgs::msg::Header>("out", keep_all_reliable());
  }
  runtime::Publisher<std_msgs::msg::Header> pub;
};

TEST(Transport, SameProcessSubscriberGetsThePublishedObject) {
  Container c(options(50, /*dds=*/false));
  auto& inj = c.add<Injector>(named("injector"));
  auto& sink = c.add<Sink>(named("sink", {{"/toy/in", "/toy/out"}}));
  c.start();
  std::vector<std::shared_ptr<const std_msgs::msg::Header>> sent;
  for (int i = 1; i <= 5; ++i) {
    auto m = std::make_shared<std_msgs::msg::Header>();
    m->stamp().sec(i);
    sent.push_back(m);
    inj.pub.publish(sent.back());
  }
  ASSERT_TRUE(Container::wait_for([&] { return sink.size() == 5; }, 5s));
  const auto addresses = sink.addresses();
  for (std::size_t i = 0; i < sent.size(); ++i) EXPECT_EQ(addresses[i], sent[i].get()) << "copy at message " << i;
  EXPECT_EQ(sink.secs(), iota_secs(5));
  EXPECT_EQ(c.counters().serialized, 0u);
}

TEST(Transport, NothingIsSerialisedWithoutRemoteReaders) {
  Container c(options(51));
  auto& inj = c.add<Injector>(named("injector"));
  auto& sink = c.add<Sink>(named("sink", {{"/toy/in", "/toy/out"}}));
  c.start();
  for (int i = 1; i <= 100; ++i) {
    auto m = std::make_shared<std_msgs::msg::Header>();
    m->stamp().sec(i);
    inj.pub.publish(m);
  }
  ASSERT_TRUE(Container::wait_for([&] { return sink.size() == 100; }, 5s));
  const auto k = c.counters();
  EXPECT_EQ(k.published, 100u);
  EXPECT_EQ(k.local_deliveries, 100u);
  EXPECT_EQ(k.serialized, 0u) << "no remote reader was matched, so nothing may be serialised";
  EXPECT_EQ(k.dds_received, 0u);
  EXPECT_EQ(sink.secs(), iota_secs(100));
}

// The toy pipeline source -> relay (x2) -> sink, placed three ways; the sink must see 2, 4, ..., 2N.
constexpr int kPipelineCount = 50;

TEST(Transport, PipelineInOneProcess) {
  Container c(options(52));
  c.add<Source>(named("source", {{"/toy/out", "/toy/raw"}}, {{"count", int64_t{kPipelineCount}}, {"wait_subscribers", int64_t{1}}}));
  c.add<Relay>(named("relay", {{"/toy/in", "/toy/raw"}}));
  auto& sink = c.add<Sink>(named("sink", {{"/toy/in", "/toy/out"}}));
  c.start();
  ASSERT_TRUE(Container::wait_for([&] { return sink.size() == kPipelineCount; }, 10s));
  EXPECT_EQ(sink.secs(), iota_secs(kPipelineCount, 2));
  EXPECT_EQ(c.counters().serialized, 0u);
}

TEST(Transport, PipelineInTwoProcesses) {
  Subprocess sink({kPeer, "--role", "sink", "--domain", "53", "--expect", std::to_string(kPipelineCount)});
  Subprocess source({kPeer, "--role", "source_relay", "--domain", "53", "--count", std::to_string(kPipelineCount)});
  ASSERT_EQ(sink.wait_exit(30s), 0) << sink.output() << source.output();
  EXPECT_EQ(received(sink), iota_secs(kPipelineCount, 2)) << sink.output();
  source.signal(SIGTERM);
  EXPECT_EQ(source.wait_exit(10s), 0) << source.output();
}

/// Two "hosts": network namespaces joined by a veth pair, UDP only.
class NetnsHosts {
 public:
  NetnsHosts() {
    const std::string id = std::to_string(getpid() % 100000);
    a_ = "cfa" + id;
    b_ = "cfb" + id;
    const std::string va = "cfva" + id, vb = "cfvb" + id;
    ok_ = run("ip netns add " + a_) && run("ip netns add " + b_) &&
          run("ip link add " + va + " type veth peer name " + vb) && run("ip link set " + va + " netns " + a_) &&
          run("ip link set " + vb + " netns " + b_) &&
          run("ip -n " + a_ + " addr add 10.213.7.1/24 dev " + va) &&
          run("ip -n " + b_ + " addr add 10.213.7.2/24 dev " + vb) && run("ip -n " + a_ + " link set " + va + " up") &&
          run("ip -n " + b_ + " link set " + vb + " up") && run("ip -n " + a_ + " link set lo up") &&
          run("ip -n " + b_ + " link set lo up");
  }
  ~NetnsHosts() {
    run("ip netns del " + a_);
    run("ip netns del " + b_);
  }
  bool ok() const { return ok_; }
  const std::string& a() const { return a_; }
  const std::string& b() const { return b_; }

 private:
  static bool run(const std::string& cmd) { return std::system((cmd + " 2>/dev/null").c_str()) == 0; }
  std::string a_, b_;
  bool ok_ = false;
};

TEST(Transport, PipelineOnTwoHostsOverUdp) {
  NetnsHosts hosts;
  if (!hosts.ok()) GTEST_SKIP() << "the kernel refused network namespaces (ip netns add): need root / CAP_NET_ADMIN";
  const std::vector<std::string> common = {"--discovery", "peers", "--transport", "udp", "--domain", "54"};
  std::vector<std::string> sink_argv = {"ip", "netns", "exec", hosts.b(), kPeer, "--role", "sink", "--expect",
                                        std::to_string(kPipelineCount), "--interface", "10.213.7.2", "--peer", "10.213.7.1"};
  std::vector<std::string> source_argv = {"ip", "netns", "exec", hosts.a(), kPeer, "--role", "source_relay", "--count",
                                          std::to_string(kPipelineCount), "--interface", "10.213.7.1", "--peer", "10.213.7.2"};
  sink_argv.insert(sink_argv.end(), common.begin(), common.end());
  source_argv.insert(source_argv.end(), common.begin(), common.end());
  Subprocess sink(sink_argv);
  Subprocess source(source_argv);
  ASSERT_EQ(sink.wait_exit(60s), 0) << sink.output() << source.output();
  EXPECT_EQ(received(sink), iota_secs(kPipelineCount, 2)) << sink.output();
  source.signal(SIGTERM);
  EXPECT_EQ(source.wait_exit(10s), 0) << source.output();
}

TEST(Transport, SixteenMegabyteSampleCrossesProcesses) {
  const int bytes = 16 * 1024 * 1024;
  Subprocess sink({kPeer, "--role", "big_sink", "--domain", "55", "--expect", "3", "--timeout", "60"});
  Subprocess source({kPeer, "--role", "big_source", "--domain", "55", "--count", "3", "--payload", std::to_string(bytes),
                     "--timeout", "60"});
  ASSERT_EQ(sink.wait_exit(90s), 0) << sink.output() << source.output();
  for (int i = 1; i <= 3; ++i) {
    EXPECT_TRUE(has_line(sink, "BIG " + std::to_string(i) + " " + std::to_string(bytes) + " ok")) << sink.output();
  }
  source.signal(SIGTERM);
  source.wait_exit(10s);
}

TEST(Transport, NoDoubleDeliveryWithLocalAndRemoteReaders) {
  // This process: a publisher and a local sink on /toy/out. The peer: the same pair. Each sink
  // must get each side's messages exactly once: own ones in-process, the other's over DDS (and
  // the DDS copy of its own writes is dropped by writer GUID prefix).
  constexpr int n = 30;
  Container c(options(56));
  c.add<Source>(named("source", {}, {{"count", int64_t{n}}, {"wait_subscribers", int64_t{2}}}));
  auto& sink = c.add<Sink>(named("sink", {{"/toy/in", "/toy/out"}}));
  c.start();
  Subprocess peer({kPeer, "--role", "mixed", "--domain", "56", "--count", std::to_string(n), "--expect",
                   std::to_string(2 * n)});
  ASSERT_TRUE(Container::wait_for([&] { return sink.size() >= 2u * n; }, 30s)) << "got " << sink.size() << "\n" << peer.output();
  ASSERT_EQ(peer.wait_exit(30s), 0) << peer.output();
  // Let any duplicate arrive before counting (bounded: the peer is gone, so nothing new comes).
  Container::wait_for([&] { return sink.size() > 2u * n; }, 300ms);
  auto mine = sink.secs();
  std::sort(mine.begin(), mine.end());
  std::vector<int32_t> expected;
  for (int i = 1; i <= n; ++i) expected.insert(expected.end(), {i, i});
  EXPECT_EQ(mine, expected) << "each of 1..n once from this process and once from the peer";
  auto theirs = received(peer);
  std::sort(theirs.begin(), theirs.end());
  EXPECT_EQ(theirs, expected) << peer.output();
  EXPECT_GT(c.counters().own_samples_dropped, 0u) << "the DDS copies of our own writes must have been seen and dropped";
}

class BestEffortSink : public runtime::Component {
 public:
  explicit BestEffortSink(const runtime::ComponentContext& ctx) : Component(ctx) {
    subscribe<std_msgs::msg::Header>("/toy/out", runtime::Qos::sensor_data(),
                                     [this](std::shared_ptr<const std_msgs::msg::Header> m) {
                                       std::lock_guard<std::mutex> lock(mutex);
                                       secs.push_back(m->stamp().sec());
                                     });
  }
  std::mutex mutex;
  std::vector<int32_t> secs;
};

TEST(Transport, SubscriptionsWithDifferentQosEachGetEverySampleOnce) {
  // A best-effort subscription created first must not downgrade a reliable one on the same topic:
  // each (reliability, durability) gets its own DDS reader, and each delivers to its own only.
  constexpr int n = 40;
  Container c(options(56 + 100));
  auto& best_effort = c.add<BestEffortSink>(named("best_effort"));
  auto& reliable = c.add<Sink>(named("reliable", {{"/toy/in", "/toy/out"}}));
  c.start();
  Subprocess source({kPeer, "--role", "source", "--domain", "156", "--count", std::to_string(n)});
  ASSERT_TRUE(Container::wait_for([&] { return reliable.size() >= static_cast<std::size_t>(n); }, 30s)) << source.output();
  Container::wait_for([&] { return reliable.size() > static_cast<std::size_t>(n); }, 300ms);
  EXPECT_EQ(reliable.secs(), iota_secs(n));
  std::lock_guard<std::mutex> lock(best_effort.mutex);
  auto be = best_effort.secs;
  EXPECT_LE(be.size(), static_cast<std::size_t>(n));
  EXPECT_TRUE(std::is_sorted(be.begin(), be.end()) && std::adjacent_find(be.begin(), be.end()) == be.end())
      << "best effort may lose samples but never duplicates or reorders them";
  source.signal(SIGTERM);
}

class TfListener : public runtime::Component {
 public:
  explicit TfListener(const runtime::ComponentContext& ctx) : Component(ctx) {
    subscribe<tf2_msgs::msg::TFMessage>("/tf_static", runtime::Qos::latched(),
                                        [this](std::shared_ptr<const tf2_msgs::msg::TFMessage> m) {
                                          std::lock_guard<std::mutex> lock(mutex);
                                          got.push_back(*m);
                                        });
  }
  std::mutex mutex;
  std::vector<tf2_msgs::msg::TFMessage> got;
  std::size_t size() {
    std::lock_guard<std::mutex> lock(mutex);
    return got.size();
  }
};

TEST(Transport, TransientLocalLateJoinerAcrossProcesses) {
  Subprocess latched({kPeer, "--role", "latched", "--domain", "57", "--timeout", "60"});
  ASSERT_TRUE(latched.wait_for_line([](const std::string& l) { return l == "LATCHED"; }, 20s)) << latched.output();
  // Only now does the subscriber exist: it must still get the one /tf_static sample.
  Container c(options(57));
  auto& tf = c.add<TfListener>(named("tf"));
  c.start();
  ASSERT_TRUE(Container::wait_for([&] { return tf.size() == 1; }, 20s)) << latched.output();
  std::lock_guard<std::mutex> lock(tf.mutex);
  ASSERT_EQ(tf.got[0].transforms().size(), 1u);
  EXPECT_EQ(tf.got[0].transforms()[0].child_frame_id(), "lidar_link");
  EXPECT_DOUBLE_EQ(tf.got[0].transforms()[0].transform().translation().z(), 0.42);
  latched.signal(SIGTERM);
}

TEST(Transport, TransientLocalLateJoinerInProcess) {
  Container c(options(58, /*dds=*/false));
  class Pub : public runtime::Component {
   public:
    explicit Pub(const runtime::ComponentContext& ctx) : Component(ctx) {
      auto p = publisher<tf2_msgs::msg::TFMessage>("/tf_static", runtime::Qos::latched());
      p.publish(tf2_msgs::msg::TFMessage());
    }
  };
  c.add<Pub>(named("pub"));
  auto& tf = c.add<TfListener>(named("tf"));  // created after the publish
  c.start();
  EXPECT_TRUE(Container::wait_for([&] { return tf.size() == 1; }, 5s));
}

TEST(Transport, LocalQosMismatchIsReportedAndNotDelivered) {
  Container c(options(59, /*dds=*/false));
  class BestEffortPub : public runtime::Component {
   public:
    explicit BestEffortPub(const runtime::ComponentContext& ctx) : Component(ctx) {
      pub = publisher<std_msgs::msg::Header>("out", runtime::Qos::sensor_data());
    }
    runtime::Publisher<std_msgs::msg::Header> pub;
  };
  auto& p = c.add<BestEffortPub>(named("pub"));
  auto& sink = c.add<Sink>(named("sink", {{"/toy/in", "/toy/out"}}));  // reliable
  c.start();
  p.pub.publish(std_msgs::msg::Header());
  EXPECT_GE(c.counters().qos_incompatible, 1u);
  EXPECT_FALSE(c.check_graph().qos_conflicts.empty());
  EXPECT_FALSE(Container::wait_for([&] { return sink.size() > 0; }, 100ms));
}

TEST(Transport, TopicWithTwoTypesIsRefused) {
  Container c(options(59, /*dds=*/false));
  c.add<Injector>(named("injector"));
  class WrongType : public runtime::Component {
   public:
    explicit WrongType(const runtime::ComponentContext& ctx) : Component(ctx) {
      publisher<tf2_msgs::msg::TFMessage>("/toy/out");
    }
  };
  EXPECT_THROW(c.add<WrongType>(named("wrong")), std::invalid_argument);
}

TEST(Transport, GraphCheckReportsUnconnectedInput) {
  Container c(options(59, /*dds=*/false));
  c.add<Sink>(named("sink", {{"/toy/in", "/nobody/publishes"}}));
  const auto report = c.check_graph();
  ASSERT_EQ(report.unconnected_inputs.size(), 1u);
  EXPECT_NE(report.unconnected_inputs[0].find("/nobody/publishes"), std::string::npos);
  EXPECT_NE(report.unconnected_inputs[0].find("/toy/sink"), std::string::npos);
}

// Segments whose owner died are removed; a live owner's (its lock held), a young one (its owner may be about
// to lock it), ports and other files stay.
TEST(Transport, StaleShmSegmentsAreRemovedAndLiveOnesKept) {
  char tmpl[] = "/tmp/cornfusion_shm_XXXXXX";
  ASSERT_NE(::mkdtemp(tmpl), nullptr);
  const std::string dir = tmpl;
  auto make = [&](const std::string& name, std::size_t bytes, bool old) {
    const std::string path = dir + "/" + name;
    std::FILE* f = std::fopen(path.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    const std::string data(bytes, 'x');
    std::fwrite(data.data(), 1, data.size(), f);
    std::fclose(f);
    if (old) {
      const timespec times[2] = {{std::time(nullptr) - 3600, 0}, {std::time(nullptr) - 3600, 0}};
      ASSERT_EQ(::utimensat(AT_FDCWD, path.c_str(), times, 0), 0);
    }
  };
  auto exists = [&](const std::string& name) { return ::access((dir + "/" + name).c_str(), F_OK) == 0; };
  const std::string dead = "fastrtps_0123456789abcdef", live = "fastrtps_fedcba9876543210", young = "fastrtps_00112233445566ff";
  for (const std::string& n : {dead, live}) {
    make(n, 4096, true);
    make(n + "_el", 0, true);
  }
  make(young, 4096, false);
  make(young + "_el", 0, false);
  make("fastrtps_port7411", 100, true);
  make("fastrtps_port7411_el", 0, true);
  make("fastrtps_xyz_el", 0, true);  // not a segment's lock file
  // The live owner holds its lock (another open file description, as another process would).
  const int held = ::open((dir + "/" + live + "_el").c_str(), O_RDONLY);
  ASSERT_GE(held, 0);
  ASSERT_EQ(::flock(held, LOCK_EX | LOCK_NB), 0);

  const runtime::StaleShmSegments removed = runtime::remove_stale_shm_segments(dir, 10.0);
  EXPECT_EQ(removed.removed, 1u);
  EXPECT_EQ(removed.bytes, 4096u);
  EXPECT_FALSE(exists(dead));
  EXPECT_FALSE(exists(dead + "_el"));
  for (const std::string& n : {live, live + "_el", young, young + "_el", std::string("fastrtps_port7411"),
                               std::string("fastrtps_port7411_el"), std::string("fastrtps_xyz_el")})
    EXPECT_TRUE(exists(n)) << n;
  // Once its owner is gone the live one goes too; a missing directory is no error.
  ::close(held);
  EXPECT_EQ(runtime::remove_stale_shm_segments(dir, 10.0).removed, 1u);
  EXPECT_FALSE(exists(live));
  EXPECT_EQ(runtime::remove_stale_shm_segments(dir + "/missing", 10.0).removed, 0u);
  for (const std::string& n : {young, young + "_el", std::string("fastrtps_port7411"), std::string("fastrtps_port7411_el"),
                               std::string("fastrtps_xyz_el")})
    ::unlink((dir + "/" + n).c_str());
  ::rmdir(dir.c_str());
}

}  // namespace
}  // namespace cornfusion::test
