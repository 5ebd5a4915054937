#include "executor.hpp"

#include <exception>

namespace cornfusion::runtime::detail {

CallbackGroup::CallbackGroup(Executor& executor, std::string name, bool reentrant)
    : executor_(executor), name_(std::move(name)), reentrant_(reentrant) {}

bool CallbackGroup::post(Work work) { return executor_.post(*this, std::move(work)); }

void CallbackGroup::disable() {
  disabled_.store(true);
  std::lock_guard<std::mutex> lock(executor_.mutex_);
  executor_.dropped_ += queue_.size();
  queue_.clear();
}

Executor::Executor(std::size_t threads) : threads_(threads == 0 ? 1 : threads) {}

Executor::~Executor() { stop(false); }

std::shared_ptr<CallbackGroup> Executor::create_group(const std::string& name, bool reentrant) {
  auto g = std::make_shared<CallbackGroup>(*this, name, reentrant);
  std::lock_guard<std::mutex> lock(mutex_);
  groups_.push_back(g);
  return g;
}

bool Executor::post(CallbackGroup& group, CallbackGroup::Work work) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopping_.load() || group.disabled()) {
    ++dropped_;
    return false;
  }
  group.queue_.push_back(std::move(work));
  if (!group.in_ready_queue_ && (group.reentrant_ || group.running_ == 0)) {
    group.in_ready_queue_ = true;
    ready_.push_back(&group);
    cv_.notify_one();
  }
  return true;
}

void Executor::worker_loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    cv_.wait(lock, [&] { return !ready_.empty() || (stopping_.load() && (!draining_ || busy_ == 0)); });
    if (ready_.empty()) {
      if (stopping_.load() && (!draining_ || busy_ == 0)) break;
      continue;
    }
    CallbackGroup* g = ready_.front();
    ready_.pop_front();
    g->in_ready_queue_ = false;
    if (g->queue_.empty()) continue;
    CallbackGroup::Work work = std::move(g->queue_.front());
    g->queue_.pop_front();
    ++g->running_;
    ++busy_;
    if (g->reentrant_ && !g->queue_.empty()) {
      g->in_ready_queue_ = true;
      ready_.push_back(g);
      cv_.notify_one();
    }
    lock.unlock();
    std::string error;
    try {
      work();
    } catch (const std::exception& e) {
      error = e.what();
      if (error.empty()) error = "std::exception";
    } catch (...) {
      error = "unknown exception";
    }
    ++executed_;
    if (!error.empty()) {
      ++exceptions_;
      if (g->on_error_) g->on_error_(error);
    }
    lock.lock();
    --g->running_;
    --busy_;
    if (!g->queue_.empty() && !g->in_ready_queue_ && (g->reentrant_ || g->running_ == 0)) {
      g->in_ready_queue_ = true;
      ready_.push_back(g);
    }
    if (stopping_.load()) cv_.notify_all();
    else if (!ready_.empty()) cv_.notify_one();
  }
}

void Executor::run() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_.load()) return;
    for (std::size_t i = 1; i < threads_; ++i) workers_.emplace_back([this] { worker_loop(); });
  }
  worker_loop();
  std::vector<std::thread> workers;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    workers.swap(workers_);
  }
  for (auto& t : workers) t.join();
}

void Executor::start() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopping_.load()) return;
  for (std::size_t i = 0; i < threads_; ++i) workers_.emplace_back([this] { worker_loop(); });
}

void Executor::drop_all_locked() {
  for (auto& weak : groups_) {
    if (auto g = weak.lock()) {
      dropped_ += g->queue_.size();
      g->queue_.clear();
    }
  }
  ready_.clear();
}

void Executor::stop(bool drain) {
  std::vector<std::thread> workers;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!stopping_.load()) {
      draining_ = drain;
      stopping_.store(true);
      if (!drain) drop_all_locked();
    }
    cv_.notify_all();
    workers.swap(workers_);
  }
  for (auto& t : workers) {
    if (t.get_id() == std::this_thread::get_id()) {
      t.detach();  // stop() called from a callback: that worker exits by itself
    } else {
      t.join();
    }
  }
}

}  // namespace cornfusion::runtime::detail
