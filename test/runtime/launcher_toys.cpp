// Toy components for the launcher and CLI tests, as a component library (lib/components), so
// `corn` finds them like real stages: a ticker, a counting sink, a crasher, a thrower.
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/component.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "std_msgs/msg/Header.h"

namespace launcher_toys {

using cornfusion::runtime::Component;
using cornfusion::runtime::ComponentContext;
using cornfusion::runtime::ParamBinder;
using cornfusion::runtime::Publisher;
using cornfusion::runtime::Qos;

struct TickerParams {
  double period_s = 0.05;
  std::string frame_id = "tick";
  static void describe(ParamBinder<TickerParams>& p) {
    p.field("period_s", &TickerParams::period_s, "publish period [s]").range(1e-3, 10.0);
    p.field("frame_id", &TickerParams::frame_id, "frame_id of every header");
  }
};

/// Publishes std_msgs/Header on "out" every period_s, stamped with the clock.
class Ticker : public Component {
 public:
  using Params = TickerParams;
  explicit Ticker(const ComponentContext& ctx) : Component(ctx), p_(params<TickerParams>()) {
    out_ = publisher<std_msgs::msg::Header>("out");
    create_timer(p_.period_s, [this] {
      std_msgs::msg::Header h;
      h.stamp(cornfusion::common::from_nanoseconds(now()));
      h.frame_id(p_.frame_id);
      out_.publish(std::move(h));
    });
    logger().info("ticking on " + out_.topic());
  }

 private:
  TickerParams p_;
  Publisher<std_msgs::msg::Header> out_;
};

struct SinkParams {
  int report_every = 0;
  static void describe(ParamBinder<SinkParams>& p) {
    p.field("report_every", &SinkParams::report_every, "log 'received N' every N messages (0 = never)").min(0);
  }
};

/// Subscribes to std_msgs/Header on "in" and counts ("received").
class Sink : public Component {
 public:
  using Params = SinkParams;
  explicit Sink(const ComponentContext& ctx) : Component(ctx), p_(params<SinkParams>()) {
    subscribe<std_msgs::msg::Header>("in", Qos::reliable(), [this](std::shared_ptr<const std_msgs::msg::Header>) {
      ++received_;
      count("received");
      if (p_.report_every > 0 && received_ % static_cast<uint64_t>(p_.report_every) == 0) {
        logger().info("received " + std::to_string(received_));
      }
    });
  }

 private:
  SinkParams p_;
  uint64_t received_ = 0;
};

struct CrasherParams {
  double after_s = 0.2;
  std::string mode = "exit";
  int exit_code = 3;
  static void describe(ParamBinder<CrasherParams>& p) {
    p.field("after_s", &CrasherParams::after_s, "how long after start it crashes [s]").range(1e-3, 3600.0);
    p.field("mode", &CrasherParams::mode, "exit: _Exit(exit_code); abort: SIGABRT").choices({"exit", "abort"});
    p.field("exit_code", &CrasherParams::exit_code, "the exit code of mode exit").range(1, 255);
  }
};

/// Ends its process after_s after the container starts, without any cleanup.
class Crasher : public Component {
 public:
  using Params = CrasherParams;
  explicit Crasher(const ComponentContext& ctx) : Component(ctx), p_(params<CrasherParams>()) {
    create_timer(p_.after_s, [this] {
      logger().warn("crashing (" + p_.mode + ")");
      if (p_.mode == "abort") std::abort();
      std::_Exit(p_.exit_code);
    });
  }

 private:
  CrasherParams p_;
};

struct ThrowerParams {
  double after_s = 0.2;
  static void describe(ParamBinder<ThrowerParams>& p) {
    p.field("after_s", &ThrowerParams::after_s, "period of the throwing timer [s]").range(1e-3, 3600.0);
  }
};

/// Its timer callback throws: what happens next is the launch file's on_exception policy.
class Thrower : public Component {
 public:
  using Params = ThrowerParams;
  explicit Thrower(const ComponentContext& ctx) : Component(ctx) {
    create_timer(params<ThrowerParams>().after_s, [] { throw std::runtime_error("thrower: deliberate failure"); });
  }
};

}  // namespace launcher_toys

CORNFUSION_REGISTER_COMPONENT(launcher_toys::Ticker)
CORNFUSION_REGISTER_COMPONENT(launcher_toys::Sink)
CORNFUSION_REGISTER_COMPONENT(launcher_toys::Crasher)
CORNFUSION_REGISTER_COMPONENT(launcher_toys::Thrower)
