// A container: one process's share of the graph. Owns its components, the in-process topic graph,
// one DDS participant and the executor that runs every callback.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cornfusion/runtime/component.hpp"
#include "cornfusion/runtime/dds_options.hpp"

namespace cornfusion::runtime {

struct ContainerOptions {
  std::string process_name = "container";
  DdsOptions dds;
  /// 1 = single-threaded executor; more = multi-threaded (callbacks of one component stay exclusive).
  std::size_t threads = 1;
  /// Sim time from /clock instead of wall time.
  bool use_sim_time = false;
  /// Publish corn_msgs/StageDiagnostics of every component on /diagnostics/stages (0 = off).
  double diagnostics_period_s = 1.0;
};

/// Process-wide transport counters (for tests, benchmarks and `corn topic info`).
struct TransportCounters {
  uint64_t published = 0;            ///< publish() calls
  uint64_t local_deliveries = 0;     ///< messages handed to local subscriptions (no copy)
  uint64_t serialized = 0;           ///< messages written to DDS (serialised once each)
  uint64_t dds_received = 0;         ///< samples taken from DDS and delivered locally
  uint64_t own_samples_dropped = 0;  ///< DDS samples from this participant, dropped (already delivered)
  uint64_t queue_drops = 0;          ///< messages dropped by full subscription queues
  uint64_t qos_incompatible = 0;     ///< endpoint pairs that cannot talk because of QoS
  uint64_t callback_exceptions = 0;  ///< callbacks that threw
};

/// Wall time spent in one component's callbacks (subscriptions and timers), since it was created. The same
/// figures go into its StageDiagnostics (latency_last_ms, latency_mean_ms, latency_max_ms).
struct CallbackStats {
  uint64_t callbacks = 0;
  double last_ms = 0.0;
  double mean_ms = 0.0;   ///< 0 before the first callback
  double max_ms = 0.0;
  double total_ms = 0.0;
};

/// One endpoint seen in the graph (local or discovered).
struct EndpointInfo {
  std::string topic;       ///< ROS name, e.g. "/lidar/points"
  std::string type;        ///< ROS type, e.g. "sensor_msgs/msg/PointCloud2"
  bool is_publisher = false;
  bool local = false;      ///< in this process
  std::string owner;       ///< component name (local) or participant GUID (remote)
  std::string qos;         ///< Qos::to_string()
};

/// What the graph check found.
struct GraphReport {
  std::vector<std::string> unconnected_inputs;  ///< "topic (type) subscribed by /component"
  std::vector<std::string> type_conflicts;      ///< "topic: typeA vs typeB"
  std::vector<std::string> qos_conflicts;       ///< "topic: reason"
  bool ok() const { return unconnected_inputs.empty() && type_conflicts.empty() && qos_conflicts.empty(); }
  std::string to_text() const;
};

class Container {
 public:
  explicit Container(ContainerOptions options = {});
  ~Container();  ///< shuts down (dropping queued work) if still running
  Container(const Container&) = delete;
  Container& operator=(const Container&) = delete;

  /// Creates a component of a registered class. @throws std::invalid_argument for an unknown
  /// class (the message lists the available ones) or parameters that fail the schema; anything
  /// the component's constructor throws.
  Component& add(const std::string& class_name, ComponentOptions options);

  /// Creates a component of class C directly (tests, programs that link components).
  template <typename C>
  C& add(ComponentOptions options) {
    return static_cast<C&>(add_factory([](const ComponentContext& ctx) { return std::make_unique<C>(ctx); },
                                       std::move(options)));
  }

  /// Creates a component with a factory (for components that need constructor arguments
  /// beyond the context, e.g. in tests and benchmarks).
  Component& add_factory(const std::function<std::unique_ptr<Component>(const ComponentContext&)>& make,
                         ComponentOptions options);

  const std::vector<std::unique_ptr<Component>>& components() const noexcept;

  /// Starts the executor threads and timers, blocks until shutdown() / request_shutdown().
  void spin();
  /// Starts the executor threads and returns (tests); shutdown() stops them.
  void start();
  /// Stops the executor: with `drain`, queued callbacks run first; otherwise they are dropped and
  /// counted. Idempotent; safe from any thread (not from a signal handler: use request_shutdown).
  void shutdown(bool drain = false);
  /// Async-signal-safe request to shut down; spin() returns soon after.
  void request_shutdown() noexcept;
  /// Exit code requested by a component with ExceptionPolicy::kExitProcess (0 if none).
  int exit_code() const noexcept;

  /// Waits (wall time) until `pred()` holds, checking every millisecond; false on timeout.
  static bool wait_for(const std::function<bool()>& pred, std::chrono::milliseconds timeout);

  TransportCounters counters() const;
  /// Per component (fully qualified name): the wall time of its callbacks so far.
  std::map<std::string, CallbackStats> callback_stats() const;
  /// Local endpoints plus those discovered through DDS.
  std::vector<EndpointInfo> endpoints() const;
  /// Number of remote (other participant) DDS readers matched on a topic this process publishes.
  std::size_t remote_readers(const std::string& topic) const;
  /// Inputs nobody publishes, topics with two types, QoS that cannot match.
  GraphReport check_graph() const;
  const Clock& clock() const noexcept;
  const ContainerOptions& options() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cornfusion::runtime
