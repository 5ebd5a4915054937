#include "graph.hpp"

#include <algorithm>
#include <chrono>
#include <set>

#include "cornfusion/common/ros_names.hpp"
#include "cornfusion/common/time.hpp"
#include "rosgraph_msgs/msg/Clock.h"

namespace cornfusion::runtime::detail {
namespace {

double wall_ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

/// The DDS-relevant part of a subscription's QoS: subscriptions with the same key share a reader.
int qos_key(const Qos& q) {
  return (q.reliability == Qos::Reliability::kReliable ? 1 : 0) + (q.durability == Qos::Durability::kTransientLocal ? 2 : 0);
}

const char* policy_name(ExceptionPolicy p) {
  switch (p) {
    case ExceptionPolicy::kContinue: return "continue";
    case ExceptionPolicy::kStopComponent: return "stop_component";
    case ExceptionPolicy::kExitProcess: return "exit_process";
  }
  return "?";
}

}  // namespace

// ---- ComponentState -------------------------------------------------------------------------------

void ComponentState::count(const std::string& name, uint64_t n) {
  std::lock_guard<std::mutex> lock(counters_mutex);
  counters[name] += n;
}

void ComponentState::run_callback(const std::string& what, const std::function<void()>& fn) {
  if (stopped.load()) return;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    fn();
  } catch (const std::exception& e) {
    graph->count_exception();
    count("callback_exceptions");
    logger.error("callback on " + what + " threw: " + e.what() + " (policy " + policy_name(options.on_exception) + ")");
    if (options.on_exception == ExceptionPolicy::kStopComponent) {
      stopped.store(true);
      group->disable();
      logger.error("component stopped: no further callbacks run");
    } else if (options.on_exception == ExceptionPolicy::kExitProcess && graph->on_exit_request) {
      graph->on_exit_request(3);
    }
  } catch (...) {
    graph->count_exception();
    count("callback_exceptions");
    logger.error("callback on " + what + " threw a non-std exception");
    if (options.on_exception == ExceptionPolicy::kStopComponent) {
      stopped.store(true);
      group->disable();
    } else if (options.on_exception == ExceptionPolicy::kExitProcess && graph->on_exit_request) {
      graph->on_exit_request(3);
    }
  }
  const double ms = wall_ms_since(t0);
  std::lock_guard<std::mutex> lock(counters_mutex);
  ++callbacks;
  latency_last_ms = ms;
  latency_sum_ms += ms;
  latency_max_ms = std::max(latency_max_ms, ms);
}

// ---- SubscriptionEndpoint -----------------------------------------------------------------------------

bool SubscriptionEndpoint::deliver(const std::shared_ptr<const void>& msg) {
  if (direct) {
    callback(msg);
    return false;
  }
  bool dropped_one = false;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (qos.history == Qos::History::kKeepLast && pending.size() >= std::max<std::size_t>(qos.depth, 1)) {
      pending.pop_front();  // the oldest goes; its work item serves the new message
      dropped_one = true;
    }
    pending.push_back(msg);
  }
  if (dropped_one) {
    ++dropped;
    return true;
  }
  owner->group->post([self = shared_from_this()] { self->run_one(); });
  return false;
}

void SubscriptionEndpoint::run_one() {
  std::shared_ptr<const void> msg;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (pending.empty()) return;
    msg = std::move(pending.front());
    pending.pop_front();
  }
  owner->run_callback(topic->name, [&] { callback(msg); });
}

// ---- Graph --------------------------------------------------------------------------------------------

Graph::Graph(const ContainerOptions& options)
    : options_(options),
      logger_(options.process_name),
      clock_(options.use_sim_time ? Clock::Source::kSim : Clock::Source::kSystem),
      executor_(options.threads) {
  if (options_.dds.enabled) {
    dds_ = std::make_unique<DdsParticipant>(options_.dds, options_.process_name, logger_);
    dds_->set_event_callback([this](const std::string& topic, const std::string& text) {
      ++qos_incompatible_;
      logger_.warn("DDS " + topic + ": " + text);
    });
  }
  if (options_.use_sim_time) {
    clock_subscription_ = add_subscription(
        "/clock", type_info<rosgraph_msgs::msg::Clock>(), Qos::reliable(), nullptr,
        [this](const std::shared_ptr<const void>& m) {
          const auto& c = *std::static_pointer_cast<const rosgraph_msgs::msg::Clock>(m);
          clock_.set_sim_time(common::to_nanoseconds(c.clock()));
        },
        /*direct=*/true);
  }
}

