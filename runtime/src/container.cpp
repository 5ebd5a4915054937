#include "cornfusion/runtime/container.hpp"

#include <atomic>
#include <chrono>
#include <csignal>
#include <stdexcept>
#include <thread>

#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "corn_msgs/msg/StageDiagnostics.h"
#include "graph.hpp"

namespace cornfusion::runtime {

std::string GraphReport::to_text() const {
  std::string out;
  for (const auto& s : unconnected_inputs) out += "  input nobody publishes: " + s + "\n";
  for (const auto& s : type_conflicts) out += "  topic with two types: " + s + "\n";
  for (const auto& s : qos_conflicts) out += "  QoS: " + s + "\n";
  return out;
}

namespace {

std::map<std::string, CallbackStats> callback_stats_of(const detail::Graph& graph) {
  std::map<std::string, CallbackStats> out;
  for (const auto& state : graph.component_states()) {
    std::lock_guard<std::mutex> lock(state->counters_mutex);
    CallbackStats& c = out[state->fq_name];
    c.callbacks = state->callbacks;
    c.last_ms = state->latency_last_ms;
    c.max_ms = state->latency_max_ms;
    c.total_ms = state->latency_sum_ms;
    c.mean_ms = state->callbacks > 0 ? state->latency_sum_ms / static_cast<double>(state->callbacks) : 0.0;
  }
  return out;
}

}  // namespace

struct Container::Impl {
  ContainerOptions options;
  std::unique_ptr<detail::Graph> graph;
  std::vector<std::unique_ptr<Component>> components;
  std::atomic<bool> shutdown_requested{false};
  std::atomic<int> exit_code{0};
  std::atomic<bool> running{false};
  bool started_threads = false;
  std::thread watcher;  // turns request_shutdown() into shutdown()
  std::shared_ptr<detail::PublisherEndpoint> diagnostics;
  std::thread diagnostics_thread;
  std::atomic<bool> diagnostics_stop{false};

  void publish_diagnostics();
};

Container::Container(ContainerOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  impl_->graph = std::make_unique<detail::Graph>(impl_->options);
  impl_->graph->on_exit_request = [this](int code) {
    int none = 0;  // the first non-zero code wins: a clean exit request never hides a failure
    impl_->exit_code.compare_exchange_strong(none, code);
    request_shutdown();
  };
}

Container::~Container() {
  shutdown(false);
  impl_->components.clear();  // components before the graph they live in
  impl_->diagnostics.reset();
  impl_->graph.reset();
}

Component& Container::add(const std::string& class_name, ComponentOptions options) {
  const ComponentClass* c = ComponentRegistry::instance().find(class_name);
  if (!c) {
    std::string list;
    for (const auto* k : ComponentRegistry::instance().all()) list += "\n  " + k->name;
    throw std::invalid_argument("unknown component class '" + class_name + "'; available:" +
                                (list.empty() ? std::string(" (none loaded)") : list));
  }
  for (const auto& [name, value] : options.parameters) {
    const ParamDescriptor* d = c->parameters.find(name);
    if (!d) {
      throw std::invalid_argument("component class '" + c->name + "' has no parameter '" + name + "'; declared:\n" +
                                  c->parameters.to_text());
    }
    if (const std::string why = d->check(value); !why.empty()) {
      throw std::invalid_argument("parameter '" + name + "' of '" + c->name + "': " + why);
    }
  }
  return add_factory(c->create, std::move(options));
}

Component& Container::add_factory(const std::function<std::unique_ptr<Component>(const ComponentContext&)>& make,
                                  ComponentOptions options) {
  for (const auto& existing : impl_->components) {
    const std::string ns = options.ns.empty() ? "/" : options.ns;
    if (existing->options().name == options.name && (existing->options().ns.empty() ? "/" : existing->options().ns) == ns) {
      throw std::invalid_argument("a component named '" + options.name + "' already exists in namespace " + ns);
    }
  }
  const ComponentContext ctx(std::move(options), *impl_->graph);
  impl_->components.push_back(make(ctx));
  return *impl_->components.back();
}

const std::vector<std::unique_ptr<Component>>& Container::components() const noexcept { return impl_->components; }

void Container::Impl::publish_diagnostics() {
  const auto stats = callback_stats_of(*graph);
  for (const auto& c : components) {
    auto msg = std::make_shared<corn_msgs::msg::StageDiagnostics>();
    msg->header().stamp(common::from_nanoseconds(std::max<TimeNs>(graph->clock().now(), 0)));
    msg->stage(c->name());
    const auto counters = c->counters();
    for (const auto& [name, value] : counters) {
      corn_msgs::msg::DiagnosticCounter k;
      k.name(name);
      k.value(value);
      msg->counters().push_back(k);
      if (name == "dropped") msg->dropped(value);
      if (name == "callback_exceptions") msg->errors(value);
      if (name == "frames_in") msg->frames_in(value);
      if (name == "frames_out") msg->frames_out(value);
    }
    if (const auto it = stats.find(c->name()); it != stats.end()) {
      msg->latency_last_ms(it->second.last_ms);
      msg->latency_mean_ms(it->second.mean_ms);
      msg->latency_max_ms(it->second.max_ms);
    }
    msg->level(msg->errors() > 0 ? corn_msgs::msg::StageDiagnostics_Constants::WARN
                                 : corn_msgs::msg::StageDiagnostics_Constants::OK);
    graph->publish(*diagnostics, msg);
  }
}

void Container::start() {
  if (impl_->running.exchange(true)) return;
  impl_->graph->start_timers();
  impl_->graph->executor().start();
  impl_->started_threads = true;
  if (impl_->options.diagnostics_period_s > 0.0) {
    impl_->diagnostics = impl_->graph->add_publisher(
        "/diagnostics/stages", type_info<corn_msgs::msg::StageDiagnostics>(), Qos::reliable(), nullptr);
    impl_->diagnostics_thread = std::thread([this] {
      const auto period = std::chrono::duration<double>(impl_->options.diagnostics_period_s);
      auto next = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      while (!impl_->diagnostics_stop.load()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        if (std::chrono::steady_clock::now() < next) continue;
        next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
        impl_->publish_diagnostics();
      }
    });
  }
}

void Container::spin() {
  start();
  while (!impl_->shutdown_requested.load() && impl_->running.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  shutdown(false);
}

void Container::shutdown(bool drain) {
  impl_->shutdown_requested.store(true);
  impl_->diagnostics_stop.store(true);
  if (impl_->diagnostics_thread.joinable() && impl_->diagnostics_thread.get_id() != std::this_thread::get_id()) {
    impl_->diagnostics_thread.join();
  }
  impl_->graph->stop_timers();
  impl_->graph->executor().stop(drain);
  impl_->running.store(false);
}

void Container::request_shutdown() noexcept { impl_->shutdown_requested.store(true); }
int Container::exit_code() const noexcept { return impl_->exit_code.load(); }

bool Container::wait_for(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= deadline) return pred();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

std::map<std::string, CallbackStats> Container::callback_stats() const { return callback_stats_of(*impl_->graph); }

TransportCounters Container::counters() const {
  TransportCounters c = impl_->graph->counters();
  return c;
}

std::vector<EndpointInfo> Container::endpoints() const { return impl_->graph->endpoints(); }
std::size_t Container::remote_readers(const std::string& topic) const { return impl_->graph->remote_readers(topic); }
GraphReport Container::check_graph() const { return impl_->graph->check(); }
const Clock& Container::clock() const noexcept { return impl_->graph->clock(); }
const ContainerOptions& Container::options() const noexcept { return impl_->options; }

}  // namespace cornfusion::runtime
