// Executor and component behaviour: exclusivity per component, parallelism across components,
// timer order, drain vs drop at shutdown, exception isolation and policies, parameters.
#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <mutex>
#include <thread>

#include "../../runtime/src/executor.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "corn_msgs/msg/StageDiagnostics.h"
#include "rosgraph_msgs/msg/Clock.h"
#include "toys.hpp"

namespace cornfusion::test {
namespace {

using namespace std::chrono_literals;
using runtime::ComponentOptions;
using runtime::Container;
using runtime::ContainerOptions;
using runtime::detail::Executor;

ContainerOptions local(std::size_t threads = 1) {
  ContainerOptions o;
  o.dds.enabled = false;
  o.threads = threads;
  o.diagnostics_period_s = 0.0;
  return o;
}

ComponentOptions named(const std::string& name) {
  ComponentOptions o;
  o.name = name;
  return o;
}

TEST(Executor, ExclusiveGroupRunsOneAtATimeInOrder) {
  Executor ex(4);
  auto g = ex.create_group("g", /*reentrant=*/false);
  std::atomic<int> inside{0}, max_inside{0};
  std::vector<int> order;
  for (int i = 0; i < 200; ++i) {
    g->post([&, i] {
      const int now = ++inside;
      max_inside = std::max(max_inside.load(), now);
      order.push_back(i);  // safe only because the group is exclusive
      std::this_thread::sleep_for(50us);
      --inside;
    });
  }
  ex.start();
  ASSERT_TRUE(Container::wait_for([&] { return ex.executed() == 200; }, 10s));
  ex.stop(false);
  EXPECT_EQ(max_inside.load(), 1);
  for (int i = 0; i < 200; ++i) ASSERT_EQ(order[static_cast<std::size_t>(i)], i);
}

TEST(Executor, DifferentGroupsRunInParallel) {
  Executor ex(2);
  auto a = ex.create_group("a", false);
  auto b = ex.create_group("b", false);
  std::atomic<int> inside{0}, max_inside{0};
  std::atomic<bool> release{false};
  auto work = [&] {
    max_inside = std::max(max_inside.load(), ++inside);
    Container::wait_for([&] { return release.load() || inside.load() == 2; }, 2s);
    --inside;
  };
  a->post(work);
  b->post(work);
  ex.start();
  ASSERT_TRUE(Container::wait_for([&] { return ex.executed() == 2; }, 5s));
  release = true;
  ex.stop(false);
  EXPECT_EQ(max_inside.load(), 2);
}

TEST(Executor, ReentrantGroupMayRunConcurrently) {
  Executor ex(2);
  auto g = ex.create_group("g", /*reentrant=*/true);
  std::atomic<int> inside{0}, max_inside{0};
  for (int i = 0; i < 2; ++i) {
    g->post([&] {
      max_inside = std::max(max_inside.load(), ++inside);
      Container::wait_for([&] { return inside.load() == 2; }, 2s);
      --inside;
    });
  }
  ex.start();
  ASSERT_TRUE(Container::wait_for([&] { return ex.executed() == 2; }, 5s));
  ex.stop(false);
  EXPECT_EQ(max_inside.load(), 2);
}

TEST(Executor, StopDrainsOrDropsDeterministically) {
  for (const bool drain : {true, false}) {
    Executor ex(1);
    auto g = ex.create_group("g", false);
    std::atomic<int> ran{0};
    std::atomic<bool> gate{false};
    std::atomic<bool> first_running{false};
    g->post([&] {
      first_running = true;
      Container::wait_for([&] { return gate.load(); }, 5s);
      ++ran;
    });
    for (int i = 0; i < 9; ++i) g->post([&] { ++ran; });
    ex.start();
    // The first item must be running (not just queued) before stop, or "drop" would drop it too.
    ASSERT_TRUE(Container::wait_for([&] { return first_running.load(); }, 5s));
    ASSERT_EQ(ran.load(), 0);
    std::thread stopper([&] { ex.stop(drain); });
    Container::wait_for([&] { return ex.stopped(); }, 1s);
    EXPECT_FALSE(g->post([&] { ++ran; })) << "no work is accepted after stop";
    gate = true;
    stopper.join();
    if (drain) {
      EXPECT_EQ(ran.load(), 10) << "drain runs everything queued before stop";
      EXPECT_EQ(ex.dropped(), 1u);
    } else {
      EXPECT_EQ(ran.load(), 1) << "drop: only the item already running finishes";
      EXPECT_EQ(ex.dropped(), 10u);
    }
  }
}

class Ticker : public runtime::Component {
 public:
  explicit Ticker(const runtime::ComponentContext& ctx) : Component(ctx) {
    create_timer(0.002, [this] { append('a'); });
    create_timer(0.005, [this] { append('b'); });
  }
  void append(char c) {
    std::lock_guard<std::mutex> lock(mutex_);
    log_.push_back(c);
  }
  std::string log() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return log_;
  }

