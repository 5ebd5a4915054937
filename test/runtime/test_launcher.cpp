// The launcher and the corn CLI.
//
// Part 1 drives runtime::Launcher directly with /bin/sh children (prefixing, exit codes, respawn,
// stop escalation). Part 2 runs the corn binary on launch files in launch/launcher_*.yaml with the
// toy components of launcher_toys.cpp: supervision of real containers (SIGTERM, SIGKILL of the
// launcher, respawn, failures, --process, --single-process, --duration, --strict-graph), bad input,
// `corn component list`, `corn graph`, `corn topic`. Part 3 tests the CLI's printers and helpers.
//
// DDS: each test that starts containers uses its own domain in 60-69 and localhost discovery.
// Waiting is always for a condition, with a timeout; never a fixed sleep.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "inspect.hpp"
#include "launcher.hpp"
#include "message_yaml.hpp"
#include "message_yaml_gen.hpp"
#include "sensor_msgs/msg/PointCloud2.h"
#include "std_msgs/msg/Header.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using cornfusion::runtime::ChildSpec;
using cornfusion::runtime::EndpointInfo;
using cornfusion::runtime::Launcher;
using cornfusion::runtime::LauncherOptions;

const std::string kCorn = CORN_BIN;
const std::string kFixtures = LAUNCHER_FIXTURES;

std::string fixture(const std::string& name) { return kFixtures + "/" + name; }

/// Polls `pred` every 20 ms until it holds (true) or `timeout` passes (false).
bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= deadline) return pred();
    std::this_thread::sleep_for(20ms);
  }
  return true;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::size_t occurrences(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

/// A fresh directory under the system's temp directory, removed at the end.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "corn_launcher_XXXXXX").string();
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// ---- processes ------------------------------------------------------------------------------------

/// The parent pid and state of a process from /proc, if it exists.
struct ProcInfo {
  pid_t ppid = 0;
  char state = '?';
};
std::optional<ProcInfo> proc_info(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  if (!std::getline(in, stat)) return std::nullopt;
  const std::size_t close = stat.rfind(')');  // the command name may hold spaces and parentheses
  if (close == std::string::npos) return std::nullopt;
  std::istringstream rest(stat.substr(close + 1));
  ProcInfo info;
  rest >> info.state >> info.ppid;
  return info;
}

/// Running: exists and is not a zombie.
bool running(pid_t pid) {
  const auto info = proc_info(pid);
  return info && info->state != 'Z' && info->state != 'X';
}

std::string cmdline(pid_t pid) {
  std::string s = read_file("/proc/" + std::to_string(pid) + "/cmdline");
  for (char& c : s) {
    if (c == '\0') c = ' ';
  }
  return s;
}

/// Running children of `parent` (scanning /proc).
std::vector<pid_t> children_of(pid_t parent) {
  std::vector<pid_t> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/proc", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(name));
    const auto info = proc_info(pid);
    if (info && info->ppid == parent && info->state != 'Z') out.push_back(pid);
  }
  return out;
}

/// The running child of `parent` whose command line holds `part`, or 0.
pid_t child_with(pid_t parent, const std::string& part) {
  for (pid_t c : children_of(parent)) {
    if (contains(cmdline(c), part)) return c;
  }
  return 0;
}

