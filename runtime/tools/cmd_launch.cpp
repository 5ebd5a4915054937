// `corn launch` (the launcher: one child container per process) and `corn container` (one
// container in this process: what the launcher's children run, and a way to run one by hand).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "cli.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/logger.hpp"
#include "launcher.hpp"

namespace cornfusion::tools {

namespace {

std::atomic<runtime::Launcher*> g_launcher{nullptr};
std::atomic<runtime::Container*> g_container{nullptr};

void stop_launcher() noexcept {
  if (runtime::Launcher* l = g_launcher.load()) l->request_stop();
}

void stop_container() noexcept {
  if (runtime::Container* c = g_container.load()) c->request_shutdown();
}

/// Clears a global pointer when the object it points to goes away.
template <typename T>
struct Published {
  std::atomic<T*>& slot;
  Published(std::atomic<T*>& s, T* p) : slot(s) { slot.store(p); }
  ~Published() { slot.store(nullptr); }
  Published(const Published&) = delete;
  Published& operator=(const Published&) = delete;
};

std::string without_final_newline(std::string s) {
  while (!s.empty() && s.back() == '\n') s.pop_back();
  return s;
}

std::string self_executable() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find this executable (/proc/self/exe): " + ec.message());
  return exe.string();
}

}  // namespace

int cmd_launch(Args& args) {
  bool single = false;
  bool strict = false;
  runtime::LauncherOptions options;
  const LaunchArgs la = parse_launch_args(args, [&](const std::string& a) {
    if (a == "--single-process") {
      single = true;
    } else if (a == "--strict-graph") {
      strict = true;
    } else if (a == "--duration") {
      options.duration_s = args.seconds(a);
      if (options.duration_s <= 0.0) throw UsageError("--duration needs a number of seconds > 0");
    } else if (a == "--stop-timeout") {
      options.stop_timeout_s = args.seconds(a);
    } else {
      return false;
    }
    return true;
  });
  const std::string& file = la.file;
  const std::vector<std::string>& overrides = la.overrides;

  load_components();
  const auto launch = load_launch(file, overrides);
  if (!launch) return kExitUsage;
  const std::vector<const runtime::LaunchProcess*> selected = select_processes(*launch, la.processes);

  const std::string exe = self_executable();
  const auto container_argv = [&](const std::vector<const runtime::LaunchProcess*>& ps) {
    std::vector<std::string> argv = {exe, "container", file};
    for (const auto* p : ps) {
      argv.push_back("--process");
      argv.push_back(p->name);
    }
    argv.insert(argv.end(), overrides.begin(), overrides.end());
    if (strict) argv.push_back("--strict-graph");
    return argv;
  };

  runtime::Launcher launcher(options);
  if (single && selected.size() > 1) {
    // One child for all: it respawns if any process asks for it, with the shortest first delay.
    runtime::ChildSpec child;
    child.name = "all";
    child.argv = container_argv(selected);
    child.respawn = false;
    child.respawn_delay_s = selected.front()->respawn_delay_s;
    child.max_respawns = 0;
    for (const auto* p : selected) {
      if (!p->respawn) continue;
      child.respawn_delay_s = child.respawn ? std::min(child.respawn_delay_s, p->respawn_delay_s) : p->respawn_delay_s;
      child.max_respawns = std::max(child.max_respawns, p->max_respawns);
      child.respawn = true;
    }
    launcher.add(std::move(child));
  } else {
    for (const auto* p : selected) {
      runtime::ChildSpec child;
      child.name = p->name;
      child.argv = container_argv({p});
      child.respawn = p->respawn;
      child.respawn_delay_s = p->respawn_delay_s;
      child.max_respawns = p->max_respawns;
      child.required = p->required;
      launcher.add(std::move(child));
    }
  }
  const Published<runtime::Launcher> published(g_launcher, &launcher);
  install_stop_handlers(&stop_launcher);
  if (stop_requested()) return kExitOk;  // stopped before anything started
  return launcher.run();
}

int cmd_container(Args& args) {
  // Handlers first: a stop signal during start-up ends the process cleanly, not by default action.
  install_stop_handlers(&stop_container);
  bool strict = false;
  double discovery_wait_s = 2.0;
  const LaunchArgs la = parse_launch_args(args, [&](const std::string& a) {
    if (a == "--strict-graph") {
      strict = true;
    } else if (a == "--discovery-wait") {
      discovery_wait_s = args.seconds(a);
    } else {
      return false;
    }
    return true;
  });
  const std::string& file = la.file;
  const std::vector<std::string>& overrides = la.overrides;
  const std::vector<std::string>& processes = la.processes;
  load_components();
  const auto launch = load_launch(file, overrides);
  if (!launch) return kExitUsage;
  strict = strict || launch->strict_graph;
  const std::vector<const runtime::LaunchProcess*> selected = select_processes(*launch, processes);
  const runtime::ContainerOptions options = merged_options(selected);
  const runtime::Logger log(options.process_name);

  std::unique_ptr<runtime::Container> container;
  try {
    container = std::make_unique<runtime::Container>(options);
  } catch (const std::exception& e) {
    log.error(std::string("cannot create the container: ") + e.what());
    return kExitFailure;
  }
  const Published<runtime::Container> published(g_container, container.get());
  if (stop_requested()) container->request_shutdown();
  std::size_t count = 0;
  for (const auto* p : selected) {
    for (const runtime::LaunchComponent& c : p->components) {
      try {
        container->add(c.class_name, c.options);
        ++count;
      } catch (const std::exception& e) {
        const std::string ns = c.options.ns.empty() || c.options.ns == "/" ? "/" : c.options.ns + "/";
        log.error(c.file + ":" + std::to_string(c.line) + ":" + std::to_string(c.column) +
                  ": cannot create component '" + ns + c.options.name + "' (" + c.class_name + "): " + e.what());
        return kExitFailure;
      }
    }
  }
  container->start();

  // The graph check: give discovery a moment to find the other processes' endpoints.
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(options.dds.enabled ? discovery_wait_s : 0.0));
  runtime::GraphReport report = container->check_graph();
  while (!report.ok() && !stop_requested() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    report = container->check_graph();
  }
  if (!report.ok() && !stop_requested()) {
    if (strict) {
      log.error("graph check failed (strict_graph):\n" + without_final_newline(report.to_text()));
      container->shutdown(false);
      return kExitFailure;
    }
    log.warn("graph check:\n" + without_final_newline(report.to_text()));
  }
  log.info(std::to_string(count) + " component(s) running");
  container->spin();
  const int code = container->exit_code();
  if (code != 0) log.error("a component asked the process to exit (code " + std::to_string(code) + ")");
  return code;
}

}  // namespace cornfusion::tools
