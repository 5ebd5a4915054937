#include "launcher.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <stdexcept>

namespace cornfusion::runtime {

namespace {

using SteadyClock = std::chrono::steady_clock;
using TimePoint = SteadyClock::time_point;

double seconds_between(TimePoint a, TimePoint b) { return std::chrono::duration<double>(b - a).count(); }

TimePoint after(TimePoint t, double seconds) {
  return t + std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(seconds));
}

/// Writes all of `data` to `fd` (retrying short writes and EINTR); gives up silently on errors
/// (a closed terminal must not stop the supervision).
void write_all(int fd, const std::string& data) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += static_cast<std::size_t>(n);
  }
}

std::string format_seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g s", s);
  return buf;
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = sigabbrev_np(sig);
    return std::string("was killed by signal ") + (name ? std::string("SIG") + name : std::to_string(sig)) +
           (WCOREDUMP(status) ? " (core dumped)" : "");
  }
  return "ended with status " + std::to_string(status);
}

/// One output stream of a child: the read end of its pipe and the partial line read so far.
struct Stream {
  int fd = -1;
  int dest = -1;
  std::string partial;
};

struct Child {
  ChildSpec spec;
  pid_t pid = -1;
  Stream out;
  Stream err;
  TimePoint started{};
  int respawns = 0;
  double next_delay_s = 0.0;
  std::optional<TimePoint> restart_at;  ///< a respawn is scheduled
  bool finished = false;                ///< ended for good
  bool term_sent = false;               ///< we sent SIGTERM to the current pid
  bool kill_sent = false;               ///< we sent SIGKILL to the current pid
};

constexpr std::size_t kMaxLine = 64 * 1024;  // a longer line without '\n' is split

}  // namespace

struct Launcher::Impl {
  LauncherOptions options;
  std::vector<Child> children;
  int wake[2] = {-1, -1};  ///< self-pipe: request_stop() writes a byte, run()'s poll wakes
  std::atomic<int> stop_requests{0};
  bool started = false;
  bool failed = false;
  bool stopping = false;
  std::optional<TimePoint> stop_deadline;
  int stop_requests_seen = 0;

  void note(const std::string& text) const { write_all(options.err_fd, "[launch] " + text + "\n"); }

  void emit(Child& c, Stream& s, bool flush) {
    std::string chunk;
    std::size_t start = 0;
    while (true) {
      const std::size_t nl = s.partial.find('\n', start);
      if (nl == std::string::npos) break;
      chunk += "[" + c.spec.name + "] ";
      chunk.append(s.partial, start, nl + 1 - start);
      start = nl + 1;
    }
    s.partial.erase(0, start);
    if ((flush && !s.partial.empty()) || s.partial.size() >= kMaxLine) {
      chunk += "[" + c.spec.name + "] " + s.partial + "\n";
      s.partial.clear();
    }
    if (!chunk.empty()) write_all(s.dest, chunk);
  }