Graph::~Graph() {
  stop_timers();
  executor_.stop(false);
  // DDS entities before the participant.
  for (auto& [name, t] : topics_) {
    t->readers.clear();
    t->writer.reset();
  }
  dds_.reset();
}

TopicEntry& Graph::topic_entry(const std::string& name, const TypeInfo& type) {
  std::lock_guard<std::mutex> lock(topics_mutex_);
  auto it = topics_.find(name);
  if (it == topics_.end()) {
    auto t = std::make_unique<TopicEntry>();
    t->name = name;
    t->dds_name = common::dds_topic_name(name);
    t->type = &type;
    it = topics_.emplace(name, std::move(t)).first;
  } else if (it->second->type->cpp_type != type.cpp_type) {
    throw std::invalid_argument("topic " + name + " is already used with type " + it->second->type->ros_name +
                                ", not " + type.ros_name);
  }
  return *it->second;
}

std::shared_ptr<PublisherEndpoint> Graph::add_publisher(const std::string& topic, const TypeInfo& type, const Qos& qos,
                                                        ComponentState* owner) {
  TopicEntry& t = topic_entry(topic, type);
  auto e = std::make_shared<PublisherEndpoint>();
  e->graph = this;
  e->topic = &t;
  e->qos = qos;
  e->owner = owner;
  std::lock_guard<std::mutex> lock(t.mutex);
  t.pubs.push_back(e);
  if (qos.durability == Qos::Durability::kTransientLocal) t.writer_latched = true;
  for (const auto& s : *t.subs) {
    if (const std::string why = Qos::incompatibility(qos, s->qos); !why.empty()) {
      ++qos_incompatible_;
      logger_.warn("QoS mismatch on " + topic + ": " + why + " (" + qos.to_string() + " -> " + s->qos.to_string() +
                   "); that subscriber gets nothing from this publisher");
    }
  }
  if (dds_ && !t.writer) t.writer = dds_->create_writer(t.dds_name, type, qos);
  return e;
}

std::shared_ptr<SubscriptionEndpoint> Graph::add_subscription(
    const std::string& topic, const TypeInfo& type, const Qos& qos, ComponentState* owner,
    std::function<void(const std::shared_ptr<const void>&)> callback, bool direct) {
  TopicEntry& t = topic_entry(topic, type);
  auto s = std::make_shared<SubscriptionEndpoint>();
  s->topic = &t;
  s->qos = qos;
  s->owner = owner;
  s->direct = direct;
  s->callback = std::move(callback);
  std::vector<std::shared_ptr<const void>> late;
  {
    std::lock_guard<std::mutex> lock(t.mutex);
    auto subs = std::make_shared<std::vector<std::shared_ptr<SubscriptionEndpoint>>>(*t.subs);
    subs->push_back(s);
    t.subs = subs;
    for (const auto& weak : t.pubs) {
      auto p = weak.lock();
      if (!p) continue;
      if (const std::string why = Qos::incompatibility(p->qos, qos); !why.empty()) {
        ++qos_incompatible_;
        logger_.warn("QoS mismatch on " + topic + ": " + why + " (" + p->qos.to_string() + " -> " + qos.to_string() +
                     "); this subscriber gets nothing from that publisher");
        continue;
      }
      if (qos.durability == Qos::Durability::kTransientLocal) {
        std::lock_guard<std::mutex> hl(p->history_mutex);
        late.insert(late.end(), p->history.begin(), p->history.end());
      }
    }
    const int key = qos_key(qos);
    if (dds_ && !t.readers.count(key)) {
      TopicEntry* tp = &t;
      t.readers[key] = dds_->create_reader(t.dds_name, type, qos, [this, tp, key](std::shared_ptr<const void> m) {
        ++dds_received_;
        deliver_local(*tp, m, nullptr, key);
      });
    }
  }
  for (const auto& m : late) s->deliver(m);  // late joiner of a latched local publisher
  return s;
}

