// The executor: runs every callback of a process on its own threads, never on DDS threads.
//
// Work arrives in callback groups (one per component). A group is in the ready queue at most
// once; a worker takes a group, runs one work item, and puts the group back if more is queued.
// So an exclusive group's items run one at a time in arrival order, while different groups run
// in parallel on a multi-threaded executor. A reentrant group is re-queued before its item runs,
// so its items may run concurrently.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace cornfusion::runtime::detail {

class Executor;

/// A FIFO of work that belongs to one component.
class CallbackGroup {
 public:
  using Work = std::function<void()>;
  /// Called when a work item throws: (what). Runs on the worker thread.
  using ErrorHandler = std::function<void(const std::string&)>;

  CallbackGroup(Executor& executor, std::string name, bool reentrant);
  const std::string& name() const noexcept { return name_; }
  bool reentrant() const noexcept { return reentrant_; }

  /// Queues work; false (and counted in the executor's dropped()) once the executor stopped or
  /// the group is disabled.
  bool post(Work work);
  /// No further work runs (stop-component policy); queued work is dropped.
  void disable();
  bool disabled() const noexcept { return disabled_.load(); }
  void set_error_handler(ErrorHandler handler) { on_error_ = std::move(handler); }

 private:
  friend class Executor;
  Executor& executor_;
  std::string name_;
  bool reentrant_;
  std::atomic<bool> disabled_{false};
  ErrorHandler on_error_;
  // Guarded by executor_.mutex_:
  std::deque<Work> queue_;
  bool in_ready_queue_ = false;
  int running_ = 0;
};

class Executor {
 public:
  explicit Executor(std::size_t threads);
  ~Executor();  ///< stop(false) + join

  std::shared_ptr<CallbackGroup> create_group(const std::string& name, bool reentrant);

  /// Runs work on the calling thread plus threads-1 workers until stop().
  void run();
  /// Starts `threads` workers and returns.
  void start();
  /// No new work is accepted. With `drain`, queued work still runs; otherwise it is dropped and
  /// counted. Wakes run(); joins the workers started by start(). Idempotent.
  void stop(bool drain);
  bool stopped() const noexcept { return stopping_.load(); }

  uint64_t executed() const noexcept { return executed_.load(); }
  uint64_t dropped() const noexcept { return dropped_.load(); }
  uint64_t exceptions() const noexcept { return exceptions_.load(); }
  std::size_t threads() const noexcept { return threads_; }

 private:
  friend class CallbackGroup;
  bool post(CallbackGroup& group, CallbackGroup::Work work);
  void worker_loop();
  void drop_all_locked();

  const std::size_t threads_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<CallbackGroup*> ready_;
  std::vector<std::weak_ptr<CallbackGroup>> groups_;
  std::vector<std::thread> workers_;
  std::atomic<bool> stopping_{false};
  bool draining_ = false;
  int busy_ = 0;
  std::atomic<uint64_t> executed_{0};
  std::atomic<uint64_t> dropped_{0};
  std::atomic<uint64_t> exceptions_{0};
};

}  // namespace cornfusion::runtime::detail
