#include "cornfusion/runtime/clock.hpp"

#include <algorithm>
#include <chrono>

namespace cornfusion::runtime {

TimeNs Clock::now() const {
  if (source_ == Source::kSim) return sim_now_.load();
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void Clock::set_sim_time(TimeNs t) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (t < sim_now_.load()) {
      ++backwards_;
      return;
    }
    sim_now_.store(t);
  }
  cv_.notify_all();
}

bool Clock::wait_until(TimeNs t, const std::atomic<bool>& interrupted, int64_t max_wall_ns) const {
  const auto wall_deadline = std::chrono::steady_clock::now() + std::chrono::nanoseconds(max_wall_ns);
  std::unique_lock<std::mutex> lock(mutex_);
  while (!interrupted.load() && now() < t) {
    const auto wall_now = std::chrono::steady_clock::now();
    if (wall_now >= wall_deadline) break;
    auto step = wall_deadline - wall_now;
    if (source_ == Source::kSystem) {
      step = std::min<std::chrono::steady_clock::duration>(step, std::chrono::nanoseconds(t - now()));
    }
    cv_.wait_for(lock, step);
  }
  return now() >= t;
}

void Clock::notify_all() const {
  { std::lock_guard<std::mutex> lock(mutex_); }
  cv_.notify_all();
}

}  // namespace cornfusion::runtime
