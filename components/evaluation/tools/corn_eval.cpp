// corn-eval (run as `corn eval ...`): runs a scenario's evaluation graph and writes its report.
//   corn eval SCENARIO [--frames N] [--out DIR] [--threads N] [--set name:=value ...] [name:=value ...]
//   corn eval --compare A.yaml B.yaml ... (each run into DIR/<name>/, then one table of their summaries)
// SCENARIO is a name of launch_yaml/eval/ (found from the working directory upwards) or a launch file. The
// launch file is the same YAML `corn launch` runs (simulator + the stages + the Evaluator component, named
// `evaluator`); here all its processes run in this one process (in-process transport, no DDS), in
// free-running sim time, with out_dir:=DIR and free_running:=true passed as launch arguments. The report
// (DIR/report.md, summary.json, per-frame CSV) is written by the Evaluator; report.md is printed at the end.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/launch.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"

namespace fs = std::filesystem;
using namespace cornfusion;

namespace {

constexpr const char* kUsage =
    "usage: corn eval SCENARIO [--frames N] [--out DIR] [--threads N] [--set name:=value ...] [name:=value ...]\n"
    "       corn eval --compare A.yaml B.yaml ... [same options]\n"
    "  Runs launch_yaml/eval/SCENARIO.yaml (or a launch file) in this process, in free-running sim time, and\n"
    "  writes DIR/report.md, DIR/summary.json and per-frame CSVs (DIR default: eval/SCENARIO).\n"
    "  --frames N   stop after N evaluated camera frames (default: the scenario's end)\n"
    "  --threads N  executor threads (default 2)\n"
    "  --set / name:=value  launch arguments of the file (seed:=2, segmenter:=yolov8_onnx, ...)\n"
    "  --compare    run every file (into DIR/<name>/, DIR default eval/compare) and print one table of their\n"
    "               summary.json figures\n";

std::string eval_file(const std::string& scenario) {
  if (scenario.find('/') != std::string::npos || fs::path(scenario).extension() == ".yaml") return scenario;
  for (fs::path dir = fs::current_path();; dir = dir.parent_path()) {
    const fs::path f = dir / "launch_yaml" / "eval" / (scenario + ".yaml");
    if (fs::is_regular_file(f)) return fs::relative(f).string();
    if (dir == dir.root_path()) break;
  }
  throw tools::UsageError("no evaluation '" + scenario + "': no launch_yaml/eval/" + scenario +
                          ".yaml here or in a directory above");
}

uint64_t counter(const runtime::Component* c, const std::string& name) {
  if (c == nullptr) return 0;
  const auto m = c->counters();
  const auto it = m.find(name);
  return it == m.end() ? 0 : it->second;
}

std::string clock_text(double s) {
  const auto t = static_cast<long>(s + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

/// One Markdown table: a row per numeric value of the runs' summary.json files — nested ones by their dotted path
/// (range_err_cm.fused.beyond_30cm); the paper's figures ("paper") are left out — , a column per run.
std::string compare_table(const std::vector<std::string>& files, const std::vector<std::string>& dirs) {
  std::vector<std::map<std::string, nlohmann::json>> summaries;
  std::vector<std::string> keys;
  for (const std::string& d : dirs) {
    std::ifstream f(d + "/summary.json");
    nlohmann::json j = f ? nlohmann::json::parse(f, nullptr, false) : nlohmann::json();
    if (j.is_discarded() || !j.is_object()) j = nlohmann::json::object();
    std::map<std::string, nlohmann::json> values;
    const nlohmann::json flat = j.flatten();  // kept: items() refers to it
    for (const auto& [pointer, v] : flat.items()) {  // "/a/b" -> "a.b"
      if (pointer.empty()) continue;
      std::string key = pointer.substr(1);
      std::replace(key.begin(), key.end(), '/', '.');
      if (key.rfind("paper.", 0) == 0 || !(v.is_number() || v.is_null())) continue;
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
      values[key] = v;
    }
    summaries.push_back(std::move(values));
  }
  std::ostringstream o;
  o << "| key";
  for (const std::string& f : files) o << " | " << fs::path(f).stem().string();
  o << " |\n|---";
  for (std::size_t k = 0; k < files.size(); ++k) o << "|---:";
  o << "|\n";
  for (const std::string& key : keys) {
    o << "| " << key;
    for (const auto& values : summaries) {
      o << " | ";
      const auto it = values.find(key);
      if (it == values.end() || it->second.is_null()) {
        o << "–";
      } else if (it->second.is_number_integer()) {
        o << it->second.get<int64_t>();
      } else {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.2f", it->second.get<double>());
        o << buf;
      }
    }
    o << " |\n";
  }
  return o.str();
}

struct EvalOptions {
  int64_t frames = 0, threads = 2;
  std::vector<std::string> overrides;
  bool print_report = true;
};

int run_one(const std::string& file, const std::string& out, const EvalOptions& opt);

int run(tools::Args& args) {
  std::string out;
  std::vector<std::string> scenarios;
  bool compare = false;
  EvalOptions opt;
  int64_t& frames = opt.frames;
  int64_t& threads = opt.threads;
  std::vector<std::string>& overrides = opt.overrides;
  while (!args.done()) {
    const std::string w = args.next();
    if (w == "--frames") {
      frames = args.integer(w, 1, 100000000);
    } else if (w == "--out") {
      out = args.value(w);
    } else if (w == "--threads") {
      threads = args.integer(w, 1, 64);
    } else if (w == "--compare") {
      compare = true;
    } else if (w == "--set") {
      const std::string o = args.value(w);
      if (!tools::is_override(o)) throw tools::UsageError("--set takes name:=value, not '" + o + "'");
      overrides.push_back(o);
    } else if (tools::is_override(w)) {
      overrides.push_back(w);
    } else if (tools::is_option(w)) {
      throw tools::UsageError("unknown option " + w);
    } else {
      scenarios.push_back(w);
    }
  }
  if (scenarios.empty()) throw tools::UsageError("no scenario");
  if (!compare) {
    if (scenarios.size() > 1) throw tools::UsageError("a second scenario '" + scenarios[1] + "' (use --compare)");
    const std::string file = eval_file(scenarios.front());
    return run_one(file, out.empty() ? "eval/" + fs::path(file).stem().string() : out, opt);
  }
  // --compare: each file into OUT/<stem>/ (OUT default eval/compare), then one table of their summaries.
  if (scenarios.size() < 2) throw tools::UsageError("--compare needs at least two launch files");
  if (out.empty()) out = "eval/compare";
  std::vector<std::string> files, dirs;
  for (const std::string& s : scenarios) {
    files.push_back(eval_file(s));
    dirs.push_back(out + "/" + fs::path(files.back()).stem().string());
  }
  opt.print_report = false;
  int worst = tools::kExitOk;
  for (std::size_t k = 0; k < files.size(); ++k) worst = std::max(worst, run_one(files[k], dirs[k], opt));
  std::cout << compare_table(files, dirs);
  return worst;
}

int run_one(const std::string& file, const std::string& out, const EvalOptions& opt) {
  const int64_t frames = opt.frames, threads = opt.threads;
  std::vector<std::string> overrides = opt.overrides;
  overrides.insert(overrides.begin(), {"free_running:=true", "out_dir:=" + out});

  const runtime::LoadReport loaded = runtime::load_component_libraries(runtime::component_search_path());
  for (const std::string& e : loaded.errors) std::cerr << "corn eval: warning: " << e << "\n";
  runtime::LaunchDescription launch;
  try {
    launch = runtime::load_launch_file(file, overrides, runtime::ComponentRegistry::instance());
  } catch (const runtime::LaunchError& e) {
    std::cerr << e.what() << "\n";
    return tools::kExitUsage;
  }

  runtime::ContainerOptions co;
  co.process_name = "eval";
  co.dds.enabled = false;
  co.use_sim_time = true;
  co.threads = static_cast<std::size_t>(threads);
  co.diagnostics_period_s = 0.0;
  auto owned = std::make_unique<runtime::Container>(co);
  runtime::Container& container = *owned;
  const runtime::Component* evaluator = nullptr;
  const runtime::Component* simulator = nullptr;
  for (const runtime::LaunchProcess& p : launch.processes) {
    for (const runtime::LaunchComponent& lc : p.components) {
      runtime::Component& c = container.add(lc.class_name, lc.options);
      if (c.name().size() >= 9 && c.name().compare(c.name().size() - 9, 9, "evaluator") == 0) evaluator = &c;
      if (c.name().size() >= 9 && c.name().compare(c.name().size() - 9, 9, "simulator") == 0) simulator = &c;
    }
  }
  if (evaluator == nullptr) {
    std::cerr << "corn eval: " << file << " has no component named 'evaluator'\n";
    return tools::kExitUsage;
  }
  std::cerr << "corn eval: " << file << " -> " << out << "/\n";
  const auto t0 = std::chrono::steady_clock::now();
  std::atomic<bool> done{false};
  std::thread spinner([&] {
    container.spin();
    done = true;
  });
  const bool tty = isatty(fileno(stderr)) != 0;
  auto progress = [&](bool last) {
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const uint64_t n = counter(evaluator, "frames_evaluated");
    const double sim_s = static_cast<double>(container.clock().now()) * 1e-9;
    const double end_s = static_cast<double>(counter(simulator, "scenario_end_ms")) * 1e-3;
    const double frac = frames > 0 ? static_cast<double>(n) / static_cast<double>(frames)
                                   : end_s > 0.0 ? sim_s / end_s : 0.0;
    std::ostringstream line;
    const int width = 30;
    const int filled = std::clamp(static_cast<int>(frac * width + 0.5), 0, width);
    line << "[" << std::string(static_cast<std::size_t>(filled), '#') << std::string(static_cast<std::size_t>(width - filled), ' ')
         << "] " << n << " frames, sim " << clock_text(sim_s);
    if (end_s > 0.0) line << " / " << clock_text(end_s);
    line << ", wall " << clock_text(wall);
    if (frac > 0.01 && frac < 1.0) line << ", ETA " << clock_text(wall * (1.0 - frac) / frac);
    if (tty) {
      std::cerr << "\r" << line.str() << "   " << (last ? "\n" : "") << std::flush;
    } else if (last) {
      std::cerr << line.str() << "\n";
    }
  };
  int ticks = 0;
  while (!done) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    if (frames > 0 && counter(evaluator, "frames_evaluated") >= static_cast<uint64_t>(frames)) container.request_shutdown();
    if (++ticks % 5 == 0) progress(false);
  }
  spinner.join();
  progress(true);
  const int code = container.exit_code();
  owned.reset();  // destroys the components: the Evaluator writes its final report
  std::ifstream report(out + "/report.md");
  if (report && opt.print_report) std::cout << report.rdbuf();
  return code == 0 ? tools::kExitOk : tools::kExitFailure;
}

}  // namespace

int main(int argc, char** argv) { return tools::run_command("corn eval", kUsage, argc, argv, true, run); }