  /// Reads what is available on `s`; closes it (flushing the partial line) at EOF or error.
  void drain(Child& c, Stream& s) {
    char buf[16384];
    while (s.fd >= 0) {
      const ssize_t n = ::read(s.fd, buf, sizeof(buf));
      if (n > 0) {
        s.partial.append(buf, static_cast<std::size_t>(n));
        emit(c, s, false);
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
      ::close(s.fd);  // EOF or a real error
      s.fd = -1;
      emit(c, s, true);
    }
  }

  /// Forks and execs `c`. False (and noted) if that was impossible.
  bool spawn(Child& c) {
    int out_pipe[2];
    int err_pipe[2];
    if (::pipe2(out_pipe, O_CLOEXEC) != 0) {
      note("cannot start '" + c.spec.name + "': pipe: " + std::strerror(errno));
      return false;
    }
    if (::pipe2(err_pipe, O_CLOEXEC) != 0) {
      note("cannot start '" + c.spec.name + "': pipe: " + std::strerror(errno));
      ::close(out_pipe[0]);
      ::close(out_pipe[1]);
      return false;
    }
    // Everything the child needs is prepared before fork(): after it only async-signal-safe calls.
    std::vector<char*> argv;
    for (auto& a : c.spec.argv) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t parent = ::getpid();
    const std::string exec_failed = "[launch] cannot execute " + c.spec.argv[0] + ": ";

    const pid_t pid = ::fork();
    if (pid < 0) {
      note("cannot start '" + c.spec.name + "': fork: " + std::strerror(errno));
      for (int fd : {out_pipe[0], out_pipe[1], err_pipe[0], err_pipe[1]}) ::close(fd);
      return false;
    }
    if (pid == 0) {
      // The child. Stopped by the kernel when the launcher (the forking thread) dies; if that
      // already happened between fork() and here, getppid() is no longer the launcher.
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(128 + SIGTERM);
      ::dup2(out_pipe[1], STDOUT_FILENO);
      ::dup2(err_pipe[1], STDERR_FILENO);
      const int null_fd = ::open("/dev/null", O_RDONLY);
      if (null_fd >= 0) {
        ::dup2(null_fd, STDIN_FILENO);
        if (null_fd > STDERR_FILENO) ::close(null_fd);
      }
#ifdef SYS_close_range
      ::syscall(SYS_close_range, 3u, ~0u, 0u);  // fds the launcher's libraries left inheritable
#endif
      // Ignored signals stay ignored across exec, a blocked mask stays blocked: reset both.
      struct sigaction dfl;
      std::memset(&dfl, 0, sizeof(dfl));
      dfl.sa_handler = SIG_DFL;
      for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE, SIGCHLD}) ::sigaction(sig, &dfl, nullptr);
      sigset_t none;
      sigemptyset(&none);
      ::sigprocmask(SIG_SETMASK, &none, nullptr);
      ::execv(argv[0], argv.data());
      const char* why = std::strerror(errno);
      ssize_t ignored = ::write(STDERR_FILENO, exec_failed.data(), exec_failed.size());
      ignored = ::write(STDERR_FILENO, why, std::strlen(why));
      ignored = ::write(STDERR_FILENO, "\n", 1);
      static_cast<void>(ignored);
      ::_exit(127);
    }
    ::close(out_pipe[1]);
    ::close(err_pipe[1]);
    ::fcntl(out_pipe[0], F_SETFL, O_NONBLOCK);
    ::fcntl(err_pipe[0], F_SETFL, O_NONBLOCK);
    c.pid = pid;
    c.out = Stream{out_pipe[0], options.out_fd, {}};
    c.err = Stream{err_pipe[0], options.err_fd, {}};
    c.started = SteadyClock::now();
    c.term_sent = false;
    c.kill_sent = false;
    note("started '" + c.spec.name + "' (pid " + std::to_string(pid) + ")");
    return true;
  }

  void begin_stop(const std::string& why) {
    if (stopping) return;
    stopping = true;
    note("stopping: " + why);
    stop_deadline = after(SteadyClock::now(), options.stop_timeout_s);
    for (Child& c : children) {
      c.restart_at.reset();
      if (c.pid > 0 && !c.term_sent) {
        ::kill(c.pid, SIGTERM);
        c.term_sent = true;
      }
      if (c.pid <= 0) c.finished = true;
    }
  }

  void kill_all(const std::string& why) {
    for (Child& c : children) {
      if (c.pid > 0 && !c.kill_sent) {
        note("'" + c.spec.name + "' (pid " + std::to_string(c.pid) + ") " + why + ": SIGKILL");
        ::kill(c.pid, SIGKILL);
        c.kill_sent = true;
      }
    }
  }

  /// The child's process has ended with `status`: decide between done, respawn and failure.
  void on_exit(Child& c, int status) {
    for (Stream* s : {&c.out, &c.err}) {
      drain(c, *s);
      if (s->fd >= 0) {  // still open: a grandchild holds the pipe; the rest of its output is lost
        ::close(s->fd);
        s->fd = -1;
        emit(c, *s, true);
      }
    }
    const double ran_s = seconds_between(c.started, SteadyClock::now());
    const std::string who = "'" + c.spec.name + "' (pid " + std::to_string(c.pid) + ") ";
    const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    const bool our_term = c.term_sent && !c.kill_sent && WIFSIGNALED(status) &&
                          (WTERMSIG(status) == SIGTERM || WTERMSIG(status) == SIGINT);
    const bool killed_by_us = c.kill_sent;
    c.pid = -1;
    if (stopping) {
      c.finished = true;
      if (clean || our_term) {
        note(who + describe_status(status));
      } else {
        failed = true;
        note(who + describe_status(status) + (killed_by_us ? " (it did not stop in time)" : "") + ": failed");
      }
      return;
    }
    if (clean) {
      c.finished = true;
      note(who + "exited with code 0 (finished)");
      if (c.spec.required) begin_stop("'" + c.spec.name + "' is required and has finished");
      return;
    }
    if (c.spec.respawn && c.respawns < c.spec.max_respawns) {
      if (ran_s >= options.stable_run_s) c.next_delay_s = c.spec.respawn_delay_s;
      const double delay = c.next_delay_s;
      const double cap = std::max(options.max_respawn_delay_s, c.spec.respawn_delay_s);
      c.next_delay_s = std::min(c.next_delay_s * 2.0, cap);
      ++c.respawns;
      c.restart_at = after(SteadyClock::now(), delay);
      note(who + describe_status(status) + " after " + format_seconds(ran_s) + "; respawning in " +
           format_seconds(delay) + " (respawn " + std::to_string(c.respawns) + " of " +
           std::to_string(c.spec.max_respawns) + ")");
      return;
    }
    c.finished = true;
    failed = true;
    note(who + describe_status(status) +
         (c.spec.respawn ? " and has used its " + std::to_string(c.spec.max_respawns) + " respawns" : std::string()) +
         ": failed");
    begin_stop("'" + c.spec.name + "' failed");
  }

  void reap() {
    for (Child& c : children) {
      if (c.pid <= 0) continue;
      int status = 0;
      const pid_t r = ::waitpid(c.pid, &status, WNOHANG);
      if (r == c.pid) on_exit(c, status);
      if (r < 0 && errno == ECHILD) on_exit(c, 0);  // reaped by someone else: nothing to learn
    }
  }

  bool all_finished() const {
    return std::all_of(children.begin(), children.end(), [](const Child& c) { return c.finished; });
  }

  int run() {
    if (started) throw std::logic_error("Launcher::run() called twice");
    started = true;
    const TimePoint begin = SteadyClock::now();
    const bool bounded = options.duration_s > 0.0;
    const TimePoint end = bounded ? after(begin, options.duration_s) : TimePoint::max();
    if (stop_requests.load() > 0) {  // asked to stop before anything started: start nothing
      note("stop requested before start");
      return 0;
    }
    for (Child& c : children) {
      c.next_delay_s = c.spec.respawn_delay_s;
      if (stopping) {
        c.finished = true;
        continue;
      }
      if (!spawn(c)) {
        c.finished = true;
        failed = true;
        begin_stop("'" + c.spec.name + "' could not be started");
      }
    }
    while (!all_finished()) {
      const TimePoint now = SteadyClock::now();
      // Stop requests (signal handlers) and the duration.
      const int requests = stop_requests.load();
      if (requests > stop_requests_seen) {
        stop_requests_seen = requests;
        if (!stopping) {
          begin_stop("stop requested");
        } else {
          kill_all("second stop request");
        }
      }
      if (bounded && now >= end && !stopping) begin_stop("the run's duration (" + format_seconds(options.duration_s) + ") is over");
      if (stopping && stop_deadline && now >= *stop_deadline) {
        kill_all("still running " + format_seconds(options.stop_timeout_s) + " after SIGTERM");
      }
      // Respawns that are due.
      for (Child& c : children) {
        if (!c.restart_at || now < *c.restart_at) continue;
        c.restart_at.reset();
        if (!spawn(c)) {
          c.finished = true;
          failed = true;
          begin_stop("'" + c.spec.name + "' could not be restarted");
        }
      }
      // Wait for output, a wake-up, or the next tick (exits are noticed by waitpid each tick).
      std::vector<pollfd> fds;
      fds.push_back({wake[0], POLLIN, 0});
      std::vector<std::pair<Child*, Stream*>> owners;
      for (Child& c : children) {
        for (Stream* s : {&c.out, &c.err}) {
          if (s->fd < 0) continue;
          fds.push_back({s->fd, POLLIN, 0});
          owners.emplace_back(&c, s);
        }
      }
      const int rc = ::poll(fds.data(), static_cast<nfds_t>(fds.size()), 20);
      if (rc > 0) {
        if (fds[0].revents != 0) {
          char buf[64];
          while (::read(wake[0], buf, sizeof(buf)) > 0) {
          }
        }
        for (std::size_t i = 1; i < fds.size(); ++i) {
          if (fds[i].revents != 0) drain(*owners[i - 1].first, *owners[i - 1].second);
        }
      }
      reap();
    }
    for (Child& c : children) {
      drain(c, c.out);
      drain(c, c.err);
    }
    return failed ? 1 : 0;
  }
};

