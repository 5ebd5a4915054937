// cornfusion::recording::Recorder and ::Player: MCAP files (ROS 2 profile) to and from the graph.
// Thin wrappers over the MCAP library (mcap.hpp) and the generated message table (message_types.hpp):
// any of our types is subscribed, serialised to CDR and written, or read, deserialised and published.
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "cornfusion/common/time.hpp"
#include "cornfusion/recording/mcap.hpp"
#include "cornfusion/recording/params.hpp"
#include "cornfusion/recording/ros2_bag.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/message_types.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "rosgraph_msgs/msg/Clock.h"

namespace cornfusion::recording {
namespace {

using SteadyClock = std::chrono::steady_clock;

SteadyClock::duration wall(double s) {
  return std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(s));
}

runtime::Qos to_qos(const QosProfile& p) {
  runtime::Qos q;
  q.reliability = p.reliable ? runtime::Qos::Reliability::kReliable : runtime::Qos::Reliability::kBestEffort;
  q.durability = p.transient_local ? runtime::Qos::Durability::kTransientLocal : runtime::Qos::Durability::kVolatile;
  q.history = p.keep_all ? runtime::Qos::History::kKeepAll : runtime::Qos::History::kKeepLast;
  q.depth = std::max<uint32_t>(p.depth, 1);
  return q;
}

}  // namespace

// ---- Recorder -------------------------------------------------------------------------------------

class Recorder : public runtime::Component {
 public:
  using Params = RecorderParams;

  explicit Recorder(const runtime::ComponentContext& ctx) : Component(ctx), p_(params<Params>()) {
    McapWriterOptions o;
    o.compression = parse_compression(p_.compression);
    o.chunk_size = static_cast<std::size_t>(p_.chunk_size_kb) * 1024u;
    o.library = "cornfusion recorder";
    writer_ = std::make_unique<McapWriter>(p_.output, o);
    for (const std::string& t : p_.topics) wanted_.insert(resolve_topic(t));
    for (const std::string& t : p_.exclude) excluded_.insert(resolve_topic(t));
    logger().info("recording " + (p_.all ? std::string("every topic") : std::to_string(wanted_.size()) + " topic(s)") +
                  " to " + p_.output + " (" + (p_.compression == "none" ? "uncompressed" : p_.compression) + " chunks)");
    thread_ = std::thread([this] { housekeeping(); });
  }

  ~Recorder() override {
    {
      std::lock_guard<std::mutex> lock(stop_mutex_);
      stop_ = true;
    }
    stop_cv_.notify_all();
    if (thread_.joinable()) thread_.join();
    std::lock_guard<std::mutex> lock(mutex_);
    if (writer_) {
      try {
        const uint64_t n = writer_->messages();
        writer_->close();
        logger().info("recorded " + std::to_string(n) + " messages on " + std::to_string(channels_.size()) +
                      " topic(s) to " + p_.output);
      } catch (const std::exception& e) {
        logger().error(std::string("closing the recording failed: ") + e.what());
      }
      writer_.reset();
    }
  }