 private:
  mutable std::mutex mutex_;
  std::string log_;
};

class ClockDriver : public runtime::Component {
 public:
  explicit ClockDriver(const runtime::ComponentContext& ctx) : Component(ctx) {
    pub_ = publisher<rosgraph_msgs::msg::Clock>("/clock");
  }
  void set_ms(int64_t ms) {
    rosgraph_msgs::msg::Clock c;
    c.clock().sec(static_cast<int32_t>(ms / 1000));
    c.clock().nanosec(static_cast<uint32_t>((ms % 1000) * 1000000));
    pub_.publish(std::move(c));
  }

 private:
  runtime::Publisher<rosgraph_msgs::msg::Clock> pub_;
};

TEST(Timers, FireInDeadlineOrderOnSimTime) {
  // Sim time stepped 1 ms at a time; after each step wait until the due callbacks ran. The log
  // must be exactly the deadline order of a 2 ms and a 5 ms timer (ties: creation order).
  ContainerOptions o = local(2);
  o.use_sim_time = true;
  Container c(o);
  auto& clock = c.add<ClockDriver>(named("clock"));
  auto& ticker = c.add<Ticker>(named("ticker"));
  c.start();
  std::string expected;
  for (int64_t ms = 1; ms <= 40; ++ms) {
    if (ms % 2 == 0) expected += 'a';
    if (ms % 5 == 0) expected += 'b';
    clock.set_ms(ms);
    ASSERT_TRUE(Container::wait_for([&] { return ticker.log().size() >= expected.size(); }, 5s))
        << "at " << ms << " ms: " << ticker.log();
  }
  c.shutdown(false);
  EXPECT_EQ(ticker.log(), expected);
  EXPECT_EQ(c.clock().now(), 40'000'000);
}

class Thrower : public runtime::Component {
 public:
  explicit Thrower(const runtime::ComponentContext& ctx) : Component(ctx) {
    subscribe<std_msgs::msg::Header>("/in", keep_all_reliable(), [this](std::shared_ptr<const std_msgs::msg::Header>) {
      ++calls;
      throw std::runtime_error("stage bug");
    });
  }
  std::atomic<int> calls{0};
};

class Feeder : public runtime::Component {
 public:
  explicit Feeder(const runtime::ComponentContext& ctx) : Component(ctx) {
    pub = publisher<std_msgs::msg::Header>("/in", keep_all_reliable());
  }
  runtime::Publisher<std_msgs::msg::Header> pub;
};

class Survivor : public runtime::Component {
 public:
  explicit Survivor(const runtime::ComponentContext& ctx) : Component(ctx) {
    subscribe<std_msgs::msg::Header>("/in", keep_all_reliable(), [this](std::shared_ptr<const std_msgs::msg::Header>) { ++calls; });
  }
  std::atomic<int> calls{0};
};

TEST(ExceptionPolicy, ContinueLogsCountsAndGoesOn) {
  Container c(local(2));
  auto& feeder = c.add<Feeder>(named("feeder"));
  auto& thrower = c.add<Thrower>(named("thrower"));
  auto& survivor = c.add<Survivor>(named("survivor"));
  c.start();
  for (int i = 0; i < 5; ++i) feeder.pub.publish(std_msgs::msg::Header());
  ASSERT_TRUE(Container::wait_for([&] { return thrower.calls == 5 && survivor.calls == 5; }, 5s));
  EXPECT_EQ(thrower.counters().at("callback_exceptions"), 5u);
  EXPECT_EQ(c.counters().callback_exceptions, 5u);
  EXPECT_EQ(c.exit_code(), 0);
}

TEST(ExceptionPolicy, StopComponentDropsItsFurtherCallbacks) {
  Container c(local(2));
  auto& feeder = c.add<Feeder>(named("feeder"));
  auto o = named("thrower");
  o.on_exception = runtime::ExceptionPolicy::kStopComponent;
  auto& thrower = c.add<Thrower>(o);
  auto& survivor = c.add<Survivor>(named("survivor"));
  c.start();
  for (int i = 0; i < 5; ++i) feeder.pub.publish(std_msgs::msg::Header());
  ASSERT_TRUE(Container::wait_for([&] { return survivor.calls == 5; }, 5s));
  c.shutdown(true);
  EXPECT_EQ(thrower.calls.load(), 1);
  EXPECT_EQ(survivor.calls.load(), 5);
}

TEST(ExceptionPolicy, ExitProcessRequestsShutdownWithNonZeroCode) {
  Container c(local(1));
  auto& feeder = c.add<Feeder>(named("feeder"));
  auto o = named("thrower");
  o.on_exception = runtime::ExceptionPolicy::kExitProcess;
  c.add<Thrower>(o);
  feeder.pub.publish(std_msgs::msg::Header());  // queued; runs (and throws) once spin starts
  std::thread spinner([&] { c.spin(); });
  spinner.join();  // spin returns because the component asked the process to exit
  EXPECT_NE(c.exit_code(), 0);
}

TEST(Subscription, KeepLastQueueDropsOldestAndCounts) {
  Container c(local(1));
  auto& feeder = c.add<Feeder>(named("feeder"));
  class SlowSink : public runtime::Component {
   public:
    explicit SlowSink(const runtime::ComponentContext& ctx) : Component(ctx) {
      runtime::Qos q;
      q.depth = 3;
      subscribe<std_msgs::msg::Header>("/in", q, [this](std::shared_ptr<const std_msgs::msg::Header> m) {
        secs.push_back(m->stamp().sec());
      });
    }
    std::vector<int32_t> secs;
  };
  auto& sink = c.add<SlowSink>(named("slow"));
  for (int i = 1; i <= 10; ++i) {  // executor not started yet: everything queues
    std_msgs::msg::Header h;
    h.stamp().sec(i);
    feeder.pub.publish(std::move(h));
  }
  c.start();
  ASSERT_TRUE(Container::wait_for([&] { return c.counters().queue_drops == 7; }, 5s));
  c.shutdown(true);
  EXPECT_EQ(sink.secs, (std::vector<int32_t>{8, 9, 10}));
  EXPECT_EQ(sink.counters().at("dropped"), 7u);
}

class Busy : public runtime::Component {
 public:
  explicit Busy(const runtime::ComponentContext& ctx) : Component(ctx) {
    subscribe<std_msgs::msg::Header>("/in", keep_all_reliable(), [this](std::shared_ptr<const std_msgs::msg::Header>) {
      std::this_thread::sleep_for(5ms);  // a known lower bound of the callback's wall time
      ++calls;
    });
  }
  std::atomic<int> calls{0};
};

class DiagnosticsCollector : public runtime::Component {
 public:
  explicit DiagnosticsCollector(const runtime::ComponentContext& ctx) : Component(ctx) {
    subscribe<corn_msgs::msg::StageDiagnostics>(
        "/diagnostics/stages", keep_all_reliable(), [this](std::shared_ptr<const corn_msgs::msg::StageDiagnostics> m) {
          std::lock_guard<std::mutex> lock(mutex);
          last[m->stage()] = *m;
        });
  }
  std::mutex mutex;
  std::map<std::string, corn_msgs::msg::StageDiagnostics> last;
};

TEST(Diagnostics, CallbackWallTimeIsMeasuredAndPublished) {
  ContainerOptions o = local(2);
  o.diagnostics_period_s = 0.02;
  Container c(o);
  auto& feeder = c.add<Feeder>(named("feeder"));
  auto& busy = c.add<Busy>(named("busy"));
  auto& collector = c.add<DiagnosticsCollector>(named("collector"));
  c.start();
  for (int i = 0; i < 3; ++i) feeder.pub.publish(std_msgs::msg::Header());
  ASSERT_TRUE(Container::wait_for([&] { return busy.calls == 3; }, 5s));
  const runtime::CallbackStats s = c.callback_stats().at("/busy");
  EXPECT_EQ(s.callbacks, 3u);
  EXPECT_GE(s.mean_ms, 5.0);
  EXPECT_GE(s.max_ms, s.mean_ms);
  EXPECT_GE(s.total_ms, 15.0);
  EXPECT_NEAR(s.total_ms, 3.0 * s.mean_ms, 1e-9);
  EXPECT_EQ(c.callback_stats().at("/feeder").callbacks, 0u);  // publishes from outside: no callback of its own
  ASSERT_TRUE(Container::wait_for(
      [&] {
        std::lock_guard<std::mutex> lock(collector.mutex);
        const auto it = collector.last.find("/busy");
        return it != collector.last.end() && it->second.latency_max_ms() >= 5.0;
      },
      5s));
  c.shutdown();  // no collector callback runs after this: its map can be read without racing
  const auto& d = collector.last.at("/busy");
  EXPECT_GE(d.latency_mean_ms(), 5.0);
  EXPECT_GE(d.latency_last_ms(), 5.0);
}

struct ParamsUnderTest {
  double rate_hz = 10.0;
  int64_t count = 3;
  std::string mode = "fused";
  std::vector<double> weights = {0.5, 0.5};
  bool verbose = false;
  static void describe(runtime::ParamBinder<ParamsUnderTest>& p) {
    p.field("rate_hz", &ParamsUnderTest::rate_hz, "rate [Hz]").range(0.1, 100.0);
    p.field("count", &ParamsUnderTest::count, "how many").min(0);
    p.field("mode", &ParamsUnderTest::mode, "which").choices({"fused", "lidar", "depth"});
    p.field("weights", &ParamsUnderTest::weights, "weights").range(0.0, 1.0);
    p.field("verbose", &ParamsUnderTest::verbose, "log more");
  }
};

TEST(Parameters, SchemaListsDeclarationsWithDefaults) {
  const runtime::ParamBinder<ParamsUnderTest> binder;
  const auto& s = binder.schema();
  ASSERT_EQ(s.params().size(), 5u);
  EXPECT_EQ(s.find("rate_hz")->type, runtime::ParamType::kDouble);
  EXPECT_EQ(std::get<double>(s.find("rate_hz")->default_value), 10.0);
  EXPECT_EQ(s.find("weights")->type, runtime::ParamType::kDoubleList);
  EXPECT_NE(s.to_text().find("mode (string, default \"fused\") fused | lidar | depth: which"), std::string::npos)
      << s.to_text();
  EXPECT_NE(s.to_markdown().find("| `rate_hz` | double | `10` | [0.1, 100] | rate [Hz] |"), std::string::npos)
      << s.to_markdown();
  // Choices in a Markdown table are separated by commas: a | would start a new cell.
  EXPECT_NE(s.to_markdown().find("| fused, lidar, depth | which"), std::string::npos) << s.to_markdown();
}

TEST(Parameters, BuildAppliesValuesAndRejectsBadOnes) {
  const runtime::ParamBinder<ParamsUnderTest> binder;
  const auto p = binder.build({{"rate_hz", 20.0}, {"mode", std::string("lidar")}, {"verbose", true}});
  EXPECT_EQ(p.rate_hz, 20.0);
  EXPECT_EQ(p.mode, "lidar");
  EXPECT_TRUE(p.verbose);
  EXPECT_EQ(p.count, 3);
  EXPECT_THROW(binder.build({{"rate", 1.0}}), std::invalid_argument);
  EXPECT_THROW(binder.build({{"rate_hz", 1000.0}}), std::invalid_argument);
  EXPECT_THROW(binder.build({{"rate_hz", int64_t{5}}}), std::invalid_argument);
  EXPECT_THROW(binder.build({{"mode", std::string("both")}}), std::invalid_argument);
  EXPECT_THROW(binder.build({{"weights", std::vector<double>{0.5, 1.5}}}), std::invalid_argument);
}

TEST(Registry, ContainerRejectsUnknownClassListingTheAvailable) {
  Container c(local());
  try {
    c.add("no::SuchComponent", named("x"));
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown component class 'no::SuchComponent'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("available"), std::string::npos);
  }
}

TEST(Component, RelativeNamesResolveInNamespaceThenRemap) {
  Container c(local());
  class Probe : public runtime::Component {
   public:
    explicit Probe(const runtime::ComponentContext& ctx) : Component(ctx) {}
    using Component::resolve_topic;
  };
  ComponentOptions o = named("probe");
  o.ns = "/robot1";
  o.remaps = {{"/robot1/points", "/lidar/points"}};
  auto& p = c.add<Probe>(o);
  EXPECT_EQ(p.name(), "/robot1/probe");
  EXPECT_EQ(p.resolve_topic("image"), "/robot1/image");
  EXPECT_EQ(p.resolve_topic("points"), "/lidar/points");
  EXPECT_EQ(p.resolve_topic("/abs/x"), "/abs/x");
  EXPECT_EQ(p.resolve_topic("~/debug"), "/robot1/probe/debug");
  EXPECT_THROW(p.resolve_topic("bad name"), std::invalid_argument);
}

}  // namespace
}  // namespace cornfusion::test
