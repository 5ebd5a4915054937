// The launcher: starts child processes (the containers of a launch file), prefixes their output
// lines with "[name] ", supervises their exit codes, respawns them with back-off if asked, and
// stops them all cleanly. Internal to the runtime; `corn launch` is its user.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace cornfusion::runtime {

/// One supervised child process.
struct ChildSpec {
  std::string name;               ///< shown as the "[name] " prefix of its output lines
  std::vector<std::string> argv;  ///< argv[0] is the executable's path (no PATH search)
  /// Start it again when it fails (exits non-zero or dies from a signal). A child that exits 0 on
  /// its own has finished and is not respawned.
  bool respawn = false;
  double respawn_delay_s = 1.0;   ///< first back-off; doubles per quick failure, at most 30 s
  int max_respawns = 10;          ///< respawns in all; the next failure is final
  /// When it exits 0 on its own, the run is over: the others are stopped, and the result is a success
  /// if they stop cleanly (e.g. a simulator at the end of its scenario).
  bool required = false;
};

struct LauncherOptions {
  /// After SIGTERM, how long children get to exit before they are SIGKILLed (and count as failed).
  double stop_timeout_s = 10.0;
  /// > 0: a bounded run; everything is stopped after this long (wall time) and that is a success.
  double duration_s = 0.0;
  /// A child that ran at least this long before failing starts its back-off from respawn_delay_s.
  double stable_run_s = 10.0;
  /// Upper bound of the respawn back-off (or respawn_delay_s if that is larger).
  double max_respawn_delay_s = 30.0;
  /// Where the children's prefixed stdout and stderr lines go, and the launcher's own
  /// "[launch] ..." notes (on err_fd). Borrowed, never closed.
  int out_fd = 1;
  int err_fd = 2;
};

/// Runs and supervises children; see run().
///
/// Children get PR_SET_PDEATHSIG(SIGTERM), so they are stopped even if the launcher is SIGKILLed.
/// The kernel sends that signal when the *thread* that forked them ends: call run() on a thread
/// that lives until run() returns (the main thread, normally).
class Launcher {
 public:
  explicit Launcher(LauncherOptions options = {});
  /// SIGKILLs and reaps any child still running (only if run() was left by an exception).
  ~Launcher();
  Launcher(const Launcher&) = delete;
  Launcher& operator=(const Launcher&) = delete;

  /// Adds a child to start when run() begins. @pre run() has not started; !child.argv.empty().
  void add(ChildSpec child);

  /// Starts every child and supervises them until all have ended. Ends when
  /// - every child has exited on its own (0 if all exited 0, else 1);
  /// - a `required` child exits 0: the others are stopped as by request_stop();
  /// - a child fails for good (non-zero exit or signal without respawn, or respawns used up):
  ///   the others are stopped, 1;
  /// - request_stop() or the duration: all are stopped (SIGTERM, then SIGKILL after
  ///   stop_timeout_s); 0 if each exited 0 or from that SIGTERM, else 1.
  /// A failure that was respawned does not make the result non-zero by itself.
  int run();

  /// Asks run() to stop every child. Async-signal-safe (call it from SIGINT/SIGTERM handlers);
  /// a second request while stopping SIGKILLs the children at once.
  void request_stop() noexcept;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace cornfusion::runtime
