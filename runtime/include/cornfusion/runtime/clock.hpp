// Time of the graph: wall (system) time, or sim time driven by /clock.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace cornfusion::runtime {

/// Nanoseconds since the epoch of the clock in use.
using TimeNs = int64_t;

class Clock {
 public:
  enum class Source { kSystem, kSim };

  explicit Clock(Source source = Source::kSystem) : source_(source) {}
  Source source() const noexcept { return source_; }

  /// System: now from std::chrono::system_clock. Sim: the last /clock value (0 before the first).
  TimeNs now() const;

  /// Sim time only: advances the clock (ignored if `t` is older than now, counted in backwards()).
  void set_sim_time(TimeNs t);
  uint64_t backwards() const noexcept { return backwards_.load(); }

  /// Blocks until now() >= t, or `interrupted` becomes true, or `max_wall_ns` of wall time pass.
  /// Returns whether now() >= t.
  bool wait_until(TimeNs t, const std::atomic<bool>& interrupted, int64_t max_wall_ns) const;

  /// Wakes every wait_until (used at shutdown).
  void notify_all() const;

 private:
  Source source_;
  std::atomic<TimeNs> sim_now_{0};
  std::atomic<uint64_t> backwards_{0};
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
};

}  // namespace cornfusion::runtime
