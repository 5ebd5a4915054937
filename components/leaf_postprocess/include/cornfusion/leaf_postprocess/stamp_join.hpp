// Pairs the messages of N input streams by exact header stamp, with bounded buffers and counted drops
// (LeafMerge, OverlapCheck: instances + depth + camera info of one camera frame). Plain C++, no runtime.
//
// Each stream keeps at most `max_pending` messages waiting for partners. When all streams hold the
// same stamp t, the callback gets that set, and everything older than t in any stream is dropped
// (counted as unmatched: its partners will not come, since every stream arrives in stamp order).
// A message older than the last emitted stamp is dropped on arrival (late); a second message with a
// pending stamp replaces the first (duplicate); a full buffer drops its oldest (overflow).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <tuple>
#include <utility>

namespace cornfusion::leaf_postprocess {

template <typename... Ts>
class ExactStampJoin {
 public:
  static constexpr std::size_t kStreams = sizeof...(Ts);
  using Callback = std::function<void(int64_t stamp_ns, const std::shared_ptr<const Ts>&...)>;

  struct Drops {
    std::array<uint64_t, kStreams> unmatched{};  ///< per stream
    std::array<uint64_t, kStreams> late{};
    std::array<uint64_t, kStreams> duplicate{};
    std::array<uint64_t, kStreams> overflow{};
  };

  /// @pre max_pending >= 1, callback callable.
  ExactStampJoin(std::size_t max_pending, Callback callback)
      : max_pending_(max_pending < 1 ? 1 : max_pending), callback_(std::move(callback)) {}

  /// Offers a message of stream I stamped `stamp_ns`; calls the callback if it completes a set.
  template <std::size_t I>
  void add(int64_t stamp_ns, std::shared_ptr<const std::tuple_element_t<I, std::tuple<Ts...>>> msg) {
    if (emitted_any_ && stamp_ns <= last_emitted_ns_) {
      ++drops_.late[I];
      return;
    }
    auto& q = std::get<I>(pending_);
    if (q.count(stamp_ns) > 0) ++drops_.duplicate[I];
    q[stamp_ns] = std::move(msg);
    while (q.size() > max_pending_) {
      q.erase(q.begin());
      ++drops_.overflow[I];
    }
    if (complete(stamp_ns, std::index_sequence_for<Ts...>{})) emit(stamp_ns, std::index_sequence_for<Ts...>{});
  }

  /// Changes the bound (buffers already longer shrink as their next message arrives). @pre max_pending >= 1.
  void set_max_pending(std::size_t max_pending) { max_pending_ = max_pending < 1 ? 1 : max_pending; }

  const Drops& drops() const noexcept { return drops_; }
  uint64_t matched() const noexcept { return matched_; }
  /// Messages waiting in stream I.
  template <std::size_t I>
  std::size_t pending() const {
    return std::get<I>(pending_).size();
  }

 private:
  template <std::size_t... Is>
  bool complete(int64_t t, std::index_sequence<Is...>) const {
    return (... && (std::get<Is>(pending_).count(t) > 0));
  }
  template <std::size_t... Is>
  void emit(int64_t t, std::index_sequence<Is...>) {
    std::tuple<std::shared_ptr<const Ts>...> set{std::get<Is>(pending_).at(t)...};
    (drop_through<Is>(t), ...);
    last_emitted_ns_ = t;
    emitted_any_ = true;
    ++matched_;
    std::apply([&](const auto&... m) { callback_(t, m...); }, set);
  }
  template <std::size_t I>
  void drop_through(int64_t t) {
    auto& q = std::get<I>(pending_);
    while (!q.empty() && q.begin()->first <= t) {
      if (q.begin()->first < t) ++drops_.unmatched[I];
      q.erase(q.begin());
    }
  }

  std::size_t max_pending_;
  Callback callback_;
  std::tuple<std::map<int64_t, std::shared_ptr<const Ts>>...> pending_;
  Drops drops_;
  uint64_t matched_ = 0;
  int64_t last_emitted_ns_ = 0;
  bool emitted_any_ = false;
};

}  // namespace cornfusion::leaf_postprocess