  /// Topics subscribed so far (for tests and the CLI).
  std::size_t topics_recorded() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return channels_.size();
  }

 private:
  struct Channel {
    uint16_t id = 0;
    const runtime::MessageType* type = nullptr;
  };

  /// Wall-clock loop: subscribes to new topics, writes the chunk being filled every flush_period_s.
  void housekeeping() {
    auto next_flush = SteadyClock::now() + wall(p_.flush_period_s);
    std::unique_lock<std::mutex> lock(stop_mutex_);
    while (!stop_) {
      lock.unlock();
      try {
        discover();
      } catch (const std::exception& e) {
        count("discovery_errors");
        logger().warn(std::string("discovery: ") + e.what());
      }
      if (SteadyClock::now() >= next_flush) {
        next_flush = SteadyClock::now() + wall(p_.flush_period_s);
        std::lock_guard<std::mutex> w(mutex_);
        try {
          if (writer_) writer_->flush();
        } catch (const McapError& e) {
          io_error(e);
        }
      }
      lock.lock();
      stop_cv_.wait_for(lock, wall(p_.discovery_period_s), [this] { return stop_; });
    }
  }

  void discover() {
    // Publishers by topic: their types and QoS.
    std::map<std::string, std::vector<runtime::EndpointInfo>> pubs;
    for (runtime::EndpointInfo& e : graph_endpoints()) {
      if (e.is_publisher) pubs[e.topic].push_back(std::move(e));
    }
    for (auto& [topic, eps] : pubs) {
      if (seen_.count(topic)) continue;
      const bool wanted = wanted_.count(topic) || (p_.all && !excluded_.count(topic));
      if (!wanted) continue;
      seen_.insert(topic);
      const std::string& type_name = eps.front().type;
      const runtime::MessageType* type = runtime::find_message_type(type_name);
      if (!type) {
        count("unknown_type");
        logger().warn(topic + ": type " + type_name + " is not one of ours; not recorded");
        continue;
      }
      std::vector<QosProfile> offered;
      runtime::Qos qos = runtime::Qos::reliable();
      bool all_latched = true;
      for (const runtime::EndpointInfo& e : eps) {
        if (e.type != type_name) {
          count("type_conflicts");
          logger().warn(topic + ": published as " + e.type + " and " + type_name + "; recording " + type_name);
          continue;
        }
        const QosProfile q = qos_from_text(e.qos);
        offered.push_back(q);
        if (!q.reliable) qos.reliability = runtime::Qos::Reliability::kBestEffort;
        if (!q.transient_local) all_latched = false;
      }
      if (all_latched) qos.durability = runtime::Qos::Durability::kTransientLocal;
      qos.depth = static_cast<std::size_t>(p_.queue_depth);
      uint16_t id = 0;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!writer_) return;
        try {
          auto s = schemas_.find(type_name);
          if (s == schemas_.end()) {
            s = schemas_.emplace(type_name, writer_->add_schema(type_name, kRos2SchemaEncoding, type->definition)).first;
          }
          id = writer_->add_channel(s->second, topic, kCdrEncoding, {{kOfferedQosKey, offered_qos_profiles_yaml(offered)}});
        } catch (const McapError& e) {
          io_error(e);
          return;
        }
        channels_[topic] = Channel{id, type};
      }
      subscribe_erased(topic, *type->info, qos, [this, id, type](const std::shared_ptr<const void>& m) { record(id, *type, m.get()); });
      logger().info("recording " + topic + " (" + type_name + ", " + qos.to_string() + ")");
    }
  }

  void record(uint16_t channel, const runtime::MessageType& type, const void* message) {
    const auto t = static_cast<uint64_t>(std::max<runtime::TimeNs>(now(), 0));
    thread_local std::vector<uint8_t> buffer;  // per executor thread (a reentrant recorder stays safe)
    type.serialize(message, buffer);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!writer_) return;
    try {
      writer_->write(channel, t, t, buffer.data(), buffer.size());
      count("messages");
    } catch (const McapError& e) {
      io_error(e);
    }
  }

  void io_error(const McapError& e) {
    count(to_counter(e.code()));
    if (!io_error_logged_) logger().error(std::string("recording: ") + e.what() + " (further errors only counted)");
    io_error_logged_ = true;
  }

  Params p_;
  std::set<std::string> wanted_, excluded_, seen_;
  mutable std::mutex mutex_;  // writer_, channels_, schemas_
  std::unique_ptr<McapWriter> writer_;
  std::map<std::string, Channel> channels_;
  std::map<std::string, uint16_t> schemas_;
  bool io_error_logged_ = false;
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  bool stop_ = false;
  std::thread thread_;  // last: started when everything above exists
};

// ---- Player ---------------------------------------------------------------------------------------

class Player : public runtime::Component {
 public:
  using Params = PlayerParams;

  explicit Player(const runtime::ComponentContext& ctx) : Component(ctx), p_(params<Params>()) {
    const McapChannels found = read_mcap_channels(p_.file);  // throws for a file that is not MCAP
    std::set<std::string> selected;
    for (const std::string& t : p_.topics) selected.insert(resolve_topic(t));
    if (p_.publish_clock) clock_pub_ = publisher<rosgraph_msgs::msg::Clock>("/clock", runtime::Qos::reliable());
    for (const auto& [id, c] : found.channels) {
      if (!selected.empty() && !selected.count(c.topic)) continue;
      if (p_.publish_clock && c.topic == "/clock") continue;  // the player's own /clock replaces it
      const auto s = found.schemas.find(c.schema_id);
      const std::string type_name = s == found.schemas.end() ? "" : s->second.name;
      const runtime::MessageType* type = runtime::find_message_type(type_name);
      if (c.message_encoding != kCdrEncoding || !type) {
        count(type ? "unsupported_encoding" : "unknown_type");
        logger().warn(c.topic + ": " + (type ? "encoding '" + c.message_encoding + "'" : "type '" + type_name + "'") +
                      " is not playable; skipped");
        continue;
      }
      QosProfile qos;
      const auto m = c.metadata.find(kOfferedQosKey);
      if (m != c.metadata.end()) {
        if (const auto profiles = parse_offered_qos_profiles(m->second); profiles && !profiles->empty()) qos = profiles->front();
      }
      try {
        channels_[id] = Channel{publisher_erased(c.topic, *type->info, to_qos(qos)), type};
      } catch (const std::invalid_argument& e) {
        count("bad_channel");
        logger().warn(c.topic + ": " + e.what() + "; skipped");
      }
    }
    logger().info("playing " + p_.file + ": " + std::to_string(channels_.size()) + " topic(s) at x" + std::to_string(p_.rate) +
                  (p_.loop ? ", looping" : ""));
    thread_ = std::thread([this] { run(); });
  }

