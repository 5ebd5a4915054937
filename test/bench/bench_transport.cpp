// Transport benchmark (not a test): publish -> callback latency (p50/p99) and throughput for
// 1 KB, 64 KB, 1 MB, 4 MB PointCloud2 samples, side by side in one run:
//   ours in-process   — a publisher and a subscriber component in one Container (zero-copy);
//   ours inter-process — ping/pong with bench_transport_peer (runtime container) over Fast DDS;
//   raw Fast DDS       — ping/pong with bench_transport_peer in raw mode, same QoS and transports.
// Inter-process latency is half the round trip. Usage: bench_transport [--quick]
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "../runtime/subprocess.hpp"
#include "cornfusion/runtime/container.hpp"
#include "raw_fastdds.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using cornfusion::runtime::Container;
using Cloud = sensor_msgs::msg::PointCloud2;
using cornfusion::bench::keep_all;

int64_t now_ns() { return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count(); }

Cloud make_cloud(std::size_t bytes) {
  Cloud c;
  c.height(1);
  c.width(static_cast<uint32_t>(bytes));
  c.point_step(1);
  c.row_step(static_cast<uint32_t>(bytes));
  c.data().assign(bytes, 0x5A);
  return c;
}

void stamp(Cloud& c, int seq) {
  const int64_t t = now_ns();
  c.header().stamp().sec(static_cast<int32_t>(t / 1000000000));
  c.header().stamp().nanosec(static_cast<uint32_t>(t % 1000000000));
  c.header().frame_id(std::to_string(seq));
}

int64_t stamp_ns(const Cloud& c) {
  return int64_t{c.header().stamp().sec()} * 1000000000 + c.header().stamp().nanosec();
}

struct Stats {
  double p50_us = 0, p99_us = 0, mb_s = 0;
};

Stats summarize(std::vector<double> lat_us, double mb_s) {
  Stats s;
  if (lat_us.empty()) return s;
  std::sort(lat_us.begin(), lat_us.end());
  s.p50_us = lat_us[lat_us.size() / 2];
  s.p99_us = lat_us[std::min(lat_us.size() - 1, lat_us.size() * 99 / 100)];
  s.mb_s = mb_s;
  return s;
}

/// Collects samples from any thread; wait() for the next one.
struct Mailbox {
  std::mutex m;
  std::condition_variable cv;
  int received = 0;
  int64_t last_latency_ns = 0;
  void put(int64_t latency_ns) {
    std::lock_guard<std::mutex> lock(m);
    ++received;
    last_latency_ns = latency_ns;
    cv.notify_all();
  }
  bool wait_count(int n, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(m);
    return cv.wait_for(lock, timeout, [&] { return received >= n; });
  }
};

class PingPub : public cornfusion::runtime::Component {
 public:
  explicit PingPub(const cornfusion::runtime::ComponentContext& ctx) : Component(ctx) {
    pub = publisher<Cloud>("/bench/ping", keep_all());
  }
  cornfusion::runtime::Publisher<Cloud> pub;
};

class Receiver : public cornfusion::runtime::Component {
 public:
  Receiver(const cornfusion::runtime::ComponentContext& ctx, const std::string& topic, Mailbox& box) : Component(ctx) {
    subscribe<Cloud>(topic, keep_all(),
                     [&box](std::shared_ptr<const Cloud> m) { box.put(now_ns() - stamp_ns(*m)); });
  }
};

cornfusion::runtime::ContainerOptions container_options(uint32_t domain) {
  cornfusion::runtime::ContainerOptions o;
  o.process_name = "bench";
  o.dds.domain_id = domain;
  o.diagnostics_period_s = 0.0;
  return o;
}

Stats ours_in_process(std::size_t bytes, int n) {
  Container c(container_options(90));
  cornfusion::runtime::ComponentOptions a, b;
  a.name = "ping";
  b.name = "recv";
  auto& ping = c.add<PingPub>(a);
  Mailbox box;
  c.add_factory([&](const cornfusion::runtime::ComponentContext& ctx) {
    return std::make_unique<Receiver>(ctx, "/bench/ping", box);
  }, b);
  c.start();
  const Cloud proto = make_cloud(bytes);
  // All samples exist before timing and stay alive until the end, so neither copying nor freeing
  // (munmap of large buffers) falls into a measurement.
  std::vector<std::shared_ptr<Cloud>> pool;
  for (int i = 0; i < n; ++i) pool.push_back(std::make_shared<Cloud>(proto));
  std::vector<double> lat;
  for (int i = 0; i < n; ++i) {
    stamp(*pool[static_cast<std::size_t>(i)], i);
    ping.pub.publish(pool[static_cast<std::size_t>(i)]);
    box.wait_count(i + 1, std::chrono::seconds(5));
    lat.push_back(static_cast<double>(box.last_latency_ns) / 1e3);
  }
  // Throughput: n messages back to back (each a fresh object, prepared before timing).
  std::vector<std::shared_ptr<Cloud>> batch;
  for (int i = 0; i < n; ++i) batch.push_back(std::make_shared<Cloud>(proto));
  const int before = box.received;
  const auto t0 = Clock::now();
  for (auto& m : batch) ping.pub.publish(std::move(m));
  box.wait_count(before + n, std::chrono::seconds(30));
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  c.shutdown(false);
  return summarize(lat, static_cast<double>(bytes) * n / s / 1e6);
}

