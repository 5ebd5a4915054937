// Toy components for the runtime tests: a counting source, a relay that doubles, a recording sink.
// Header-only and linked directly (Container::add<T>), so tests and the peer process share them.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "cornfusion/runtime/component.hpp"
#include "sensor_msgs/msg/PointCloud2.h"
#include "std_msgs/msg/Header.h"

namespace cornfusion::test {

using runtime::Component;
using runtime::ComponentContext;
using runtime::ParamBinder;
using runtime::Qos;

inline Qos keep_all_reliable() {
  Qos q;
  q.history = Qos::History::kKeepAll;
  return q;
}

struct SourceParams {
  int count = 10;
  double period_s = 0.01;
  int wait_subscribers = 0;  ///< do not start before this many subscribers are matched
  int payload_bytes = 0;     ///< > 0: publish PointCloud2 with that many data bytes on "big"
  static void describe(ParamBinder<SourceParams>& p) {
    p.field("count", &SourceParams::count, "messages to publish").min(0);
    p.field("period_s", &SourceParams::period_s, "publish period [s]").min(1e-4);
    p.field("wait_subscribers", &SourceParams::wait_subscribers, "subscribers to wait for").min(0);
    p.field("payload_bytes", &SourceParams::payload_bytes, "PointCloud2 data size [bytes]").min(0);
  }
};

/// Publishes Header{stamp.sec = 1..count} on "out" (or big PointCloud2s on "big").
class Source : public Component {
 public:
  using Params = SourceParams;
  explicit Source(const ComponentContext& ctx) : Component(ctx), p_(params<SourceParams>()) {
    if (p_.payload_bytes > 0) {
      big_ = publisher<sensor_msgs::msg::PointCloud2>("big", keep_all_reliable());
    } else {
      out_ = publisher<std_msgs::msg::Header>("out", keep_all_reliable());
    }
    create_timer(p_.period_s, [this] { tick(); });
  }
  int sent() const { return sent_.load(); }

 private:
  void tick() {
    const std::size_t subs = big_.valid() ? big_.subscription_count() : out_.subscription_count();
    if (sent_ >= p_.count || subs < static_cast<std::size_t>(p_.wait_subscribers)) return;
    const int i = ++sent_;
    if (big_.valid()) {
      auto m = std::make_shared<sensor_msgs::msg::PointCloud2>();
      m->header().stamp().sec(i);
      m->width(static_cast<uint32_t>(p_.payload_bytes));
      m->height(1);
      m->point_step(1);
      m->row_step(static_cast<uint32_t>(p_.payload_bytes));
      m->data().resize(static_cast<std::size_t>(p_.payload_bytes));
      for (std::size_t k = 0; k < m->data().size(); ++k) m->data()[k] = static_cast<uint8_t>((k * 131 + i) & 0xFF);
      big_.publish(std::move(m));
    } else {
      auto m = std::make_shared<std_msgs::msg::Header>();
      m->stamp().sec(i);
      m->frame_id("seq");
      out_.publish(std::move(m));
    }
  }
  SourceParams p_;
  runtime::Publisher<std_msgs::msg::Header> out_;
  runtime::Publisher<sensor_msgs::msg::PointCloud2> big_;
  std::atomic<int> sent_{0};
};

/// Subscribes "in", publishes "out" with stamp.sec doubled.
class Relay : public Component {
 public:
  explicit Relay(const ComponentContext& ctx) : Component(ctx) {
    out_ = publisher<std_msgs::msg::Header>("out", keep_all_reliable());
    subscribe<std_msgs::msg::Header>("in", keep_all_reliable(), [this](std::shared_ptr<const std_msgs::msg::Header> m) {
      auto o = std::make_shared<std_msgs::msg::Header>(*m);
      o->stamp().sec(m->stamp().sec() * 2);
      out_.publish(std::move(o));
    });
  }

 private:
  runtime::Publisher<std_msgs::msg::Header> out_;
};

/// Records the stamp.sec (and the address) of every Header received on "in".
class Sink : public Component {
 public:
  explicit Sink(const ComponentContext& ctx) : Component(ctx) {
    subscribe<std_msgs::msg::Header>("in", keep_all_reliable(), [this](std::shared_ptr<const std_msgs::msg::Header> m) {
      std::lock_guard<std::mutex> lock(mutex_);
      secs_.push_back(m->stamp().sec());
      addresses_.push_back(m.get());
      last_ = m;
    });
  }
  std::vector<int32_t> secs() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return secs_;
  }
  std::vector<const void*> addresses() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return addresses_;
  }
  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return secs_.size();
  }

 private:
  mutable std::mutex mutex_;
  std::vector<int32_t> secs_;
  std::vector<const void*> addresses_;
  std::shared_ptr<const std_msgs::msg::Header> last_;  // keeps the last object alive for address checks
};

}  // namespace cornfusion::test