/// `corn ARGS...` in the background, stdout and stderr into files.
class Corn {
 public:
  explicit Corn(const std::vector<std::string>& args) {
    out_ = dir_.path() / "stdout";
    err_ = dir_.path() / "stderr";
    std::vector<std::string> argv = {kCorn};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    const int out_fd = ::open(out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    const int err_fd = ::open(err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(out_fd, 1);
      ::dup2(err_fd, 2);
      ::execv(cargv[0], cargv.data());
      ::_exit(127);
    }
    ::close(out_fd);
    ::close(err_fd);
    if (pid_ < 0) throw std::runtime_error("fork failed");
  }

  ~Corn() {
    if (!status_) {
      // A failed test: take everything down (the children follow through PDEATHSIG).
      const std::vector<pid_t> kids = children_of(pid_);
      ::kill(pid_, SIGKILL);
      for (pid_t k : kids) ::kill(k, SIGKILL);
      wait_exit(10s);
    }
  }

  pid_t pid() const { return pid_; }
  std::string out() const { return read_file(out_); }
  std::string err() const { return read_file(err_); }
  std::string all() const { return out() + err(); }

  /// The wait status once it exited within `timeout`.
  std::optional<int> wait_exit(std::chrono::milliseconds timeout) {
    if (status_) return status_;
    wait_until(
        [&] {
          int st = 0;
          if (::waitpid(pid_, &st, WNOHANG) == pid_) status_ = st;
          return status_.has_value();
        },
        timeout);
    return status_;
  }

  /// The exit code if it exited normally within `timeout`; -1 on timeout, -2 for a signal.
  int exit_code(std::chrono::milliseconds timeout) {
    const auto st = wait_exit(timeout);
    if (!st) return -1;
    return WIFEXITED(*st) ? WEXITSTATUS(*st) : -2;
  }

  bool wait_output(const std::string& part, std::chrono::milliseconds timeout) const {
    return wait_until([&] { return contains(all(), part); }, timeout);
  }

 private:
  TempDir dir_;
  fs::path out_;
  fs::path err_;
  pid_t pid_ = -1;
  std::optional<int> status_;
};

/// Runs `corn ARGS...` to its end (at most `timeout`).
struct Finished {
  int code = -1;
  std::string out;
  std::string err;
};
Finished corn(const std::vector<std::string>& args, std::chrono::milliseconds timeout = 60s) {
  Corn c(args);
  Finished f;
  f.code = c.exit_code(timeout);
  f.out = c.out();
  f.err = c.err();
  return f;
}

// ---- Part 1: the Launcher class with shell children ---------------------------------------------

/// A Launcher writing into files, run on this thread.
struct LauncherRun {
  TempDir dir;
  int out_fd = -1;
  int err_fd = -1;
  LauncherOptions options;