  ~Player() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

 private:
  struct Channel {
    runtime::ErasedPublisher pub;
    const runtime::MessageType* type = nullptr;
  };

  class Visitor : public McapVisitor {
   public:
    explicit Visitor(Player& p) : p_(p) {}
    void on_message(const McapMessage& m) override { p_.play(m); }
    void on_error(const McapError& e) override { p_.file_error(e); }
    bool stop_requested() override { return p_.stopping(); }

   private:
    Player& p_;
  };

  bool stopping() {
    std::lock_guard<std::mutex> lock(mutex_);
    return stop_;
  }

  /// Waits (wall) until `t` or stop; false on stop.
  bool wait_until(SteadyClock::time_point t) {
    std::unique_lock<std::mutex> lock(mutex_);
    return !cv_.wait_until(lock, t, [this] { return stop_; });
  }

  void publish_clock(uint64_t t) {
    if (!clock_pub_.valid() || (clock_started_ && t <= last_clock_)) return;
    rosgraph_msgs::msg::Clock c;
    c.clock(common::from_nanoseconds(static_cast<int64_t>(t)));
    clock_pub_.publish(std::move(c));
    last_clock_ = t;
    clock_started_ = true;
  }

  /// The wall time at which sim time `t` (offset applied) is due.
  SteadyClock::time_point due(uint64_t t) const {
    const double dt = static_cast<double>(static_cast<int64_t>(t - first_)) * 1e-9 / p_.rate;
    return wall0_ + wall(std::max(dt, 0.0));
  }

  void play(const McapMessage& m) {
    const auto it = channels_.find(m.channel_id);
    if (it == channels_.end()) return;  // not selected or not playable
    const uint64_t t = m.log_time + offset_;
    if (!started_) {
      started_ = true;
      first_ = t;
      publish_clock(t);
      wall0_ = SteadyClock::now() + wall(p_.start_delay_s);
    }
    last_ = std::max(last_, m.log_time);
    // Until the message is due: /clock every clock_period_s, following the wall clock.
    const auto at = due(t);
    while (SteadyClock::now() < at) {
      const auto next = std::min(at, SteadyClock::now() + wall(p_.clock_period_s));
      if (!wait_until(next)) return;
      const double since = std::chrono::duration<double>(SteadyClock::now() - wall0_).count();
      if (since > 0.0) publish_clock(std::min<uint64_t>(t, first_ + static_cast<uint64_t>(since * p_.rate * 1e9)));
    }
    publish_clock(t);
    std::shared_ptr<const void> msg;
    try {
      msg = it->second.type->deserialize(m.data, m.size);
    } catch (const std::exception& e) {
      count("bad_message");
      if (bad_logged_++ < 5) logger().warn(it->second.pub.topic() + ": a message does not decode (" + e.what() + "); skipped");
      return;
    }
    it->second.pub.publish(std::move(msg));
    count("messages");
  }

  void file_error(const McapError& e) {
    count(to_counter(e.code()));
    logger().warn(p_.file + ": " + e.what());
  }

  void run() {
    try {
      do {
        Visitor v(*this);
        const McapReadResult r = read_mcap(p_.file, v);
        if (r.stopped || stopping()) return;
        if (r.truncated) logger().warn(p_.file + " is truncated: played up to its last complete record");
        count("passes");
        if (!started_) break;  // nothing playable
        // The next pass: the recording again, later by its length plus one clock period.
        offset_ += (last_ - first_) + static_cast<uint64_t>(p_.clock_period_s * 1e9);
      } while (p_.loop && !stopping());
      logger().info("end of " + p_.file + " (" + std::to_string(counters()["messages"]) + " messages published)");
      if (p_.exit_at_end) request_process_exit(0);
    } catch (const std::exception& e) {
      count("errors");
      logger().error(std::string("player stopped: ") + e.what());
      if (p_.exit_at_end) request_process_exit(1);
    }
  }

  Params p_;
  std::map<uint16_t, Channel> channels_;
  runtime::Publisher<rosgraph_msgs::msg::Clock> clock_pub_;
  // playback state (player thread only)
  bool started_ = false;
  uint64_t first_ = 0;   // log time of the first message played
  uint64_t last_ = 0;    // latest log time seen (without offset)
  uint64_t offset_ = 0;  // added to log times: 0 in the first pass, then the passes' length
  SteadyClock::time_point wall0_;
  uint64_t last_clock_ = 0;
  bool clock_started_ = false;
  int bad_logged_ = 0;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;  // last
};

}  // namespace cornfusion::recording

CORNFUSION_REGISTER_COMPONENT(cornfusion::recording::Recorder)
CORNFUSION_REGISTER_COMPONENT(cornfusion::recording::Player)