Launcher::Launcher(LauncherOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  if (::pipe2(impl_->wake, O_CLOEXEC | O_NONBLOCK) != 0) {
    throw std::runtime_error(std::string("Launcher: pipe: ") + std::strerror(errno));
  }
}

Launcher::~Launcher() {
  for (Child& c : impl_->children) {
    if (c.pid > 0) {
      ::kill(c.pid, SIGKILL);
      int status = 0;
      while (::waitpid(c.pid, &status, 0) < 0 && errno == EINTR) {
      }
    }
    for (int fd : {c.out.fd, c.err.fd}) {
      if (fd >= 0) ::close(fd);
    }
  }
  ::close(impl_->wake[0]);
  ::close(impl_->wake[1]);
}

void Launcher::add(ChildSpec child) {
  if (impl_->started) throw std::logic_error("Launcher::add() after run()");
  if (child.argv.empty()) throw std::invalid_argument("Launcher::add(): '" + child.name + "' has no command");
  Child c;
  c.spec = std::move(child);
  impl_->children.push_back(std::move(c));
}

int Launcher::run() { return impl_->run(); }

void Launcher::request_stop() noexcept {
  impl_->stop_requests.fetch_add(1);
  const char byte = 's';
  const ssize_t n = ::write(impl_->wake[1], &byte, 1);  // full pipe: a wake-up is pending anyway
  static_cast<void>(n);
}

}  // namespace cornfusion::runtime
