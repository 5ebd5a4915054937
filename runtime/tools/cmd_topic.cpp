// `corn topic list | info TOPIC | echo TOPIC | hz TOPIC`: a look into a running graph through DDS.
// The CLI joins the domain as one more participant (a container without components, diagnostics
// off) and reads what discovery reports; echo and hz subscribe through the Probe component.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <deque>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "cli.hpp"
#include "cornfusion/common/ros_names.hpp"
#include "cornfusion/runtime/container.hpp"
#include "inspect.hpp"
#include "message_yaml.hpp"
#include "probe.hpp"

namespace cornfusion::tools {

namespace {

using SteadyClock = std::chrono::steady_clock;

SteadyClock::time_point after_seconds(double s) {
  return SteadyClock::now() +
         std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(s));
}

std::unique_ptr<runtime::Container> join(const runtime::DdsOptions& dds) {
  runtime::ContainerOptions o;
  o.process_name = "corn_cli";
  o.dds = dds;
  o.diagnostics_period_s = 0.0;
  return std::make_unique<runtime::Container>(o);
}

/// Remote endpoints (other processes), optionally only those of `topic`.
std::vector<runtime::EndpointInfo> remote_endpoints(const runtime::Container& c, const std::string& topic = "") {
  std::vector<runtime::EndpointInfo> out;
  for (runtime::EndpointInfo& e : c.endpoints()) {
    if (!e.local && (topic.empty() || e.topic == topic)) out.push_back(std::move(e));
  }
  return out;
}

/// Waits until `seen()` holds and the number of remote endpoints has not changed for `settle_s`,
/// or `wait_s` has passed, or a stop signal came. Returns the remote endpoints then.
std::vector<runtime::EndpointInfo> discover(const runtime::Container& c, double wait_s, double settle_s,
                                            const std::function<bool(const std::vector<runtime::EndpointInfo>&)>& seen) {
  const auto deadline = after_seconds(wait_s);
  std::size_t last_count = 0;
  auto last_change = SteadyClock::now();
  std::vector<runtime::EndpointInfo> eps = remote_endpoints(c);
  while (!stop_requested() && SteadyClock::now() < deadline) {
    if (eps.size() != last_count) {
      last_count = eps.size();
      last_change = SteadyClock::now();
    }
    if (seen(eps) && SteadyClock::now() - last_change >= std::chrono::duration<double>(settle_s)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    eps = remote_endpoints(c);
  }
  return eps;
}

std::string topic_arg(Args& args) {
  if (args.done()) throw UsageError("which topic?");
  std::string t = args.next();
  if (is_option(t)) throw UsageError("which topic? (got the option '" + t + "' first)");
  if (!t.empty() && t[0] != '/') t = "/" + t;
  if (!common::is_valid_ros_topic(t)) throw UsageError("'" + t + "' is not a valid topic name");
  return t;
}

/// A remote endpoint's QoS text without the history part: discovery does not carry the depth, so
/// the "keep_last(10)" in it is a default, not what the endpoint uses.
std::string remote_qos(const std::string& qos) {
  std::string out;
  std::size_t start = 0;
  while (start <= qos.size()) {
    const std::size_t end = std::min(qos.find('/', start), qos.size());
    const std::string part = qos.substr(start, end - start);
    if (part.rfind("keep_", 0) != 0 && !part.empty()) out += (out.empty() ? "" : "/") + part;
    start = end + 1;
  }
  return out;
}

std::string plural(std::size_t n, const std::string& word) {
  return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

std::string join_types(const std::vector<std::string>& types) {
  std::string s;
  for (const std::string& t : types) s += (s.empty() ? "" : " | ") + t;
  return s;
}

int topic_list(Args& args) {
  DdsFlags dds;
  double wait_s = 4.0;
  while (!args.done()) {
    const std::string a = args.next();
    if (dds.take(a, args)) continue;
    if (a == "--wait") {
      wait_s = args.seconds(a);
    } else {
      throw UsageError("unexpected '" + a + "'");
    }
  }
  const runtime::DdsOptions options = dds.finish();
  const auto c = join(options);
  const auto eps = discover(*c, wait_s, 1.5, [](const auto& e) { return !e.empty(); });
  const auto topics = summarize_topics(eps);
  if (topics.empty()) {
    std::cerr << "corn topic list: no topics seen on domain " << options.domain_id << " within " << wait_s << " s\n";
    return kExitOk;
  }
  std::size_t wt = 0;
  std::size_t wy = 0;
  for (const auto& t : topics) {
    wt = std::max(wt, t.topic.size());
    wy = std::max(wy, join_types(t.types).size());
  }
  for (const auto& t : topics) {
    const std::string types = join_types(t.types);
    std::cout << t.topic << std::string(wt - t.topic.size() + 2, ' ') << types << std::string(wy - types.size() + 2, ' ')
              << plural(t.publishers, "publisher") << ", " << plural(t.subscribers, "subscriber") << "\n";
  }
  return kExitOk;
}

int topic_info(Args& args) {
  const std::string topic = topic_arg(args);
  DdsFlags dds;
  double wait_s = 3.0;
  while (!args.done()) {
    const std::string a = args.next();
    if (dds.take(a, args)) continue;
    if (a == "--wait") {
      wait_s = args.seconds(a);
    } else {
      throw UsageError("unexpected '" + a + "'");
    }
  }
  const runtime::DdsOptions options = dds.finish();
  const auto c = join(options);
  const auto has_topic = [&](const std::vector<runtime::EndpointInfo>& eps) {
    return std::any_of(eps.begin(), eps.end(), [&](const auto& e) { return e.topic == topic; });
  };
  const auto eps = discover(*c, wait_s, 0.3, has_topic);
  const auto topics = summarize_topics(remote_endpoints(*c, topic));
  if (topics.empty() || !has_topic(eps)) {
    std::cerr << "corn topic info: topic " << topic << " not seen on domain " << options.domain_id << " within "
              << wait_s << " s\n";
    return kExitFailure;
  }
  const TopicSummary& t = topics.front();
  std::cout << "Topic: " << t.topic << "\nType: " << join_types(t.types) << "\n";
  for (const bool pub : {true, false}) {
    std::cout << (pub ? "Publishers: " : "Subscribers: ") << (pub ? t.publishers : t.subscribers) << "\n";
    for (const auto& e : t.endpoints) {
      if (e.is_publisher != pub) continue;
      std::cout << "  participant " << e.owner << "  " << remote_qos(e.qos) << (t.types.size() > 1 ? "  " + e.type : "") << "\n";
    }
  }
  if (t.types.size() > 1) std::cout << "Warning: the topic has " << t.types.size() << " types; they cannot talk\n";
  return kExitOk;
}

/// echo and hz: find the type, subscribe through a Probe, run until stopped.
struct Subscription {
  std::unique_ptr<runtime::Container> container;
  const MessageOps* ops = nullptr;
  std::string type;
};

/// Joins the domain, learns the topic's type (unless `type` is given) and subscribes `callback`.
/// On failure (printed) the returned container is null.
Subscription subscribe(const std::string& command, const std::string& topic, const runtime::DdsOptions& dds,
                       std::string type, const std::string& qos_profile, double wait_s, MessageCallback callback) {
  Subscription s;
  auto c = join(dds);
  std::vector<runtime::EndpointInfo> pubs;
  if (type.empty()) {
    const auto has_pub = [&](const std::vector<runtime::EndpointInfo>& eps) {
      return std::any_of(eps.begin(), eps.end(), [&](const auto& e) { return e.topic == topic && e.is_publisher; });
    };
    discover(*c, wait_s, 0.2, has_pub);
    std::vector<std::string> types;
    for (auto& e : remote_endpoints(*c, topic)) {
      if (!e.is_publisher) continue;
      if (std::find(types.begin(), types.end(), e.type) == types.end()) types.push_back(e.type);
      pubs.push_back(std::move(e));
    }
    if (stop_requested()) return s;
    if (types.empty()) {
      std::cerr << "corn topic " << command << ": no publisher of " << topic << " seen on domain " << dds.domain_id
                << " within " << wait_s << " s (--type TYPE subscribes without waiting for one)\n";
      return s;
    }
    if (types.size() > 1) {
      std::cerr << "corn topic " << command << ": " << topic << " is published with several types ("
                << join_types(types) << "); choose one with --type\n";
      return s;
    }
    type = types.front();
  }
  const auto& table = message_ops();
  const auto it = table.find(type);
  if (it == table.end()) {
    std::cerr << "corn topic " << command << ": " << type << " is not one of cornfusion's message types (";
    bool first = true;
    for (const auto& [name, ops] : table) {
      std::cerr << (first ? "" : ", ") << name;
      first = false;
    }
    std::cerr << ")\n";
    return s;
  }
  runtime::Qos qos = qos_profile.empty() ? qos_for(pubs) : runtime::Qos::profile(qos_profile);
  qos.depth = std::max<std::size_t>(qos.depth, 100);
  runtime::ComponentOptions probe_options;
  probe_options.name = "corn_topic_" + command;
  Probe& probe = c->add<Probe>(probe_options);
  it->second.subscribe(probe, topic, qos, std::move(callback));
  s.container = std::move(c);
  s.ops = &it->second;
  s.type = type;
  return s;
}

struct SubscribeFlags {
  DdsFlags dds;
  std::string type;
  std::string qos;
  double wait_s = 5.0;
  double duration_s = 0.0;

  bool take(const std::string& a, Args& args) {
    if (dds.take(a, args)) return true;
    if (a == "--type") {
      type = args.value(a);
    } else if (a == "--qos") {
      qos = args.value(a);
      if (qos != "sensor_data" && qos != "reliable" && qos != "latched" && qos != "default") {
        throw UsageError("--qos is sensor_data, reliable, latched or default, not '" + qos + "'");
      }
    } else if (a == "--wait") {
      wait_s = args.seconds(a);
    } else if (a == "--duration") {
      duration_s = args.seconds(a);
    } else {
      return false;
    }
    return true;
  }
};

/// Runs the container until a stop signal, `done()`, or the duration; `tick()` every 20 ms.
void run_until(runtime::Container& c, double duration_s, const std::function<bool()>& done,
               const std::function<void()>& tick) {
  c.start();
  const auto end = after_seconds(duration_s);
  while (!stop_requested() && !done() && (duration_s <= 0.0 || SteadyClock::now() < end)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    tick();
  }
  c.shutdown(false);
}

int topic_echo(Args& args) {
  const std::string topic = topic_arg(args);
  SubscribeFlags flags;
  YamlStyle style;
  uint64_t max_count = 0;
  while (!args.done()) {
    const std::string a = args.next();
    if (flags.take(a, args)) continue;
    if (a == "--full") {
      style.max_items = 0;
    } else if (a == "--truncate-length") {
      style.max_items = static_cast<std::size_t>(args.integer(a, 1, 1000000000));
    } else if (a == "--once") {
      max_count = 1;
    } else if (a == "--count") {
      max_count = static_cast<uint64_t>(args.integer(a, 1, 1000000000));
    } else {
      throw UsageError("unexpected '" + a + "'");
    }
  }
  const runtime::DdsOptions dds = flags.dds.finish();
  std::atomic<uint64_t> received{0};
  const MessageOps* ops = nullptr;
  std::mutex out_mutex;
  Subscription s = subscribe("echo", topic, dds, flags.type, flags.qos, flags.wait_s,
                             [&](const std::shared_ptr<const void>& m) {
                               if (max_count != 0 && received.load() >= max_count) return;
                               const std::string text = ops->to_yaml(m.get(), style) + "---\n";
                               std::lock_guard<std::mutex> lock(out_mutex);
                               std::fwrite(text.data(), 1, text.size(), stdout);
                               std::fflush(stdout);
                               ++received;
                             });
  if (!s.container) return stop_requested() ? kExitOk : kExitFailure;
  ops = s.ops;  // set before start(): no callback runs earlier
  run_until(*s.container, flags.duration_s, [&] { return max_count != 0 && received.load() >= max_count; }, [] {});
  return kExitOk;
}

int topic_hz(Args& args) {
  const std::string topic = topic_arg(args);
  SubscribeFlags flags;
  std::size_t window = 10000;
  while (!args.done()) {
    const std::string a = args.next();
    if (flags.take(a, args)) continue;
    if (a == "--window") {
      window = static_cast<std::size_t>(args.integer(a, 2, 100000000));
    } else {
      throw UsageError("unexpected '" + a + "'");
    }
  }
  const runtime::DdsOptions dds = flags.dds.finish();
  std::mutex mutex;
  std::deque<double> periods;
  std::optional<SteadyClock::time_point> last;
  uint64_t received = 0;
  Subscription s = subscribe("hz", topic, dds, flags.type, flags.qos, flags.wait_s,
                             [&](const std::shared_ptr<const void>&) {
                               const auto now = SteadyClock::now();
                               std::lock_guard<std::mutex> lock(mutex);
                               if (last) periods.push_back(std::chrono::duration<double>(now - *last).count());
                               while (periods.size() > window) periods.pop_front();
                               last = now;
                               ++received;
                             });
  if (!s.container) return stop_requested() ? kExitOk : kExitFailure;
  auto next_report = after_seconds(1.0);
  uint64_t reported = 0;
  run_until(*s.container, flags.duration_s, [] { return false; }, [&] {
    if (SteadyClock::now() < next_report) return;
    next_report += std::chrono::seconds(1);
    std::lock_guard<std::mutex> lock(mutex);
    if (received == reported) {
      std::printf("no new messages\n");
    } else {
      const PeriodStats st = period_stats(periods);
      std::printf("average rate: %.3f\n\tmin: %.3fs max: %.3fs std dev: %.5fs window: %zu\n", st.rate_hz, st.min_s,
                  st.max_s, st.stddev_s, st.periods + 1);
    }
    std::fflush(stdout);
    reported = received;
  });
  return kExitOk;
}

}  // namespace

int cmd_topic(Args& args) {
  if (args.done()) throw UsageError("which topic command? (list, info, echo, hz)");
  const std::string what = args.next();
  install_stop_handlers(nullptr);
  if (what == "list") return topic_list(args);
  if (what == "info") return topic_info(args);
  if (what == "echo") return topic_echo(args);
  if (what == "hz") return topic_hz(args);
  throw UsageError("unknown topic command '" + what + "' (list, info, echo, hz)");
}

}  // namespace cornfusion::tools