  LauncherRun() {
    out_fd = ::open((dir.path() / "out").c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    err_fd = ::open((dir.path() / "err").c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    options.out_fd = out_fd;
    options.err_fd = err_fd;
  }
  ~LauncherRun() {
    ::close(out_fd);
    ::close(err_fd);
  }
  std::string out() const { return read_file(dir.path() / "out"); }
  std::string err() const { return read_file(dir.path() / "err"); }
};

ChildSpec sh(const std::string& name, const std::string& script) {
  ChildSpec c;
  c.name = name;
  c.argv = {"/bin/sh", "-c", script};
  return c;
}

TEST(LauncherClass, PrefixesEveryLineOfStdoutAndStderr) {
  LauncherRun r;
  Launcher l(r.options);
  l.add(sh("alpha", "echo one; echo two >&2; printf 'no newline'"));
  l.add(sh("beta", "echo three"));
  EXPECT_EQ(l.run(), 0);
  EXPECT_TRUE(contains(r.out(), "[alpha] one\n"));
  EXPECT_TRUE(contains(r.out(), "[alpha] no newline\n"));
  EXPECT_TRUE(contains(r.out(), "[beta] three\n"));
  EXPECT_TRUE(contains(r.err(), "[alpha] two\n"));
  EXPECT_FALSE(contains(r.out(), "two"));
}

TEST(LauncherClass, FailureOfOneChildStopsTheOthersAndFails) {
  LauncherRun r;
  r.options.stop_timeout_s = 10.0;
  Launcher l(r.options);
  l.add(sh("bad", "exit 3"));
  l.add(sh("long", "exec sleep 60"));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(l.run(), 1);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 8s);  // 'long' was stopped, not waited for
  EXPECT_TRUE(contains(r.err(), "'bad'"));
  EXPECT_TRUE(contains(r.err(), "exited with code 3"));
}

TEST(LauncherClass, RespawnsUpToMaxRespawnsThenFails) {
  LauncherRun r;
  Launcher l(r.options);
  ChildSpec c = sh("flaky", "echo run; exit 1");
  c.respawn = true;
  c.respawn_delay_s = 0.01;
  c.max_respawns = 3;
  l.add(c);
  EXPECT_EQ(l.run(), 1);
  EXPECT_EQ(occurrences(r.out(), "[flaky] run\n"), 4u);  // the first start and 3 respawns
  EXPECT_TRUE(contains(r.err(), "respawn 3 of 3"));
  EXPECT_TRUE(contains(r.err(), "used its 3 respawns"));
}

TEST(LauncherClass, BackOffDoublesPerQuickFailure) {
  LauncherRun r;
  Launcher l(r.options);
  ChildSpec c = sh("flaky", "exit 1");
  c.respawn = true;
  c.respawn_delay_s = 0.05;
  c.max_respawns = 3;
  l.add(c);
  EXPECT_EQ(l.run(), 1);
  const std::string err = r.err();
  EXPECT_TRUE(contains(err, "respawning in 0.05 s (respawn 1 of 3)")) << err;
  EXPECT_TRUE(contains(err, "respawning in 0.1 s (respawn 2 of 3)")) << err;
  EXPECT_TRUE(contains(err, "respawning in 0.2 s (respawn 3 of 3)")) << err;
}

TEST(LauncherClass, BackOffStartsAgainAfterAStableRun) {
  LauncherRun r;
  r.options.stable_run_s = 0.0;  // every run counts as stable
  Launcher l(r.options);
  ChildSpec c = sh("flaky", "exit 1");
  c.respawn = true;
  c.respawn_delay_s = 0.05;
  c.max_respawns = 3;
  l.add(c);
  EXPECT_EQ(l.run(), 1);
  EXPECT_EQ(occurrences(r.err(), "respawning in 0.05 s"), 3u) << r.err();
}

TEST(LauncherClass, StopRequestedBeforeRunStartsNothing) {
  LauncherRun r;
  Launcher l(r.options);
  l.add(sh("never", "echo started"));
  l.request_stop();
  EXPECT_EQ(l.run(), 0);
  EXPECT_FALSE(contains(r.out(), "started"));
}

TEST(LauncherClass, ChildExitingZeroIsNotRespawned) {
  LauncherRun r;
  Launcher l(r.options);
  ChildSpec c = sh("once", "echo done");
  c.respawn = true;
  l.add(c);
  EXPECT_EQ(l.run(), 0);
  EXPECT_EQ(occurrences(r.out(), "[once] done"), 1u);
}

TEST(LauncherClass, RequiredChildFinishingStopsTheOthersWithSuccess) {
  LauncherRun r;
  Launcher l(r.options);
  ChildSpec source = sh("source", "echo done");
  source.required = true;
  l.add(source);
  l.add(sh("consumer", "exec sleep 60"));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(l.run(), 0);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 8s);  // 'consumer' was stopped, not waited for
  EXPECT_TRUE(contains(r.err(), "'source' is required and has finished"));
}

TEST(LauncherClass, RequestStopEndsCleanly) {
  LauncherRun r;
  Launcher l(r.options);
  l.add(sh("sleeper", "echo ready; exec sleep 60"));
  std::thread stopper([&] {
    wait_until([&] { return contains(r.out(), "[sleeper] ready"); }, 10s);
    l.request_stop();
  });
  EXPECT_EQ(l.run(), 0);  // killed by our SIGTERM: a clean stop
  stopper.join();
  EXPECT_TRUE(contains(r.err(), "stop requested"));
}

TEST(LauncherClass, ChildIgnoringSigtermIsKilledAfterTheTimeoutAndFails) {
  LauncherRun r;
  r.options.stop_timeout_s = 0.5;
  Launcher l(r.options);
  l.add(sh("stubborn", "trap '' TERM; echo ready; while :; do sleep 0.05; done"));
  std::thread stopper([&] {
    wait_until([&] { return contains(r.out(), "[stubborn] ready"); }, 10s);
    l.request_stop();
  });
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(l.run(), 1);
  stopper.join();
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 500ms);
  EXPECT_TRUE(contains(r.err(), "SIGKILL"));
}

TEST(LauncherClass, DurationStopsEverythingWithSuccess) {
  LauncherRun r;
  r.options.duration_s = 0.3;
  Launcher l(r.options);
  l.add(sh("a", "exec sleep 60"));
  l.add(sh("b", "exec sleep 60"));
  EXPECT_EQ(l.run(), 0);
  EXPECT_TRUE(contains(r.err(), "duration"));
}

