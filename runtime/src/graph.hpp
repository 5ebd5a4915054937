// The in-process topic graph: endpoints by topic, zero-copy local delivery, DDS when remote
// peers exist, timers, counters. One Graph per Container (process).
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cornfusion/runtime/component.hpp"
#include "cornfusion/runtime/container.hpp"
#include "dds.hpp"
#include "executor.hpp"

namespace cornfusion::runtime::detail {

struct TopicEntry;

/// Per-component runtime state (behind Component's pimpl).
struct ComponentState {
  Graph* graph = nullptr;
  ComponentOptions options;
  std::string fq_name;  ///< namespace + name
  Logger logger{""};
  std::shared_ptr<CallbackGroup> group;
  mutable std::mutex counters_mutex;
  std::map<std::string, uint64_t> counters;
  // callback latency (ms)
  uint64_t callbacks = 0;
  double latency_last_ms = 0.0;
  double latency_sum_ms = 0.0;
  double latency_max_ms = 0.0;
  std::atomic<bool> stopped{false};
  std::vector<std::shared_ptr<PublisherEndpoint>> publishers;
  std::vector<std::shared_ptr<SubscriptionEndpoint>> subscriptions;
  std::vector<std::shared_ptr<TimerEntry>> timers;

  void count(const std::string& name, uint64_t n = 1);
  /// Runs `fn` as a callback of this component: latency, exception policy, counters.
  void run_callback(const std::string& what, const std::function<void()>& fn);
};

struct PublisherEndpoint {
  Graph* graph = nullptr;
  TopicEntry* topic = nullptr;
  Qos qos;
  ComponentState* owner = nullptr;  ///< null for the runtime's own publishers
  std::mutex history_mutex;
  std::deque<std::shared_ptr<const void>> history;  ///< transient-local: last `qos.depth` messages
};

struct SubscriptionEndpoint : std::enable_shared_from_this<SubscriptionEndpoint> {
  TopicEntry* topic = nullptr;
  Qos qos;
  ComponentState* owner = nullptr;  ///< null for the runtime's own (direct) subscriptions
  bool direct = false;              ///< run in the delivering thread (runtime-internal only)
  std::function<void(const std::shared_ptr<const void>&)> callback;
  std::mutex mutex;
  std::deque<std::shared_ptr<const void>> pending;
  std::atomic<uint64_t> dropped{0};

  /// Queues `msg` (dropping the oldest beyond qos.depth under keep-last) and posts a work item.
  /// Returns whether a message was dropped.
  bool deliver(const std::shared_ptr<const void>& msg);
  void run_one();
};

struct TopicEntry {
  std::string name;      ///< ROS name "/lidar/points"
  std::string dds_name;  ///< "rt/lidar/points"
  const TypeInfo* type = nullptr;
  std::mutex mutex;      ///< guards the endpoint lists and the DDS entities' creation
  std::shared_ptr<const std::vector<std::shared_ptr<SubscriptionEndpoint>>> subs =
      std::make_shared<std::vector<std::shared_ptr<SubscriptionEndpoint>>>();
  std::vector<std::weak_ptr<PublisherEndpoint>> pubs;
  std::unique_ptr<DdsWriter> writer;
  /// One DDS reader per distinct (reliability, durability) of the local subscriptions, so a
  /// best-effort subscriber created first does not weaken a reliable one's delivery.
  std::map<int, std::unique_ptr<DdsReader>> readers;
  bool writer_latched = false;  ///< a transient-local publisher: always write to DDS

  std::shared_ptr<const std::vector<std::shared_ptr<SubscriptionEndpoint>>> subscribers() {
    std::lock_guard<std::mutex> lock(mutex);
    return subs;
  }
};

struct TimerEntry {
  ComponentState* owner = nullptr;
  int64_t period_ns = 0;
  int64_t next_ns = 0;
  std::function<void()> callback;
  std::atomic<bool> pending{false};  ///< a firing is queued and has not run yet
};

class Graph {
 public:
  explicit Graph(const ContainerOptions& options);
  ~Graph();

  const ContainerOptions& options() const noexcept { return options_; }
  Executor& executor() noexcept { return executor_; }
  const Clock& clock() const noexcept { return clock_; }
  Clock& clock() noexcept { return clock_; }
  const Logger& logger() const noexcept { return logger_; }
  DdsParticipant* dds() noexcept { return dds_.get(); }

  std::shared_ptr<PublisherEndpoint> add_publisher(const std::string& topic, const TypeInfo& type, const Qos& qos,
                                                   ComponentState* owner);
  std::shared_ptr<SubscriptionEndpoint> add_subscription(
      const std::string& topic, const TypeInfo& type, const Qos& qos, ComponentState* owner,
      std::function<void(const std::shared_ptr<const void>&)> callback, bool direct = false);
  void remove(ComponentState& component);
  /// Registers a component's state (its callback statistics are read through component_states()).
  void add_component(const std::shared_ptr<ComponentState>& component);
  /// The states of the components still alive, in creation order.
  std::vector<std::shared_ptr<ComponentState>> component_states() const;
  void publish(PublisherEndpoint& endpoint, std::shared_ptr<const void> msg);

  void add_timer(std::shared_ptr<TimerEntry> timer);
  void start_timers();
  void stop_timers();

  TransportCounters counters() const;
  void count_exception() { ++exceptions_; }
  std::vector<EndpointInfo> endpoints() const;
  std::size_t remote_readers(const std::string& topic) const;
  GraphReport check() const;

  /// Set by the container: what to do when a component asks the process to exit.
  std::function<void(int)> on_exit_request;

 private:
  TopicEntry& topic_entry(const std::string& name, const TypeInfo& type);
  /// Hands `msg` to the local subscriptions; `offered` (local publisher) skips incompatible ones,
  /// `reader_key` (a DDS reader's qos_key) restricts delivery to the subscriptions it serves.
  void deliver_local(TopicEntry& topic, const std::shared_ptr<const void>& msg, const Qos* offered,
                     int reader_key = -1);
  void timer_loop();

  ContainerOptions options_;
  Logger logger_;
  Clock clock_;
  Executor executor_;
  std::unique_ptr<DdsParticipant> dds_;
  mutable std::mutex topics_mutex_;
  std::map<std::string, std::unique_ptr<TopicEntry>> topics_;
  mutable std::mutex components_mutex_;
  std::vector<std::weak_ptr<ComponentState>> components_;

  std::mutex timers_mutex_;
  std::vector<std::shared_ptr<TimerEntry>> timers_;
  std::thread timer_thread_;
  std::atomic<bool> timers_stop_{false};

  std::atomic<uint64_t> published_{0};
  std::atomic<uint64_t> local_deliveries_{0};
  std::atomic<uint64_t> serialized_{0};
  std::atomic<uint64_t> dds_received_{0};
  std::atomic<uint64_t> queue_drops_{0};
  std::atomic<uint64_t> qos_incompatible_{0};
  std::atomic<uint64_t> exceptions_{0};
  std::shared_ptr<SubscriptionEndpoint> clock_subscription_;
};

}  // namespace cornfusion::runtime::detail
