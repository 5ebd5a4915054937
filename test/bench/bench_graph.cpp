// End-to-end latency per frame in the real graph (issue 8: "per-stage and end-to-end latency per frame").
//   bench_graph [--frames N] [--warmup N] [--threads N] [--file EVAL.yaml] [name:=value ...]
// Loads an evaluation launch file (default launch_yaml/eval/field_row.yaml: simulator, recognition, sync,
// screening, stalks, MotionFusion, three rangings, tracking, Evaluator) into one container, exactly as
// `corn eval` does (in-process, zero-copy transport, free-running sim time in lockstep with the Evaluator), adds a
// probe component subscribed to every hop of the two chains, and records the wall time (steady clock) at which
// each hop's message of a given stamp reaches the probe:
//   camera chain (per camera stamp): /camera/color/image_raw -> /segmentation/instances -> /leaves/postprocessed
//                                    -> /leaves/merged -> /leaves/checked
//   LiDAR chain (per sweep stamp):   /lidar/points -> /fusion/sync/lidar/points -> /fusion/object_points
//                                    -> /stalks/objects -> /fusion/motion -> /corn/features (-> /stalks/tracks)
// Each hop's latency is measured from the chain's first topic (the sensor message as the simulator published
// it), so the table reads as "this stage's output is ready this long after the sensor data". The LiDAR chain
// includes the wait for the camera frame nearest the sweep and its recognition (FusionSync pairs the sweep with
// the post-processed instances of that frame). The probe's own callbacks run on the container's executor like
// every stage's: a busy executor delays them equally at both ends.
// Per stage: the wall time of its callbacks (Container::callback_stats(), the figures of its StageDiagnostics)
// per LiDAR frame. Baseline in the same run: the end-to-end latency against the sum of the stages' callback time
// per frame (the work itself; the rest is waiting: for the camera frame, for a free executor thread, for the
// simulator's next frame), and against the 100 ms per-frame budget (LiDAR at 10 Hz).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "bench_machine.hpp"
#include "corn_msgs/msg/CornFeatures.h"
#include "corn_msgs/msg/InstanceArray.h"
#include "corn_msgs/msg/MotionEstimate.h"
#include "corn_msgs/msg/ObjectPointsArray.h"
#include "corn_msgs/msg/StalkTracks.h"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/launch.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "sensor_msgs/msg/Image.h"
#include "sensor_msgs/msg/PointCloud2.h"

using namespace cornfusion;

namespace {

using SteadyNs = int64_t;
SteadyNs steady_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

template <typename Stamp>
int64_t stamp_ns(const Stamp& s) {
  return static_cast<int64_t>(s.sec()) * 1000000000LL + static_cast<int64_t>(s.nanosec());
}

/// Arrival times per topic and stamp; filled by the probe's callbacks, read after the run.
struct Arrivals {
  std::mutex mutex;
  std::map<std::string, std::map<int64_t, SteadyNs>> by_topic;  ///< topic -> stamp -> first arrival
  std::atomic<uint64_t> features{0};

  void note(const std::string& topic, int64_t stamp) {
    const SteadyNs t = steady_now_ns();
    std::lock_guard<std::mutex> lock(mutex);
    by_topic[topic].emplace(stamp, t);
  }
};

/// Subscribes to every hop and notes arrivals. Reentrant, so a slow hop never delays another's timestamp.
class Probe : public runtime::Component {
 public:
  Probe(const runtime::ComponentContext& ctx, Arrivals& arrivals) : Component(ctx), a_(arrivals) {
    runtime::Qos q = runtime::Qos::sensor_data();  // best effort: served by reliable and best-effort publishers
    q.depth = 100;
    watch<sensor_msgs::msg::Image>("/camera/color/image_raw", q);
    for (const char* t : {"/segmentation/instances", "/leaves/postprocessed", "/leaves/merged", "/leaves/checked"})
      watch<corn_msgs::msg::InstanceArray>(t, q);
    watch<sensor_msgs::msg::PointCloud2>("/lidar/points", q);
    watch<sensor_msgs::msg::PointCloud2>("/fusion/sync/lidar/points", q);
    watch<corn_msgs::msg::ObjectPointsArray>("/fusion/object_points", q);
    watch<corn_msgs::msg::ObjectPointsArray>("/stalks/objects", q);
    watch<corn_msgs::msg::MotionEstimate>("/fusion/motion", q);
    watch<corn_msgs::msg::StalkTracks>("/stalks/tracks", q);
    subscribe<corn_msgs::msg::CornFeatures>("/corn/features", q,
                                            [this](std::shared_ptr<const corn_msgs::msg::CornFeatures> m) {
                                              a_.note("/corn/features", stamp_ns(m->header().stamp()));
                                              ++a_.features;
                                            });
  }