TEST(LauncherClass, UnexecutableCommandFails) {
  LauncherRun r;
  Launcher l(r.options);
  ChildSpec c;
  c.name = "ghost";
  c.argv = {"/nonexistent/corn-test-binary"};
  l.add(c);
  EXPECT_EQ(l.run(), 1);
  EXPECT_TRUE(contains(r.err(), "[ghost] [launch] cannot execute /nonexistent/corn-test-binary"));
}

// ---- Part 2: corn launch with real containers -------------------------------------------------------

TEST(CornLaunch, SigtermStopsEveryChildAndExitsZero) {
  Corn launch({"launch", fixture("launcher_two.yaml"), "domain:=60"});
  ASSERT_TRUE(wait_until([&] { return children_of(launch.pid()).size() == 2; }, 20s)) << launch.all();
  const std::vector<pid_t> kids = children_of(launch.pid());
  // Output is prefixed, and the sink in one process receives from the ticker in the other.
  ASSERT_TRUE(launch.wait_output("[listener] ", 20s)) << launch.all();
  ASSERT_TRUE(launch.wait_output("received 10", 30s)) << launch.all();
  ::kill(launch.pid(), SIGTERM);
  EXPECT_EQ(launch.exit_code(30s), 0) << launch.all();
  for (pid_t k : kids) EXPECT_TRUE(wait_until([&] { return !running(k); }, 10s)) << "child " << k << " still runs";
}

TEST(CornLaunch, SigkillOfTheLauncherTakesTheChildrenDown) {
  Corn launch({"launch", fixture("launcher_two.yaml"), "domain:=61"});
  ASSERT_TRUE(wait_until([&] { return children_of(launch.pid()).size() == 2; }, 20s)) << launch.all();
  const std::vector<pid_t> kids = children_of(launch.pid());
  ::kill(launch.pid(), SIGKILL);
  ASSERT_TRUE(launch.wait_exit(10s).has_value());
  for (pid_t k : kids) EXPECT_TRUE(wait_until([&] { return !running(k); }, 15s)) << "orphan " << k << " still runs";
}

TEST(CornLaunch, KilledContainerIsRespawned) {
  Corn launch({"launch", fixture("launcher_two.yaml"), "domain:=62", "respawn:=true"});
  pid_t first = 0;
  ASSERT_TRUE(wait_until([&] { return (first = child_with(launch.pid(), "--process listener")) != 0; }, 20s))
      << launch.all();
  ASSERT_TRUE(launch.wait_output("received 5\n", 30s)) << launch.all();  // the first container works
  ::kill(first, SIGKILL);
  pid_t second = 0;
  ASSERT_TRUE(wait_until(
      [&] {
        second = child_with(launch.pid(), "--process listener");
        return second != 0 && second != first;
      },
      20s))
      << launch.all();
  EXPECT_TRUE(contains(launch.err(), "respawning in"));
  // The new container works: its sink receives again (a second "received 5" line).
  EXPECT_TRUE(wait_until([&] { return occurrences(launch.all(), "received 5\n") >= 2; }, 30s)) << launch.all();
  ::kill(launch.pid(), SIGTERM);
  EXPECT_EQ(launch.exit_code(30s), 0) << launch.all();  // a respawned failure is not a failed run
  EXPECT_TRUE(wait_until([&] { return !running(second); }, 10s));
}

TEST(CornLaunch, CrashingComponentWithoutRespawnFailsTheLaunch) {
  const Finished f = corn({"launch", fixture("launcher_crash.yaml"), "domain:=63"});
  EXPECT_EQ(f.code, 1) << f.err;
  EXPECT_TRUE(contains(f.err, "exited with code 3")) << f.err;
  EXPECT_TRUE(contains(f.err, "[crashy] ")) << f.err;
}

TEST(CornLaunch, AbortingComponentFailsTheLaunch) {
  const Finished f = corn({"launch", fixture("launcher_crash.yaml"), "domain:=63", "mode:=abort"});
  EXPECT_EQ(f.code, 1) << f.err;
  EXPECT_TRUE(contains(f.err, "SIGABRT")) << f.err;
}