template <typename Send, typename Ready>
Stats ping_pong(std::size_t bytes, int n, Mailbox& box, Send send, Ready ready) {
  if (!Container::wait_for(ready, std::chrono::seconds(20))) {
    std::fprintf(stderr, "peer not matched\n");
    return {};
  }
  const Cloud proto = make_cloud(bytes);
  // Warm up until the first pong arrives (the pong path is matched too).
  for (int tries = 0; box.received == 0 && tries < 200; ++tries) {
    auto m = std::make_shared<Cloud>(proto);
    stamp(*m, -1);
    send(m);
    box.wait_count(1, std::chrono::milliseconds(100));
  }
  std::vector<std::shared_ptr<Cloud>> pool;  // prepared before timing, freed after
  for (int i = 0; i < n; ++i) pool.push_back(std::make_shared<Cloud>(proto));
  std::vector<double> lat;
  for (int i = 0; i < n; ++i) {
    const int want = box.received + 1;
    stamp(*pool[static_cast<std::size_t>(i)], i);
    send(pool[static_cast<std::size_t>(i)]);
    if (!box.wait_count(want, std::chrono::seconds(5))) break;
    lat.push_back(static_cast<double>(box.last_latency_ns) / 2e3);  // one way = half the round trip
  }
  const int before = box.received;
  const auto t0 = Clock::now();
  for (int i = 0; i < n; ++i) {
    stamp(*pool[static_cast<std::size_t>(i)], i);
    send(pool[static_cast<std::size_t>(i)]);
  }
  box.wait_count(before + n, std::chrono::seconds(30));
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  return summarize(lat, static_cast<double>(bytes) * (box.received - before) / s / 1e6);
}

Stats ours_inter_process(const std::string& peer, std::size_t bytes, int n, uint32_t domain) {
  cornfusion::test::Subprocess echo({peer, "ours", std::to_string(domain)});
  Container c(container_options(domain));
  cornfusion::runtime::ComponentOptions a, b;
  a.name = "ping";
  b.name = "pong";
  auto& ping = c.add<PingPub>(a);
  Mailbox box;
  c.add_factory([&](const cornfusion::runtime::ComponentContext& ctx) {
    return std::make_unique<Receiver>(ctx, "/bench/pong", box);
  }, b);
  c.start();
  const Stats s = ping_pong(
      bytes, n, box, [&](const std::shared_ptr<Cloud>& m) { ping.pub.publish(m); },
      [&] { return c.remote_readers("/bench/ping") >= 1; });
  c.shutdown(false);
  echo.signal(SIGTERM);
  echo.wait_exit(std::chrono::seconds(10));
  return s;
}

Stats raw_fast_dds(const std::string& peer, std::size_t bytes, int n, uint32_t domain) {
  cornfusion::test::Subprocess echo({peer, "raw", std::to_string(domain)});
  Mailbox box;
  cornfusion::bench::RawEndpoint e(domain, "rt/bench/ping", "rt/bench/pong",
                                   [&](const Cloud& m) { box.put(now_ns() - stamp_ns(m)); });
  const Stats s = ping_pong(bytes, n, box, [&](const std::shared_ptr<Cloud>& m) { e.write(*m); },
                            [&] { return e.matched_readers() >= 1; });
  echo.signal(SIGTERM);
  echo.wait_exit(std::chrono::seconds(10));
  return s;
}

std::string machine() {
  std::ifstream cpu("/proc/cpuinfo");
  std::string line, model = "unknown CPU";
  while (std::getline(cpu, line)) {
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  }
  return model + ", " + std::to_string(std::thread::hardware_concurrency()) + " cores";
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const std::string peer = BENCH_TRANSPORT_PEER;
  std::printf("machine: %s\n", machine().c_str());
  std::printf("QoS reliable keep_all volatile; transports SHM (64 MB segment) + UDP on 127.0.0.1\n");
  std::printf("latency in us (inter-process: half the round trip), throughput in MB/s\n\n");
  std::printf("%-7s | %-24s | %-24s | %-24s | %s\n", "size", "ours in-process", "ours inter-process",
              "raw Fast DDS", "ours/raw p50");
  std::printf("%-7s | %7s %7s %8s | %7s %7s %8s | %7s %7s %8s |\n", "", "p50", "p99", "MB/s", "p50", "p99", "MB/s",
              "p50", "p99", "MB/s");
  struct Size {
    const char* name;
    std::size_t bytes;
    int n;
  };
  const Size sizes[] = {{"1 KB", 1024, quick ? 50 : 500},
                        {"64 KB", 64 * 1024, quick ? 50 : 300},
                        {"1 MB", 1024 * 1024, quick ? 20 : 100},
                        {"4 MB", 4 * 1024 * 1024, quick ? 10 : 40}};
  uint32_t domain = 91;
  for (const auto& size : sizes) {
    const Stats in = ours_in_process(size.bytes, size.n);
    const Stats ipc = ours_inter_process(peer, size.bytes, size.n, domain++);
    const Stats raw = raw_fast_dds(peer, size.bytes, size.n, domain++);
    std::printf("%-7s | %7.1f %7.1f %8.0f | %7.1f %7.1f %8.0f | %7.1f %7.1f %8.0f | %5.2f\n", size.name, in.p50_us,
                in.p99_us, in.mb_s, ipc.p50_us, ipc.p99_us, ipc.mb_s, raw.p50_us, raw.p99_us, raw.mb_s,
                raw.p50_us > 0 ? ipc.p50_us / raw.p50_us : 0.0);
    std::fflush(stdout);
  }
  return 0;
}