void Graph::add_component(const std::shared_ptr<ComponentState>& component) {
  std::lock_guard<std::mutex> lock(components_mutex_);
  components_.erase(std::remove_if(components_.begin(), components_.end(), [](const auto& w) { return w.expired(); }),
                    components_.end());
  components_.push_back(component);
}

std::vector<std::shared_ptr<ComponentState>> Graph::component_states() const {
  std::lock_guard<std::mutex> lock(components_mutex_);
  std::vector<std::shared_ptr<ComponentState>> out;
  for (const auto& w : components_) {
    if (auto s = w.lock()) out.push_back(std::move(s));
  }
  return out;
}

void Graph::remove(ComponentState& component) {
  for (const auto& s : component.subscriptions) {
    std::lock_guard<std::mutex> lock(s->topic->mutex);
    auto subs = std::make_shared<std::vector<std::shared_ptr<SubscriptionEndpoint>>>();
    for (const auto& x : *s->topic->subs) {
      if (x != s) subs->push_back(x);
    }
    s->topic->subs = subs;
  }
  std::lock_guard<std::mutex> lock(timers_mutex_);
  timers_.erase(std::remove_if(timers_.begin(), timers_.end(), [&](const auto& t) { return t->owner == &component; }),
                timers_.end());
}

void Graph::deliver_local(TopicEntry& topic, const std::shared_ptr<const void>& msg, const Qos* offered,
                          int reader_key) {
  const auto subs = topic.subscribers();
  for (const auto& s : *subs) {
    if (offered && !Qos::incompatibility(*offered, s->qos).empty()) continue;
    if (reader_key >= 0 && qos_key(s->qos) != reader_key) continue;
    if (s->deliver(msg)) {
      ++queue_drops_;
      if (s->owner) s->owner->count("dropped");
    }
    ++local_deliveries_;
  }
}

void Graph::publish(PublisherEndpoint& e, std::shared_ptr<const void> msg) {
  ++published_;
  TopicEntry& t = *e.topic;
  if (e.qos.durability == Qos::Durability::kTransientLocal) {
    std::lock_guard<std::mutex> lock(e.history_mutex);
    e.history.push_back(msg);
    while (e.history.size() > std::max<std::size_t>(e.qos.depth, 1)) e.history.pop_front();
  }
  deliver_local(t, msg, &e.qos);
  // Serialise only for remote readers (or to keep a latched sample for remote late joiners).
  if (t.writer && (t.writer_latched || t.writer->remote_readers() > 0)) {
    ++serialized_;
    if (!t.writer->write(msg.get()) && e.owner) e.owner->count("dds_write_failed");
  }
}

void Graph::add_timer(std::shared_ptr<TimerEntry> timer) {
  std::lock_guard<std::mutex> lock(timers_mutex_);
  timer->next_ns = clock_.now() + timer->period_ns;
  timers_.push_back(std::move(timer));
}

void Graph::start_timers() {
  if (timer_thread_.joinable()) return;
  timers_stop_.store(false);
  {
    std::lock_guard<std::mutex> lock(timers_mutex_);
    const TimeNs now = clock_.now();
    for (auto& t : timers_) t->next_ns = now + t->period_ns;
  }
  timer_thread_ = std::thread([this] { timer_loop(); });
}

void Graph::stop_timers() {
  timers_stop_.store(true);
  clock_.notify_all();
  if (timer_thread_.joinable()) timer_thread_.join();
}

