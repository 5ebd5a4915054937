#include "cornfusion/runtime/component.hpp"

#include <stdexcept>

#include "cornfusion/common/ros_names.hpp"
#include "graph.hpp"

namespace cornfusion::runtime {
namespace {

std::string join_ns(const std::string& ns, const std::string& name) {
  if (ns.empty() || ns == "/") return "/" + name;
  return (ns.back() == '/' ? ns : ns + "/") + name;
}

}  // namespace

namespace detail {
void publish(PublisherEndpoint& endpoint, std::shared_ptr<const void> msg) {
  endpoint.graph->publish(endpoint, std::move(msg));
}

std::size_t subscription_count(const PublisherEndpoint& endpoint) {
  return endpoint.topic->subscribers()->size() + (endpoint.topic->writer ? endpoint.topic->writer->remote_readers() : 0);
}
}  // namespace detail

ComponentContext::ComponentContext(ComponentOptions options, detail::Graph& graph)
    : options_(std::move(options)), graph_(graph) {}

Component::Component(const ComponentContext& context) : state_(std::make_shared<detail::ComponentState>()) {
  const auto& o = context.options();
  if (o.name.empty()) throw std::invalid_argument("a component needs a name");
  state_->graph = &context.graph();
  state_->options = o;
  state_->fq_name = join_ns(o.ns, o.name);
  state_->logger = Logger(state_->fq_name);
  state_->group = context.graph().executor().create_group(state_->fq_name, o.reentrant);
  context.graph().add_component(state_);
}

Component::~Component() {
  state_->stopped.store(true);
  state_->group->disable();
  state_->graph->remove(*state_);
}

const std::string& Component::name() const noexcept { return state_->fq_name; }
const Logger& Component::logger() const noexcept { return state_->logger; }
const Clock& Component::clock() const noexcept { return state_->graph->clock(); }
const ComponentOptions& Component::options() const noexcept { return state_->options; }
void Component::count(const std::string& counter, uint64_t n) { state_->count(counter, n); }

void Component::request_process_exit(int exit_code) {
  logger().info("asks the process to exit (code " + std::to_string(exit_code) + ")");
  if (state_->graph->on_exit_request) state_->graph->on_exit_request(exit_code);
}

std::map<std::string, uint64_t> Component::counters() const {
  std::lock_guard<std::mutex> lock(state_->counters_mutex);
  return state_->counters;
}

std::string Component::resolve_topic(const std::string& topic) const {
  if (topic.empty()) throw std::invalid_argument("empty topic name in " + name());
  std::string resolved;
  if (topic.front() == '/') {
    resolved = topic;
  } else if (topic.front() == '~') {
    resolved = name() + (topic.size() > 1 ? topic.substr(1) : "");  // "~/x" -> "/node/x"
  } else {
    resolved = join_ns(state_->options.ns, topic);
  }
  const auto it = state_->options.remaps.find(resolved);
  if (it != state_->options.remaps.end()) resolved = it->second;
  if (!common::is_valid_ros_topic(resolved)) {
    throw std::invalid_argument("invalid topic name '" + resolved + "' in " + name());
  }
  return resolved;
}

std::pair<std::shared_ptr<detail::PublisherEndpoint>, const std::string*> Component::make_publisher(
    const std::string& topic, const TypeInfo& type, const Qos& qos) {
  const std::string resolved = resolve_topic(topic);
  const auto o = state_->options.qos_overrides.find(resolved);
  auto e = state_->graph->add_publisher(resolved, type, o == state_->options.qos_overrides.end() ? qos : o->second,
                                        state_.get());
  state_->publishers.push_back(e);
  return {e, &e->topic->name};
}

void Component::make_subscription(const std::string& topic, const TypeInfo& type, const Qos& qos,
                                  std::function<void(const std::shared_ptr<const void>&)> callback) {
  const std::string resolved = resolve_topic(topic);
  const auto o = state_->options.qos_overrides.find(resolved);
  auto s = state_->graph->add_subscription(resolved, type, o == state_->options.qos_overrides.end() ? qos : o->second,
                                           state_.get(), std::move(callback));
  state_->subscriptions.push_back(s);
}

ErasedPublisher Component::publisher_erased(const std::string& topic, const TypeInfo& type, const Qos& qos) {
  auto e = make_publisher(topic, type, qos);
  return ErasedPublisher(e.first, e.second, &type);
}

void Component::subscribe_erased(const std::string& topic, const TypeInfo& type, const Qos& qos,
                                 std::function<void(const std::shared_ptr<const void>&)> callback) {
  make_subscription(topic, type, qos, std::move(callback));
}

std::vector<EndpointInfo> Component::graph_endpoints() const { return state_->graph->endpoints(); }

void Component::create_timer(double period_s, std::function<void()> callback) {
  if (!(period_s > 0.0)) throw std::invalid_argument("timer period must be > 0 in " + name());
  auto t = std::make_shared<detail::TimerEntry>();
  t->owner = state_.get();
  t->period_ns = static_cast<int64_t>(period_s * 1e9);
  t->callback = std::move(callback);
  state_->timers.push_back(t);
  state_->graph->add_timer(t);
}

}  // namespace cornfusion::runtime
