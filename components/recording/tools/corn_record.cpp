// corn-record (run as `corn record ...`): records topics of a running graph into an MCAP file (ROS 2
// profile) through the Recorder component, joined to the graph over DDS like `corn topic`.
#include <chrono>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "cli.hpp"
#include "cornfusion/runtime/container.hpp"

using namespace cornfusion;

namespace {

constexpr const char* kUsage =
    "usage: corn record [TOPIC ...] [--all] -o FILE.mcap [--exclude TOPIC]... [--compression zstd|lz4|none]\n"
    "                   [--chunk-size KIB] [--duration S] [--use-sim-time] [--domain N] [--discovery MODE] [--peer IP]\n"
    "  Records TOPICs (or, with --all, every topic that has a publisher) into FILE.mcap until Ctrl-C or\n"
    "  --duration: MCAP, ROS 2 profile (ros2msg schemas, CDR messages), zstd chunks by default.\n"
    "  --use-sim-time stamps messages with /clock instead of the wall clock.\n";

runtime::Container* g_container = nullptr;
void on_stop() noexcept {
  if (g_container) g_container->request_shutdown();
}

int record(tools::Args& args) {
  tools::DdsFlags dds;
  std::vector<std::string> topics;
  std::vector<std::string> exclude;
  bool all = false;
  bool sim_time = false;
  std::string out;
  std::string compression = "zstd";
  int64_t chunk_kb = 4096;
  double duration_s = 0.0;
  while (!args.done()) {
    const std::string a = args.next();
    if (dds.take(a, args)) continue;
    if (a == "-o" || a == "--output") {
      out = args.value(a);
    } else if (a == "--all" || a == "-a") {
      all = true;
    } else if (a == "--exclude") {
      exclude.push_back(args.value(a));
    } else if (a == "--compression") {
      compression = args.value(a);
    } else if (a == "--chunk-size") {
      chunk_kb = args.integer(a, 1, 1 << 20);
    } else if (a == "--duration") {
      duration_s = args.seconds(a);
    } else if (a == "--use-sim-time") {
      sim_time = true;
    } else if (tools::is_option(a)) {
      throw tools::UsageError("unknown option '" + a + "'");
    } else {
      topics.push_back(a[0] == '/' ? a : "/" + a);
    }
  }
  if (out.empty()) throw tools::UsageError("where to? (-o FILE.mcap)");
  if (topics.empty() && !all) throw tools::UsageError("which topics? (TOPIC ... or --all)");
  if (compression != "zstd" && compression != "lz4" && compression != "none") {
    throw tools::UsageError("--compression: zstd, lz4 or none, not '" + compression + "'");
  }
  runtime::ContainerOptions co;
  co.process_name = "corn_record";
  co.dds = dds.finish();
  co.use_sim_time = sim_time;
  co.diagnostics_period_s = 0.0;
  tools::load_components();
  runtime::Container c(co);
  runtime::ComponentOptions o;
  o.name = "recorder";
  o.parameters = {{"output", out},         {"topics", topics},
                  {"all", all},            {"exclude", exclude},
                  {"compression", compression}, {"chunk_size_kb", chunk_kb}};
  runtime::Component& recorder = c.add("cornfusion::recording::Recorder", o);
  g_container = &c;
  tools::install_stop_handlers(&on_stop);
  c.start();
  const auto t0 = std::chrono::steady_clock::now();
  while (!tools::stop_requested()) {
    if (duration_s > 0 && std::chrono::steady_clock::now() - t0 >= std::chrono::duration<double>(duration_s)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const auto counters = recorder.counters();
  c.shutdown(true);
  g_container = nullptr;
  const auto n = counters.count("messages") ? counters.at("messages") : 0;
  std::cerr << "corn record: " << n << " messages written to " << out << "\n";
  for (const auto& [name, v] : counters) {
    if (name != "messages" && name != "callback_exceptions" && v) std::cerr << "  " << name << ": " << v << "\n";
  }
  return tools::kExitOk;
}

}  // namespace

int main(int argc, char** argv) { return tools::run_command("corn record", kUsage, argc, argv, false, record); }
