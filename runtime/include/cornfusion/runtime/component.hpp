// The component API: everything a stage author uses.
//
//   class Doubler : public cornfusion::runtime::Component {
//    public:
//     using Params = DoublerParams;                       // optional; see parameters.hpp
//     explicit Doubler(const ComponentContext& ctx) : Component(ctx), p_(params<DoublerParams>()) {
//       out_ = publisher<std_msgs::msg::Header>("out");
//       subscribe<std_msgs::msg::Header>("in", Qos::reliable(),
//                                        [this](std::shared_ptr<const std_msgs::msg::Header> m) { ... });
//     }
//   };
//   CORNFUSION_REGISTER_COMPONENT(my_ns::Doubler)
//
// Topic names: relative names ("out") resolve in the component's namespace ("/ns/out"), then
// remaps from the launch file apply. QoS given in code is the default; the launch file may
// override it per topic. Callbacks of one component never run concurrently (unless the launch
// file sets `concurrency: reentrant`), and never on DDS threads.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cornfusion/runtime/clock.hpp"
#include "cornfusion/runtime/logger.hpp"
#include "cornfusion/runtime/parameters.hpp"
#include "cornfusion/runtime/qos.hpp"
#include "cornfusion/runtime/type_info.hpp"

namespace cornfusion::runtime {

namespace detail {
class Graph;
class CallbackGroup;
struct PublisherEndpoint;
struct SubscriptionEndpoint;
struct TimerEntry;
struct ComponentState;
/// Type-erased publish: the graph delivers `msg` to local subscribers and, when remote readers
/// exist, to DDS. Implemented in the runtime library.
void publish(PublisherEndpoint& endpoint, std::shared_ptr<const void> msg);
/// Local subscriptions plus matched remote DDS readers of the endpoint's topic.
std::size_t subscription_count(const PublisherEndpoint& endpoint);
}  // namespace detail

/// What to do when a callback of the component throws.
enum class ExceptionPolicy {
  kContinue,       ///< log, count, go on (default)
  kStopComponent,  ///< log, count, drop every further callback of this component
  kExitProcess,    ///< log, count, shut the process down with a non-zero exit code
};

/// How a component is placed in the graph: from the launch file (or a test).
struct ComponentOptions {
  std::string name;                                  ///< e.g. "screening"
  std::string ns = "/";                              ///< namespace, e.g. "/" or "/robot1"
  ParamValues parameters;                            ///< validated against the class's schema
  std::map<std::string, std::string> remaps;         ///< fully qualified topic -> fully qualified topic
  std::map<std::string, Qos> qos_overrides;          ///< by resolved topic name
  ExceptionPolicy on_exception = ExceptionPolicy::kContinue;
  bool reentrant = false;                            ///< callbacks may run concurrently
};

/// Given to a component's constructor by the container. Opaque to stage authors.
class ComponentContext {
 public:
  ComponentContext(ComponentOptions options, detail::Graph& graph);
  const ComponentOptions& options() const noexcept { return options_; }
  detail::Graph& graph() const noexcept { return graph_; }

 private:
  ComponentOptions options_;
  detail::Graph& graph_;
};

/// Publishes messages of type T on one topic. Copyable handle; cheap.
template <typename T>
class Publisher {
 public:
  Publisher() = default;
  /// Hands `msg` to every local subscriber (the same object, no copy) and, when a remote reader
  /// is matched, serialises it once for DDS. @pre valid().
  void publish(std::shared_ptr<const T> msg) const { detail::publish(*endpoint_, std::move(msg)); }
  void publish(T&& msg) const { publish(std::make_shared<const T>(std::move(msg))); }
  bool valid() const noexcept { return endpoint_ != nullptr; }
  /// Subscribers that would receive a message now: local subscriptions + matched remote readers.
  std::size_t subscription_count() const { return detail::subscription_count(*endpoint_); }
  const std::string& topic() const noexcept { return *topic_; }

 private:
  friend class Component;
  Publisher(std::shared_ptr<detail::PublisherEndpoint> e, const std::string* topic)
      : endpoint_(std::move(e)), topic_(topic) {}
  std::shared_ptr<detail::PublisherEndpoint> endpoint_;
  const std::string* topic_ = nullptr;
};

/// Publishes messages of a type chosen at run time (recorder, player, bridges; see message_types.hpp).
/// Copyable handle; cheap.
class ErasedPublisher {
 public:
  ErasedPublisher() = default;
  /// As Publisher<T>::publish. @pre valid(); `msg` points to an object of type(), never null.
  void publish(std::shared_ptr<const void> msg) const { detail::publish(*endpoint_, std::move(msg)); }
  bool valid() const noexcept { return endpoint_ != nullptr; }
  std::size_t subscription_count() const { return detail::subscription_count(*endpoint_); }
  const std::string& topic() const noexcept { return *topic_; }
  /// @pre valid().
  const TypeInfo& type() const noexcept { return *type_; }

