#include "cli.hpp"

#include <signal.h>

#include <csignal>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>

#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"

namespace cornfusion::tools {

Args::Args(const std::vector<std::string>& words) {
  for (const std::string& w : words) {
    const std::size_t eq = w.find('=');
    if (w.rfind("--", 0) == 0 && eq != std::string::npos && w.find(":=") == std::string::npos) {
      words_.push_back(w.substr(0, eq));
      words_.push_back(w.substr(eq + 1));
    } else {
      words_.push_back(w);
    }
  }
}

std::string Args::value(const std::string& flag) {
  if (done()) throw UsageError(flag + " needs a value");
  return next();
}

double Args::seconds(const std::string& flag) {
  const std::string v = value(flag);
  errno = 0;
  char* end = nullptr;
  const double s = std::strtod(v.c_str(), &end);
  if (v.empty() || end != v.c_str() + v.size() || errno != 0 || !std::isfinite(s) || s < 0.0) {
    throw UsageError(flag + " needs a number of seconds >= 0, not '" + v + "'");
  }
  return s;
}

int64_t Args::integer(const std::string& flag, int64_t min, int64_t max) {
  const std::string v = value(flag);
  errno = 0;
  char* end = nullptr;
  const long long n = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || end != v.c_str() + v.size() || errno != 0 || n < min || n > max) {
    throw UsageError(flag + " needs an integer from " + std::to_string(min) + " to " + std::to_string(max) +
                     ", not '" + v + "'");
  }
  return n;
}

bool is_option(const std::string& word) { return word.size() > 1 && word[0] == '-' && !is_override(word); }

int run_command(const char* name, const char* usage, int argc, char** argv, bool empty_is_usage_error,
                const std::function<int(Args&)>& fn) {
  const std::vector<std::string> words(argv + 1, argv + argc);
  if (words.empty() && empty_is_usage_error) {
    std::cerr << usage;
    return kExitUsage;
  }
  if (!words.empty() && (words[0] == "--help" || words[0] == "-h" || words[0] == "help")) {
    std::cout << usage;
    return kExitOk;
  }
  try {
    Args args(words);
    return fn(args);
  } catch (const UsageError& e) {
    std::cerr << name << ": " << e.what() << "\n" << usage;
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << name << ": " << e.what() << "\n";
    return kExitFailure;
  }
}

bool is_override(const std::string& word) {
  const std::size_t sep = word.find(":=");
  return sep != std::string::npos && sep > 0;
}

LaunchArgs parse_launch_args(Args& args, const std::function<bool(const std::string&)>& own_option) {
  LaunchArgs out;
  while (!args.done()) {
    const std::string a = args.next();
    if (a == "--process") {
      out.processes.push_back(args.value(a));
    } else if (own_option(a)) {
      continue;
    } else if (is_option(a)) {
      throw UsageError("unknown option '" + a + "'");
    } else if (is_override(a)) {
      out.overrides.push_back(a);
    } else if (out.file.empty()) {
      out.file = a;
    } else {
      throw UsageError("one launch file, not '" + out.file + "' and '" + a + "'");
    }
  }
  if (out.file.empty()) throw UsageError("which launch file?");
  return out;
}

bool DdsFlags::take(const std::string& flag, Args& args) {
  if (flag == "--domain") {
    options.domain_id = static_cast<uint32_t>(args.integer(flag, 0, 232));
  } else if (flag == "--discovery") {
    const std::string v = args.value(flag);
    if (v == "localhost") {
      options.discovery = runtime::DdsOptions::Discovery::kLocalhost;
    } else if (v == "multicast") {
      options.discovery = runtime::DdsOptions::Discovery::kMulticast;
    } else if (v == "peers") {
      options.discovery = runtime::DdsOptions::Discovery::kPeers;
    } else {
      throw UsageError("--discovery is localhost, multicast or peers, not '" + v + "'");
    }
  } else if (flag == "--peer") {
    options.initial_peers.push_back(args.value(flag));
  } else {
    return false;
  }
  return true;
}

runtime::DdsOptions DdsFlags::finish() const {
  runtime::DdsOptions o = options;
  if (!o.initial_peers.empty() && o.discovery == runtime::DdsOptions::Discovery::kLocalhost) {
    o.discovery = runtime::DdsOptions::Discovery::kPeers;  // --peer alone means peers mode
  }
  if (o.discovery == runtime::DdsOptions::Discovery::kPeers && o.initial_peers.empty()) {
    throw UsageError("--discovery peers needs at least one --peer IP");
  }
  return o;
}

void load_components() {
  const runtime::LoadReport report = runtime::load_component_libraries(runtime::component_search_path());
  for (const std::string& e : report.errors) std::cerr << "corn: warning: " << e << "\n";
}

std::optional<runtime::LaunchDescription> load_launch(const std::string& file,
                                                       const std::vector<std::string>& overrides) {
  try {
    return runtime::load_launch_file(file, overrides, runtime::ComponentRegistry::instance());
  } catch (const runtime::LaunchError& e) {
    std::cerr << e.what() << "\n";
  } catch (const std::exception& e) {  // the loader promises LaunchError; be safe on bad input anyway
    std::cerr << file << ": " << e.what() << "\n";
  }
  return std::nullopt;
}

std::vector<const runtime::LaunchProcess*> select_processes(const runtime::LaunchDescription& launch,
                                                            const std::vector<std::string>& names) {
  std::vector<const runtime::LaunchProcess*> out;
  std::string all;
  for (const auto& p : launch.processes) all += (all.empty() ? "" : ", ") + p.name;
  for (const std::string& n : names) {
    bool found = false;
    for (const auto& p : launch.processes) found = found || p.name == n;
    if (!found) throw UsageError("no process '" + n + "' in " + launch.file + " (processes: " + all + ")");
  }
  for (const auto& p : launch.processes) {
    bool wanted = names.empty();
    for (const std::string& n : names) wanted = wanted || p.name == n;
    if (wanted) out.push_back(&p);
  }
  return out;
}

runtime::ContainerOptions merged_options(const std::vector<const runtime::LaunchProcess*>& processes) {
  runtime::ContainerOptions o = processes.at(0)->container;
  for (std::size_t i = 1; i < processes.size(); ++i) {
    const runtime::ContainerOptions& p = processes[i]->container;
    o.process_name += "+" + p.process_name;
    o.threads = std::max(o.threads, p.threads);
    o.use_sim_time = o.use_sim_time || p.use_sim_time;
  }
  return o;
}

namespace {
volatile std::sig_atomic_t g_stop = 0;
std::atomic<void (*)() noexcept> g_hook{nullptr};

extern "C" void on_stop_signal(int) {
  const int saved = errno;
  g_stop = 1;
  if (auto* hook = g_hook.load()) hook();
  errno = saved;
}
}  // namespace

void install_stop_handlers(void (*hook)() noexcept) {
  g_hook.store(hook);
  struct sigaction sa;
  std::memset(&sa, 0, sizeof(sa));
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &sa, nullptr);
  struct sigaction ign;
  std::memset(&ign, 0, sizeof(ign));
  ign.sa_handler = SIG_IGN;
  sigaction(SIGPIPE, &ign, nullptr);
}

bool stop_requested() noexcept { return g_stop != 0; }

}  // namespace cornfusion::tools
