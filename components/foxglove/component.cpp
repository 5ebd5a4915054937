// cornfusion::foxglove::Bridge: every topic of the graph (or those listed) offered to Foxglove clients over
// the Foxglove WebSocket protocol (server.hpp): advertised with their ros2msg schemas from the generated
// message table, messages serialised to CDR only while some client subscribes, sim time sent as Time.
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "cornfusion/foxglove/params.hpp"
#include "cornfusion/foxglove/server.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/message_types.hpp"
#include "cornfusion/runtime/registry.hpp"

namespace cornfusion::foxglove {

class Bridge : public runtime::Component {
 public:
  using Params = BridgeParams;

  explicit Bridge(const runtime::ComponentContext& ctx) : Component(ctx), p_(params<Params>()) {
    for (const std::string& t : p_.topics) wanted_.insert(resolve_topic(t));
    for (const std::string& t : p_.exclude) excluded_.insert(resolve_topic(t));
    sim_time_ = clock().source() == runtime::Clock::Source::kSim;
    ServerOptions o;
    o.address = p_.address;
    o.port = static_cast<uint16_t>(p_.port);
    o.max_client_queue_bytes = static_cast<std::size_t>(p_.max_client_queue_kb) * 1024u;
    if (sim_time_) o.capabilities.push_back("time");
    server_ = std::make_unique<Server>(o);
    logger().info("Foxglove WebSocket bridge on ws://" + p_.address + ":" + std::to_string(server_->port()) +
                  (sim_time_ ? " (sim time)" : ""));
    thread_ = std::thread([this] { housekeeping(); });
  }

  ~Bridge() override {
    {
      std::lock_guard<std::mutex> lock(stop_mutex_);
      stop_ = true;
    }
    stop_cv_.notify_all();
    if (thread_.joinable()) thread_.join();
    std::lock_guard<std::mutex> lock(server_mutex_);
    server_.reset();
  }

 private:
  void housekeeping() {
    auto next_time = std::chrono::steady_clock::now();
    auto next_discovery = std::chrono::steady_clock::now();
    std::unique_lock<std::mutex> lock(stop_mutex_);
    while (!stop_) {
      lock.unlock();
      const auto now_wall = std::chrono::steady_clock::now();
      if (now_wall >= next_discovery) {
        next_discovery = now_wall + period(p_.discovery_period_s);
        try {
          discover();
        } catch (const std::exception& e) {
          count("discovery_errors");
          logger().warn(std::string("discovery: ") + e.what());
        }
        publish_stats();
      }
      if (sim_time_ && now_wall >= next_time) {
        next_time = now_wall + period(p_.time_period_s);
        std::lock_guard<std::mutex> s(server_mutex_);
        if (server_) server_->send_time(static_cast<uint64_t>(std::max<runtime::TimeNs>(now(), 0)));
      }
      lock.lock();
      stop_cv_.wait_for(lock, period(sim_time_ ? std::min(p_.time_period_s, p_.discovery_period_s) : p_.discovery_period_s),
                        [this] { return stop_; });
    }
  }

  static std::chrono::steady_clock::duration period(double s) {
    return std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(s));
  }

  /// Server counters as component counters (drops appear in StageDiagnostics).
  void publish_stats() {
    ServerStats s;
    {
      std::lock_guard<std::mutex> lock(server_mutex_);
      if (!server_) return;
      s = server_->stats();
    }
    if (s.dropped > reported_.dropped) count("client_drops", s.dropped - reported_.dropped);
    if (s.sent > reported_.sent) count("frames_sent", s.sent - reported_.sent);
    if (s.bad_client_messages > reported_.bad_client_messages) {
      count("bad_client_messages", s.bad_client_messages - reported_.bad_client_messages);
    }
    reported_ = s;
  }

  void discover() {
    std::map<std::string, std::string> types;  // topic -> type of its first publisher
    for (const runtime::EndpointInfo& e : graph_endpoints()) {
      if (e.is_publisher && !types.count(e.topic)) types[e.topic] = e.type;
    }
    std::vector<ChannelInfo> fresh;
    for (const auto& [topic, type_name] : types) {
      if (seen_.count(topic) || excluded_.count(topic) || (!wanted_.empty() && !wanted_.count(topic))) continue;
      seen_.insert(topic);
      const runtime::MessageType* type = runtime::find_message_type(type_name);
      if (!type) {
        count("unknown_type");
        continue;
      }
      ChannelInfo c;
      c.id = next_id_++;
      c.topic = topic;
      c.schema_name = type_name;
      c.schema = type->definition;
      fresh.push_back(c);
      // Everything the publishers offer is accepted (best effort serves both kinds of publisher).
      runtime::Qos qos = runtime::Qos::sensor_data();
      qos.depth = 50;
      const uint32_t id = c.id;
      subscribe_erased(topic, *type->info, qos, [this, id, type](const std::shared_ptr<const void>& m) { forward(id, *type, m.get()); });
    }
    if (!fresh.empty()) {
      std::lock_guard<std::mutex> lock(server_mutex_);
      if (server_) server_->advertise(fresh);
    }
  }

  void forward(uint32_t channel, const runtime::MessageType& type, const void* message) {
    count("messages_in");
    std::lock_guard<std::mutex> lock(server_mutex_);
    if (!server_ || !server_->has_subscribers(channel)) return;
    auto bytes = std::make_shared<std::vector<uint8_t>>();
    type.serialize(message, *bytes);
    server_->send_message(channel, static_cast<uint64_t>(std::max<runtime::TimeNs>(now(), 0)), std::move(bytes));
  }

  Params p_;
  bool sim_time_ = false;
  std::set<std::string> wanted_, excluded_, seen_;
  uint32_t next_id_ = 1;
  std::mutex server_mutex_;
  std::unique_ptr<Server> server_;
  ServerStats reported_;
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  bool stop_ = false;
  std::thread thread_;  // last
};

}  // namespace cornfusion::foxglove

CORNFUSION_REGISTER_COMPONENT(cornfusion::foxglove::Bridge)