 private:
  template <typename T>
  void watch(const std::string& topic, const runtime::Qos& q) {
    subscribe<T>(topic, q, [this, topic](std::shared_ptr<const T> m) { a_.note(topic, stamp_ns(m->header().stamp())); });
  }
  Arrivals& a_;
};

struct Row {
  std::string topic;
  std::vector<double> ms;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double idx = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(idx);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (idx - static_cast<double>(lo));
}

/// Per hop: latency from the chain's first topic for the stamps whose first message arrived after `skip` stamps.
std::vector<Row> chain_rows(Arrivals& a, const std::vector<std::string>& chain, std::size_t skip) {
  std::lock_guard<std::mutex> lock(a.mutex);
  std::vector<Row> rows;
  const auto& first = a.by_topic[chain.front()];
  for (std::size_t k = 1; k < chain.size(); ++k) {
    Row r{chain[k], {}};
    const auto& hop = a.by_topic[chain[k]];
    std::size_t n = 0;
    for (const auto& [stamp, t0] : first) {
      if (n++ < skip) continue;
      const auto it = hop.find(stamp);
      if (it != hop.end()) r.ms.push_back(static_cast<double>(it->second - t0) * 1e-6);
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

void print_chain(const std::string& title, const std::string& source, const std::vector<Row>& rows, std::size_t sources) {
  std::printf("\n%s (from %s; %zu source messages after warm-up)\n\n", title.c_str(), source.c_str(), sources);
  std::printf("| output ready | messages | p50 ms | p95 ms | max ms |\n|---|---:|---:|---:|---:|\n");
  for (const Row& r : rows) {
    const double mx = r.ms.empty() ? 0.0 : *std::max_element(r.ms.begin(), r.ms.end());
    std::printf("| %s | %zu | %.1f | %.1f | %.1f |\n", r.topic.c_str(), r.ms.size(), percentile(r.ms, 0.5),
                percentile(r.ms, 0.95), mx);
  }
}

int usage(const char* why) {
  std::fprintf(stderr,
               "bench_graph: %s\nusage: bench_graph [--frames N] [--warmup N] [--threads N] [--file EVAL.yaml] "
               "[name:=value ...]\n",
               why);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string file = std::string(CORNFUSION_SOURCE_DIR) + "/launch_yaml/eval/field_row.yaml";
  long frames = 40, warmup = 5, threads = 2;
  std::vector<std::string> overrides{"free_running:=true", "out_dir:=/tmp/bench_graph_eval"};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    if (a == "--frames" || a == "--warmup" || a == "--threads") {
      const char* v = value();
      if (v == nullptr) return usage("an option without a value");
      const long n = std::strtol(v, nullptr, 10);
      if (n < (a == "--warmup" ? 0 : 1)) return usage("a count out of range");
      (a == "--frames" ? frames : a == "--warmup" ? warmup : threads) = n;
    } else if (a == "--file") {
      const char* v = value();
      if (v == nullptr) return usage("--file without a value");
      file = v;
    } else if (a.find(":=") != std::string::npos) {
      overrides.push_back(a);
    } else {
      return usage(("unknown argument " + a).c_str());
    }
  }

  const runtime::LoadReport loaded = runtime::load_component_libraries(runtime::component_search_path());
  for (const std::string& e : loaded.errors) std::cerr << "bench_graph: warning: " << e << "\n";
  runtime::LaunchDescription launch;
  try {
    launch = runtime::load_launch_file(file, overrides, runtime::ComponentRegistry::instance());
  } catch (const runtime::LaunchError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  runtime::ContainerOptions co;
  co.process_name = "bench_graph";
  co.dds.enabled = false;
  co.use_sim_time = true;
  co.threads = static_cast<std::size_t>(threads);
  co.diagnostics_period_s = 0.0;
  Arrivals arrivals;
  std::size_t stages = 0;
  std::map<std::string, runtime::CallbackStats> stats;
  {
    runtime::Container container(co);
    for (const runtime::LaunchProcess& p : launch.processes)
      for (const runtime::LaunchComponent& lc : p.components) {
        container.add(lc.class_name, lc.options);
        ++stages;
      }
    runtime::ComponentOptions po;
    po.name = "latency_probe";
    po.reentrant = true;
    container.add_factory([&](const runtime::ComponentContext& ctx) { return std::make_unique<Probe>(ctx, arrivals); },
                          po);
    std::printf("bench_graph: %s, %zu components + probe, %ld executor threads, %ld LiDAR frames after %ld warm-up\n",
                file.c_str(), stages, threads, frames, warmup);
    std::printf("machine: %s, %u hardware threads, load %s\n", bench::cpu_model().c_str(),
                std::thread::hardware_concurrency(), bench::load_average().c_str());
    std::fflush(stdout);
    const auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = bench::process_cpu_ms();
    std::atomic<bool> done{false};
    std::thread spinner([&] {
      container.spin();
      done = true;
    });
    const auto wanted = static_cast<uint64_t>(frames + warmup);
    while (!done && arrivals.features < wanted) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    container.request_shutdown();
    spinner.join();
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu_s = (bench::process_cpu_ms() - cpu0) * 1e-3;
    const double sim_s = static_cast<double>(container.clock().now()) * 1e-9;
    std::printf("run: %.1f s wall, %.1f s CPU of all threads, sim time reached %.2f s\n", wall_s, cpu_s, sim_s);
    stats = container.callback_stats();
  }

  const std::vector<std::string> camera{"/camera/color/image_raw", "/segmentation/instances", "/leaves/postprocessed",
                                        "/leaves/merged", "/leaves/checked"};
  const std::vector<std::string> lidar{"/lidar/points",    "/fusion/sync/lidar/points", "/fusion/object_points",
                                       "/stalks/objects", "/fusion/motion",            "/corn/features",
                                       "/stalks/tracks"};
  const auto skip_cam = static_cast<std::size_t>(warmup * 3);  // the camera runs at 3x the LiDAR rate
  const auto skip_lidar = static_cast<std::size_t>(warmup);
  const std::vector<Row> cam_rows = chain_rows(arrivals, camera, skip_cam);
  const std::vector<Row> lidar_rows = chain_rows(arrivals, lidar, skip_lidar);
  std::size_t n_cam = 0, n_lidar = 0;
  {
    std::lock_guard<std::mutex> lock(arrivals.mutex);
    const std::size_t c = arrivals.by_topic["/camera/color/image_raw"].size();
    const std::size_t l = arrivals.by_topic["/lidar/points"].size();
    n_cam = c > skip_cam ? c - skip_cam : 0;
    n_lidar = l > skip_lidar ? l - skip_lidar : 0;
  }
  print_chain("Camera chain: recognition", "/camera/color/image_raw", cam_rows, n_cam);
  print_chain("LiDAR chain: sync, screening, stalks, fusion, ranging", "/lidar/points", lidar_rows, n_lidar);

  // Per stage: callback wall time over the whole run, per LiDAR frame published.
  std::size_t sweeps = 0;
  {
    std::lock_guard<std::mutex> lock(arrivals.mutex);
    sweeps = std::max<std::size_t>(arrivals.by_topic["/lidar/points"].size(), 1);
  }
  std::printf("\nPer stage, callback wall time over the run (%zu LiDAR frames, warm-up included)\n\n", sweeps);
  std::printf("| component | callbacks | mean ms | max ms | ms per LiDAR frame |\n|---|---:|---:|---:|---:|\n");
  double work_per_frame = 0.0;
  for (const auto& [name, s] : stats) {
    if (name == "/latency_probe") continue;
    const double per_frame = s.total_ms / static_cast<double>(sweeps);
    std::printf("| %s | %llu | %.2f | %.1f | %.1f |\n", name.c_str(), static_cast<unsigned long long>(s.callbacks),
                s.mean_ms, s.max_ms, per_frame);
    if (name != "/simulator" && name != "/evaluator") work_per_frame += per_frame;
  }

  const Row& e2e = lidar_rows[4];  // /corn/features
  const double p50 = percentile(e2e.ms, 0.5);
  std::printf("\nend to end (sweep published -> /corn/features): p50 %.1f ms, p95 %.1f ms\n", p50,
              percentile(e2e.ms, 0.95));
  std::printf("  vs the 100 ms budget (LiDAR 10 Hz): %.2f x (%s)\n", p50 / 100.0, p50 <= 100.0 ? "meets it" : "misses it");
  std::printf("  vs the stages' own callback time per LiDAR frame (baseline, all but simulator and evaluator): "
              "%.1f ms, ratio %.2f\n", work_per_frame, work_per_frame > 0.0 ? p50 / work_per_frame : 0.0);
  return e2e.ms.empty() ? 1 : 0;
}