TEST(CornLaunch, ThrowingCallbackWithExitProcessPolicyFailsTheLaunch) {
  const Finished f = corn({"launch", fixture("launcher_throw.yaml")});
  EXPECT_EQ(f.code, 1) << f.err;
  EXPECT_TRUE(contains(f.err, "deliberate failure")) << f.err;
  EXPECT_TRUE(contains(f.err, "'throwing'")) << f.err;
  EXPECT_FALSE(contains(f.err, "exited with code 0")) << f.err;
}

TEST(CornLaunch, RespawnGivesUpAfterMaxRespawns) {
  const Finished f =
      corn({"launch", fixture("launcher_crash.yaml"), "domain:=63", "respawn:=true", "max_respawns:=2"});
  EXPECT_EQ(f.code, 1) << f.err;
  EXPECT_EQ(occurrences(f.err, "[launch] started 'crashy'"), 3u) << f.err;
  EXPECT_TRUE(contains(f.err, "used its 2 respawns")) << f.err;
}

TEST(CornLaunch, ProcessOptionStartsOnlyThatProcess) {
  Corn launch({"launch", fixture("launcher_two.yaml"), "domain:=64", "--process", "talker"});
  ASSERT_TRUE(wait_until([&] { return child_with(launch.pid(), "--process talker") != 0; }, 20s)) << launch.all();
  ASSERT_TRUE(launch.wait_output("ticking on /launcher/chatter", 20s)) << launch.all();
  EXPECT_EQ(children_of(launch.pid()).size(), 1u);
  ::kill(launch.pid(), SIGTERM);
  EXPECT_EQ(launch.exit_code(30s), 0) << launch.all();
  EXPECT_FALSE(contains(launch.all(), "listener")) << launch.all();
}

TEST(CornLaunch, SingleProcessRunsEverythingInOneContainer) {
  Corn launch({"launch", fixture("launcher_two.yaml"), "domain:=66", "--single-process"});
  ASSERT_TRUE(launch.wait_output("[all] ", 20s)) << launch.all();
  ASSERT_TRUE(launch.wait_output("received 10", 30s)) << launch.all();
  EXPECT_EQ(children_of(launch.pid()).size(), 1u);
  ::kill(launch.pid(), SIGINT);
  EXPECT_EQ(launch.exit_code(30s), 0) << launch.all();
}

TEST(CornLaunch, DurationEndsTheRunWithSuccess) {
  const Finished f = corn({"launch", fixture("launcher_two.yaml"), "domain:=65", "--duration", "2"});
  EXPECT_EQ(f.code, 0) << f.err;
  EXPECT_TRUE(contains(f.err, "duration")) << f.err;
}

TEST(CornLaunch, StrictGraphFailsOnAnInputNobodyPublishes) {
  const Finished f = corn({"launch", fixture("launcher_unfed.yaml"), "--strict-graph"});
  EXPECT_EQ(f.code, 1) << f.err;
  EXPECT_TRUE(contains(f.err, "input nobody publishes: /launcher/nobody_publishes_this")) << f.err;
}

TEST(CornLaunch, GraphProblemIsAWarningWithoutStrictGraph) {
  Corn launch({"launch", fixture("launcher_unfed.yaml")});
  ASSERT_TRUE(launch.wait_output("input nobody publishes", 30s)) << launch.all();
  ASSERT_TRUE(launch.wait_output("component(s) running", 10s)) << launch.all();
  ::kill(launch.pid(), SIGTERM);
  EXPECT_EQ(launch.exit_code(30s), 0) << launch.all();
}

TEST(CornLaunch, BadLaunchFileExitsTwoWithFileAndLineBeforeAnyChild) {
  const Finished f = corn({"launch", fixture("launcher_bad.yaml")});
  EXPECT_EQ(f.code, 2);
  EXPECT_TRUE(contains(f.err, "launcher_bad.yaml:9:")) << f.err;
  EXPECT_TRUE(contains(f.err, "no_such_parameter")) << f.err;
  EXPECT_FALSE(contains(f.err, "[launch] started")) << f.err;
}

