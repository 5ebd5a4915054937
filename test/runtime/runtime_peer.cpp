// The other process of the inter-process runtime tests: hosts toy components in a real Container
// and prints what it receives ("RECV <sec>", "BIG <sec> <bytes> ok|bad"), then exits.
//   runtime_peer --role source|source_relay|sink|big_sink|latched|mixed --domain N
//                [--count N] [--payload BYTES] [--expect N] [--timeout S]
//                [--discovery localhost|peers] [--interface IP] [--peer IP] [--transport shm_udp|udp]
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "cornfusion/runtime/container.hpp"
#include "tf2_msgs/msg/TFMessage.h"
#include "toys.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

using namespace cornfusion;
using runtime::ComponentOptions;
using runtime::Container;

class BigSink : public runtime::Component {
 public:
  explicit BigSink(const runtime::ComponentContext& ctx) : Component(ctx) {
    subscribe<sensor_msgs::msg::PointCloud2>("in", test::keep_all_reliable(),
                                             [this](std::shared_ptr<const sensor_msgs::msg::PointCloud2> m) {
      const int i = m->header().stamp().sec();
      bool ok = m->data().size() == m->row_step();
      for (std::size_t k = 0; ok && k < m->data().size(); k += 4093) {
        ok = m->data()[k] == static_cast<uint8_t>((k * 131 + static_cast<std::size_t>(i)) & 0xFF);
      }
      std::printf("BIG %d %zu %s\n", i, m->data().size(), ok ? "ok" : "bad");
      std::fflush(stdout);
      ++received;
    });
  }
  std::atomic<int> received{0};
};

class Latched : public runtime::Component {
 public:
  explicit Latched(const runtime::ComponentContext& ctx) : Component(ctx) {
    auto pub = publisher<tf2_msgs::msg::TFMessage>("/tf_static", runtime::Qos::latched());
    tf2_msgs::msg::TFMessage m;
    geometry_msgs::msg::TransformStamped t;
    t.header().frame_id("base_link");
    t.child_frame_id("lidar_link");
    t.transform().translation().z(0.42);
    t.transform().rotation().w(1.0);
    m.transforms().push_back(t);
    pub.publish(std::move(m));
    std::printf("LATCHED\n");
    std::fflush(stdout);
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string role, discovery = "localhost", iface, peer, transport = "shm_udp";
  int domain = 0, count = 10, payload = 0, expect = -1;
  double timeout_s = 20.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--role") role = v;
    else if (k == "--domain") domain = std::atoi(v.c_str());
    else if (k == "--count") count = std::atoi(v.c_str());
    else if (k == "--payload") payload = std::atoi(v.c_str());
    else if (k == "--expect") expect = std::atoi(v.c_str());
    else if (k == "--timeout") timeout_s = std::atof(v.c_str());
    else if (k == "--discovery") discovery = v;
    else if (k == "--interface") iface = v;
    else if (k == "--peer") peer = v;
    else if (k == "--transport") transport = v;
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  if (expect < 0) expect = count;
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);

  runtime::ContainerOptions o;
  o.process_name = "peer_" + role;
  o.dds.domain_id = static_cast<uint32_t>(domain);
  o.diagnostics_period_s = 0.0;
  if (discovery == "peers") {
    o.dds.discovery = runtime::DdsOptions::Discovery::kPeers;
    o.dds.interfaces = {iface};
    o.dds.initial_peers = {peer};
  }
  if (transport == "udp") o.dds.transport = runtime::DdsOptions::Transport::kUdp;
  Container c(o);

  auto opts = [](const std::string& name, std::map<std::string, std::string> remaps = {},
                 runtime::ParamValues params = {}) {
    ComponentOptions co;
    co.name = name;
    co.ns = "/toy";
    co.remaps = std::move(remaps);
    co.parameters = std::move(params);
    return co;
  };
  test::Sink* sink = nullptr;
  BigSink* big = nullptr;
  test::Source* source = nullptr;
  if (role == "source") {
    source = &c.add<test::Source>(opts("source", {}, {{"count", int64_t{count}}, {"wait_subscribers", int64_t{1}}}));
  } else if (role == "source_relay") {
    source = &c.add<test::Source>(opts("source", {{"/toy/out", "/toy/raw"}}, {{"count", int64_t{count}}, {"wait_subscribers", int64_t{1}}}));
    c.add<test::Relay>(opts("relay", {{"/toy/in", "/toy/raw"}}));
  } else if (role == "sink") {
    sink = &c.add<test::Sink>(opts("sink", {{"/toy/in", "/toy/out"}}));
  } else if (role == "big_sink") {
    big = &c.add<BigSink>(opts("big_sink", {{"/toy/in", "/toy/big"}}));
  } else if (role == "big_source") {
    source = &c.add<test::Source>(opts("source", {}, {{"count", int64_t{count}}, {"wait_subscribers", int64_t{1}},
                                                      {"payload_bytes", int64_t{payload}}, {"period_s", 0.05}}));
  } else if (role == "latched") {
    c.add<Latched>(opts("latched"));
  } else if (role == "mixed") {
    // Publishes on /toy/out once a remote reader is there, and records /toy/out (its own and others').
    source = &c.add<test::Source>(opts("source", {}, {{"count", int64_t{count}}, {"wait_subscribers", int64_t{2}}}));
    sink = &c.add<test::Sink>(opts("sink", {{"/toy/in", "/toy/out"}}));
  } else {
    std::fprintf(stderr, "unknown role '%s'\n", role.c_str());
    return 2;
  }
  // Volatile topics lose what is published before a reader is matched: a source starts only once
  // the reader at the far end of its pipeline is there.
  const std::string output = role == "big_source" ? "/toy/big" : "/toy/out";
  if (role == "source" || role == "source_relay" || role == "big_source") {
    if (!Container::wait_for([&] { return c.remote_readers(output) >= 1; }, std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::duration<double>(timeout_s)))) {
      std::printf("no remote reader on %s\n", output.c_str());
      return 1;
    }
  }
  c.start();
  std::printf("READY %s\n", role.c_str());
  std::fflush(stdout);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  std::size_t printed = 0;
  int rc = 0;
  while (!g_stop.load()) {
    if (sink) {
      const auto secs = sink->secs();
      for (; printed < secs.size(); ++printed) std::printf("RECV %d\n", secs[printed]);
      std::fflush(stdout);
      if (static_cast<int>(secs.size()) >= expect && (!source || source->sent() >= count)) break;
    }
    if (big && big->received.load() >= expect) break;
    if (std::chrono::steady_clock::now() > deadline) {
      if (sink || big) rc = 1;  // expected messages did not arrive
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (source && !sink) {
    // A pure source lingers until the test ends it (SIGTERM), so late readers still get served.
    while (!g_stop.load() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const auto k = c.counters();
  std::printf("COUNTERS published=%llu serialized=%llu local=%llu dds_received=%llu own_dropped=%llu\n",
              static_cast<unsigned long long>(k.published), static_cast<unsigned long long>(k.serialized),
              static_cast<unsigned long long>(k.local_deliveries), static_cast<unsigned long long>(k.dds_received),
              static_cast<unsigned long long>(k.own_samples_dropped));
  std::printf("EXIT %d\n", rc);
  std::fflush(stdout);
  c.shutdown(false);
  return rc;
}