void Graph::timer_loop() {
  while (!timers_stop_.load()) {
    std::shared_ptr<TimerEntry> due;
    {
      std::lock_guard<std::mutex> lock(timers_mutex_);
      for (const auto& t : timers_) {
        if (!due || t->next_ns < due->next_ns) due = t;
      }
    }
    if (!due) {
      clock_.wait_until(clock_.now() + 50'000'000, timers_stop_, 50'000'000);
      continue;
    }
    // Wake at least every 50 ms of wall time to see new timers and stop requests.
    if (!clock_.wait_until(due->next_ns, timers_stop_, 50'000'000)) continue;
    if (timers_stop_.load()) break;
    const TimeNs now = clock_.now();
    due->next_ns += due->period_ns;
    if (due->next_ns <= now) {
      // Far behind (sim time jumped, or callbacks too slow): do not burst; next period from now.
      due->owner->count("timer_overruns");
      due->next_ns = now + due->period_ns;
    }
    if (due->pending.exchange(true)) {
      due->owner->count("timer_skipped");  // previous firing still queued
      continue;
    }
    std::weak_ptr<TimerEntry> weak = due;
    due->owner->group->post([weak] {
      auto t = weak.lock();
      if (!t) return;
      t->pending.store(false);
      t->owner->run_callback("timer", t->callback);
    });
  }
}

TransportCounters Graph::counters() const {
  TransportCounters c;
  c.published = published_.load();
  c.local_deliveries = local_deliveries_.load();
  c.serialized = serialized_.load();
  c.dds_received = dds_received_.load();
  c.own_samples_dropped = dds_ ? dds_->own_samples_dropped() : 0;
  c.queue_drops = queue_drops_.load();
  c.qos_incompatible = qos_incompatible_.load();
  c.callback_exceptions = exceptions_.load();
  return c;
}

std::vector<EndpointInfo> Graph::endpoints() const {
  std::vector<EndpointInfo> out;
  {
    std::lock_guard<std::mutex> lock(topics_mutex_);
    for (const auto& [name, t] : topics_) {
      std::lock_guard<std::mutex> tl(t->mutex);
      for (const auto& weak : t->pubs) {
        if (auto p = weak.lock()) {
          out.push_back({name, t->type->ros_name, true, true, p->owner ? p->owner->fq_name : "(runtime)", p->qos.to_string()});
        }
      }
      for (const auto& s : *t->subs) {
        out.push_back({name, t->type->ros_name, false, true, s->owner ? s->owner->fq_name : "(runtime)", s->qos.to_string()});
      }
    }
  }
  if (dds_) {
    for (const auto& d : dds_->discovered()) {
      const auto topic = common::ros_topic_name(d.dds_topic);
      if (!topic) continue;
      const auto type = common::ros_type_name(d.dds_type);
      out.push_back({*topic, type.value_or(d.dds_type), d.is_writer, false, d.participant, d.qos.to_string()});
    }
  }
  return out;
}

std::size_t Graph::remote_readers(const std::string& topic) const {
  std::lock_guard<std::mutex> lock(topics_mutex_);
  auto it = topics_.find(topic);
  if (it == topics_.end() || !it->second->writer) return 0;
  return it->second->writer->remote_readers();
}

GraphReport Graph::check() const {
  GraphReport report;
  const auto eps = endpoints();
  std::map<std::string, std::set<std::string>> types;
  for (const auto& e : eps) types[e.topic].insert(e.type);
  for (const auto& [topic, ts] : types) {
    if (ts.size() > 1) {
      std::string list;
      for (const auto& t : ts) list += (list.empty() ? "" : " vs ") + t;
      report.type_conflicts.push_back(topic + ": " + list);
    }
  }
  for (const auto& e : eps) {
    if (e.is_publisher || !e.local || e.owner == "(runtime)") continue;
    const bool fed = std::any_of(eps.begin(), eps.end(), [&](const EndpointInfo& p) {
      return p.is_publisher && p.topic == e.topic && p.type == e.type;
    });
    if (!fed) report.unconnected_inputs.push_back(e.topic + " (" + e.type + ") subscribed by " + e.owner);
  }
  if (qos_incompatible_.load() > 0) {
    report.qos_conflicts.push_back(std::to_string(qos_incompatible_.load()) +
                                   " incompatible QoS pairing(s); see the warnings above");
  }
  return report;
}

}  // namespace cornfusion::runtime::detail