TEST(CornLaunch, UsageErrorsExitTwo) {
  EXPECT_EQ(corn({"launch"}).code, 2);
  EXPECT_EQ(corn({"launch", fixture("launcher_two.yaml"), "--bogus"}).code, 2);
  EXPECT_EQ(corn({"launch", fixture("launcher_two.yaml"), "--duration", "soon"}).code, 2);
  EXPECT_EQ(corn({"launch", fixture("does_not_exist.yaml")}).code, 2);
  EXPECT_EQ(corn({"launch", fixture("launcher_two.yaml"), "nosuch:=1"}).code, 2);
  EXPECT_EQ(corn({"frobnicate"}).code, 2);
  EXPECT_EQ(corn({}).code, 2);
  const Finished f = corn({"launch", fixture("launcher_two.yaml"), "--process", "nope"});
  EXPECT_EQ(f.code, 2);
  EXPECT_TRUE(contains(f.err, "processes: talker, listener")) << f.err;
  EXPECT_EQ(corn({"--help"}).code, 0);
}

// ---- Part 2b: corn component list, corn graph, corn topic ---------------------------------------------

TEST(CornComponent, ListShowsTheToyClassesAndTheirParameters) {
  const Finished plain = corn({"component", "list"});
  EXPECT_EQ(plain.code, 0) << plain.err;
  for (const char* cls : {"launcher_toys::Ticker", "launcher_toys::Sink", "launcher_toys::Crasher",
                          "launcher_toys::Thrower"}) {
    EXPECT_TRUE(contains(plain.out, cls)) << cls << "\n" << plain.out;
  }
  EXPECT_TRUE(contains(plain.out, "libcornfusion_launcher_toys.so"));
  EXPECT_FALSE(contains(plain.out, "period_s"));
  const Finished params = corn({"component", "list", "--params"});
  EXPECT_EQ(params.code, 0);
  EXPECT_TRUE(contains(params.out, "period_s (double, default 0.05)")) << params.out;
  EXPECT_TRUE(contains(params.out, "mode (string, default \"exit\")")) << params.out;
  EXPECT_EQ(corn({"component", "frob"}).code, 2);
}

TEST(CornGraph, PrintsDotWithAnEdgePerTopic) {
  const Finished f = corn({"graph", fixture("launcher_two.yaml")});
  EXPECT_EQ(f.code, 0) << f.err;
  EXPECT_TRUE(contains(f.out, "digraph \"launcher_two\" {")) << f.out;
  EXPECT_TRUE(contains(f.out, "subgraph \"cluster_talker\"")) << f.out;
  EXPECT_TRUE(contains(f.out, "subgraph \"cluster_listener\"")) << f.out;
  EXPECT_TRUE(contains(f.out, "\"/ticker\" -> \"/sink\" [label=\"/launcher/chatter\"")) << f.out;
  EXPECT_EQ(corn({"graph", fixture("launcher_bad.yaml")}).code, 2);
}

TEST(CornTopic, ListInfoEchoHzSeeARunningGraph) {
  Corn launch({"launch", fixture("launcher_two.yaml"), "domain:=68", "--process", "talker"});
  ASSERT_TRUE(launch.wait_output("ticking on /launcher/chatter", 20s)) << launch.all();

  const Finished list = corn({"topic", "list", "--domain", "68", "--wait", "5"});
  EXPECT_EQ(list.code, 0) << list.err;
  EXPECT_TRUE(contains(list.out, "/launcher/chatter")) << list.out << list.err;
  EXPECT_TRUE(contains(list.out, "std_msgs/msg/Header")) << list.out;
  EXPECT_TRUE(contains(list.out, "1 publisher, 0 subscribers")) << list.out;

  const Finished info = corn({"topic", "info", "/launcher/chatter", "--domain", "68", "--wait", "5"});
  EXPECT_EQ(info.code, 0) << info.err;
  EXPECT_TRUE(contains(info.out, "Type: std_msgs/msg/Header")) << info.out;
  EXPECT_TRUE(contains(info.out, "Publishers: 1")) << info.out;
  EXPECT_TRUE(contains(info.out, "  reliable/volatile\n")) << info.out;

  const Finished echo = corn({"topic", "echo", "/launcher/chatter", "--domain", "68", "--once"});
  EXPECT_EQ(echo.code, 0) << echo.err;
  EXPECT_TRUE(contains(echo.out, "stamp:\n  sec: ")) << echo.out;
  EXPECT_TRUE(contains(echo.out, "frame_id: tick\n---\n")) << echo.out;

  const Finished hz = corn({"topic", "hz", "/launcher/chatter", "--domain", "68", "--duration", "2.5"});
  EXPECT_EQ(hz.code, 0) << hz.err;
  EXPECT_TRUE(contains(hz.out, "average rate: ")) << hz.out << hz.err;

  const Finished missing = corn({"topic", "info", "/launcher/absent", "--domain", "68", "--wait", "0.5"});
  EXPECT_EQ(missing.code, 1);
  EXPECT_EQ(corn({"topic", "echo", "bad topic!", "--domain", "68"}).code, 2);

  ::kill(launch.pid(), SIGTERM);
  EXPECT_EQ(launch.exit_code(30s), 0) << launch.all();
}