 private:
  friend class Component;
  ErasedPublisher(std::shared_ptr<detail::PublisherEndpoint> e, const std::string* topic, const TypeInfo* type)
      : endpoint_(std::move(e)), topic_(topic), type_(type) {}
  std::shared_ptr<detail::PublisherEndpoint> endpoint_;
  const std::string* topic_ = nullptr;
  const TypeInfo* type_ = nullptr;
};

struct EndpointInfo;  // container.hpp

/// Base class of every component.
class Component {
 public:
  explicit Component(const ComponentContext& context);
  virtual ~Component();
  Component(const Component&) = delete;
  Component& operator=(const Component&) = delete;

  /// Fully qualified name: namespace + name, e.g. "/screening".
  const std::string& name() const noexcept;
  const Logger& logger() const noexcept;
  /// The graph's clock (sim time when the process runs on /clock).
  const Clock& clock() const noexcept;
  TimeNs now() const { return clock().now(); }

  /// How the component was placed (name, namespace, parameters, remaps, QoS overrides).
  const ComponentOptions& options() const noexcept;

  /// Adds `n` to the diagnostic counter `counter` (published in StageDiagnostics).
  void count(const std::string& counter, uint64_t n = 1);
  /// The diagnostic counters so far (a copy).
  std::map<std::string, uint64_t> counters() const;

  /// Asks the process to shut down, as SIGTERM would, and to exit with `exit_code` (e.g. a source at the
  /// end of its data: 0). Returns at once; safe from any thread, including the component's own threads.
  void request_process_exit(int exit_code = 0);

 protected:
  /// A publisher on `topic` (resolved: namespace, remaps; QoS possibly overridden by launch).
  /// @throws std::invalid_argument for an invalid name or a topic already used with another type.
  template <typename T>
  Publisher<T> publisher(const std::string& topic, const Qos& qos = Qos::reliable()) {
    auto e = make_publisher(topic, type_info<T>(), qos);
    return Publisher<T>(e.first, e.second);
  }

  /// Calls `callback(std::shared_ptr<const T>)` on this component's executor for each message.
  /// A full queue (qos.depth, keep-last) drops the oldest message and counts it ("dropped").
  template <typename T, typename F>
  void subscribe(const std::string& topic, const Qos& qos, F&& callback) {
    make_subscription(topic, type_info<T>(), qos,
                      [cb = std::forward<F>(callback)](const std::shared_ptr<const void>& m) {
                        cb(std::static_pointer_cast<const T>(m));
                      });
  }

  /// publisher<T> and subscribe<T> for a type known at run time only (`type`, e.g. from
  /// message_types()): messages are type-erased pointers to objects of that type. Same rules and
  /// exceptions as the typed forms; safe to call from the component's own callbacks too.
  ErasedPublisher publisher_erased(const std::string& topic, const TypeInfo& type, const Qos& qos = Qos::reliable());
  void subscribe_erased(const std::string& topic, const TypeInfo& type, const Qos& qos,
                        std::function<void(const std::shared_ptr<const void>&)> callback);

  /// The endpoints of the graph this component is in: local ones and those discovered through DDS
  /// (as Container::endpoints(); include container.hpp to use the result).
  std::vector<EndpointInfo> graph_endpoints() const;

  /// Calls `callback` every `period_s` of the graph's clock (sim or wall), on this component's
  /// executor, in deadline order. @pre period_s > 0.
  void create_timer(double period_s, std::function<void()> callback);

  /// This component's parameters as the aggregate P (defaults + launch file values).
  template <typename P>
  P params() const {
    static const ParamBinder<P> binder;
    return binder.build(options().parameters);
  }

  /// Namespace and remaps applied. @throws std::invalid_argument for an invalid name.
  std::string resolve_topic(const std::string& topic) const;

 private:
  std::pair<std::shared_ptr<detail::PublisherEndpoint>, const std::string*> make_publisher(
      const std::string& topic, const TypeInfo& type, const Qos& qos);
  void make_subscription(const std::string& topic, const TypeInfo& type, const Qos& qos,
                         std::function<void(const std::shared_ptr<const void>&)> callback);

  std::shared_ptr<detail::ComponentState> state_;
};

}  // namespace cornfusion::runtime
