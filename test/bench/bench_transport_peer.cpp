// The echo side of bench_transport: returns every ping as a pong.
//   bench_transport_peer ours|raw DOMAIN
// ours: a runtime Container whose component republishes the received object (no copy inside).
// raw:  a raw Fast DDS participant that writes back each sample it takes.
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "cornfusion/runtime/container.hpp"
#include "raw_fastdds.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

class Echo : public cornfusion::runtime::Component {
 public:
  explicit Echo(const cornfusion::runtime::ComponentContext& ctx) : Component(ctx) {
    auto pong = publisher<sensor_msgs::msg::PointCloud2>("/bench/pong", cornfusion::bench::keep_all());
    subscribe<sensor_msgs::msg::PointCloud2>("/bench/ping", cornfusion::bench::keep_all(),
                                             [pong](std::shared_ptr<const sensor_msgs::msg::PointCloud2> m) {
                                               pong.publish(std::move(m));
                                             });
  }
};
}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) return 2;
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  const auto domain = static_cast<uint32_t>(std::atoi(argv[2]));
  if (std::strcmp(argv[1], "ours") == 0) {
    cornfusion::runtime::ContainerOptions o;
    o.process_name = "bench_echo";
    o.dds.domain_id = domain;
    o.diagnostics_period_s = 0.0;
    cornfusion::runtime::Container c(o);
    cornfusion::runtime::ComponentOptions co;
    co.name = "echo";
    c.add<Echo>(co);
    c.start();
    while (!g_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    c.shutdown(false);
  } else {
    std::atomic<cornfusion::bench::RawEndpoint*> self{nullptr};
    cornfusion::bench::RawEndpoint e(domain, "rt/bench/pong", "rt/bench/ping",
                                     [&self](const sensor_msgs::msg::PointCloud2& m) {
                                       if (auto* s = self.load()) s->write(m);
                                     });
    self.store(&e);
    while (!g_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return 0;
}