// ---- Part 3: the CLI's printers and helpers ------------------------------------------------------------

using cornfusion::tools::YamlStyle;
using cornfusion::tools::to_yaml;

TEST(MessageYaml, HeaderPrintsNestedFields) {
  std_msgs::msg::Header h;
  h.stamp().sec(12);
  h.stamp().nanosec(345);
  h.frame_id("base_link");
  EXPECT_EQ(to_yaml(h, 0), "stamp:\n  sec: 12\n  nanosec: 345\nframe_id: base_link\n");
  EXPECT_EQ(to_yaml(h, 2), "  stamp:\n    sec: 12\n    nanosec: 345\n  frame_id: base_link\n");
}

TEST(MessageYaml, LongByteSequencesAreAbbreviatedUnlessFull) {
  sensor_msgs::msg::PointCloud2 pc;
  pc.data().assign(1000, 7);
  sensor_msgs::msg::PointField f;
  f.name("x");
  f.datatype(7);
  f.count(1);
  pc.fields().push_back(f);
  const std::string brief = to_yaml(pc, 0);
  EXPECT_TRUE(contains(brief, "data: [7, 7, ")) << brief;
  EXPECT_TRUE(contains(brief, ", '...']  # 1000 items; --full prints all\n")) << brief;
  EXPECT_EQ(occurrences(brief, "7, "), 32u) << brief;
  EXPECT_TRUE(contains(brief, "fields:\n- name: x\n  offset: 0\n  datatype: 7\n  count: 1\n")) << brief;
  EXPECT_TRUE(contains(brief, "is_dense: false\n")) << brief;

  YamlStyle full;
  full.max_items = 0;
  const std::string all = to_yaml(pc, 0, full);
  EXPECT_FALSE(contains(all, "'...'"));
  EXPECT_EQ(occurrences(all, "7, ") + occurrences(all, "7]"), 1000u);
}

TEST(MessageYaml, EmptySequencesAndScalars) {
  sensor_msgs::msg::PointCloud2 pc;
  const std::string y = to_yaml(pc, 0);
  EXPECT_TRUE(contains(y, "fields: []\n")) << y;
  EXPECT_TRUE(contains(y, "data: []\n")) << y;
  EXPECT_TRUE(contains(y, "frame_id: ''\n")) << y;
  using namespace cornfusion::tools;
  EXPECT_EQ(yaml_double(1.0), "1.0");
  EXPECT_EQ(yaml_double(0.1), "0.1");
  EXPECT_EQ(yaml_double(-2.5e-7), "-2.5e-07");
  EXPECT_EQ(yaml_float(0.1f), "0.1");
  EXPECT_EQ(yaml_double(std::nan("")), ".nan");
  EXPECT_EQ(yaml_double(-HUGE_VAL), "-.inf");
  EXPECT_EQ(yaml_string("map"), "map");
  EXPECT_EQ(yaml_string("true"), "'true'");
  EXPECT_EQ(yaml_string("1.5"), "'1.5'");
  EXPECT_EQ(yaml_string("a b: c"), "'a b: c'");
  EXPECT_EQ(yaml_string("it's"), "'it''s'");
  EXPECT_EQ(yaml_string("line\nbreak"), "\"line\\nbreak\"");
  EXPECT_EQ(yaml_bool(true), "true");
  EXPECT_EQ(yaml_int(-3), "-3");
}

TEST(MessageYaml, EveryMessageTypeHasAnEntry) {
  const auto& ops = cornfusion::tools::message_ops();
  std::size_t idl_files = 0;
  for (const auto& pkg : fs::directory_iterator(std::string(CORNFUSION_SOURCE_DIR) + "/idl")) {
    if (!fs::is_directory(pkg.path() / "msg")) continue;
    for (const auto& f : fs::directory_iterator(pkg.path() / "msg")) {
      if (f.path().extension() != ".idl") continue;
      ++idl_files;
      const std::string ros = pkg.path().filename().string() + "/msg/" + f.path().stem().string();
      EXPECT_EQ(ops.count(ros), 1u) << ros;
    }
  }
  EXPECT_EQ(ops.size(), idl_files);
  std_msgs::msg::Header h;
  h.frame_id("x");
  EXPECT_EQ(ops.at("std_msgs/msg/Header").to_yaml(&h, YamlStyle{}), to_yaml(h, 0));
}

TEST(Inspect, PeriodStats) {
  const auto s = cornfusion::tools::period_stats({0.1, 0.1, 0.2, 0.2});
  EXPECT_EQ(s.periods, 4u);
  EXPECT_NEAR(s.rate_hz, 1.0 / 0.15, 1e-9);
  EXPECT_DOUBLE_EQ(s.min_s, 0.1);
  EXPECT_DOUBLE_EQ(s.max_s, 0.2);
  EXPECT_NEAR(s.stddev_s, 0.05, 1e-12);
  EXPECT_EQ(cornfusion::tools::period_stats({}).rate_hz, 0.0);
}

TEST(Inspect, QosForEchoMatchesThePublishers) {
  using cornfusion::runtime::Qos;
  EndpointInfo reliable{"/t", "x/msg/T", true, false, "p1", "reliable/keep_last(10)/volatile"};
  EndpointInfo best{"/t", "x/msg/T", true, false, "p2", "best_effort/keep_last(5)/volatile"};
  EndpointInfo latched{"/t", "x/msg/T", true, false, "p3", "reliable/keep_last(1)/transient_local"};
  using cornfusion::tools::qos_for;
  EXPECT_EQ(qos_for({reliable}).reliability, Qos::Reliability::kReliable);
  EXPECT_EQ(qos_for({reliable, best}).reliability, Qos::Reliability::kBestEffort);
  EXPECT_EQ(qos_for({latched}).durability, Qos::Durability::kTransientLocal);
  EXPECT_EQ(qos_for({latched, reliable}).durability, Qos::Durability::kVolatile);
}

TEST(Inspect, GraphDotDrawsDanglingTopicsAndSkipsRemoteEndpoints) {
  std::vector<cornfusion::tools::GraphComponent> comps = {{"p", "/a", "A"}, {"q", "/b", "B"}};
  std::vector<EndpointInfo> eps = {
      {"/x", "m/msg/T", true, true, "/a", ""},    // /a -> /b on /x
      {"/x", "m/msg/T", false, true, "/b", ""},
      {"/out", "m/msg/T", true, true, "/b", ""},  // nobody subscribes
      {"/in", "m/msg/T", false, true, "/a", ""},  // nobody publishes
      {"/x", "m/msg/T", true, false, "guid", ""},  // remote: not drawn
  };
  const std::string dot = cornfusion::tools::graph_dot("g", comps, eps);
  EXPECT_TRUE(contains(dot, "\"/a\" -> \"/b\" [label=\"/x\"")) << dot;
  EXPECT_TRUE(contains(dot, "\"/b\" -> \"topic:/out\" [style=dashed]")) << dot;
  EXPECT_TRUE(contains(dot, "\"topic:/in\" -> \"/a\" [color=red]")) << dot;
  EXPECT_FALSE(contains(dot, "guid")) << dot;
  EXPECT_EQ(occurrences(dot, "subgraph"), 2u);
}

}  // namespace
