// Joins the parts of one frame that arrive on separate topics with the same header stamp (depth image,
// camera info, instances ...), bounded. Pure logic on stamps; the parts are the caller's.
//
// Rules: a part is stored in the partial frame of its stamp; the frame is returned (and forgotten) as soon as
// it is complete. Then every older partial frame is dropped as incomplete: each topic delivers in stamp order,
// so a part that has not come for an older stamp never will (e.g. the segmenter skipped that image). A part
// at or before the last completed stamp is late (dropped), unless it is more than reset_jump_ns older: time
// jumped back, everything is forgotten and the part accepted. A part already present for its stamp is a
// duplicate (the first is kept). Beyond max_partial partial frames the oldest is dropped as incomplete.
#pragma once

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <map>
#include <optional>
#include <string>
#include <utility>

namespace cornfusion::sync {

/// `Frame`: default-constructible, with `bool complete() const`.
template <typename Frame>
class StampJoiner {
 public:
  /// @pre max_partial >= 1, reset_jump_ns > 0.
  StampJoiner(std::size_t max_partial, int64_t reset_jump_ns) : max_partial_(max_partial), reset_ns_(reset_jump_ns) {}

  /// Stores one part of the frame stamped `stamp_ns`: `store(frame)` sets it and returns false if the
  /// frame already had that part (a duplicate: `store` must then leave the frame as it was).
  /// @return the frame with its stamp when this part completed it, else nullopt.
  template <typename Store>
  std::optional<std::pair<int64_t, Frame>> add(int64_t stamp_ns, Store&& store) {
    if (last_complete_ && stamp_ns <= *last_complete_) {
      if (*last_complete_ - stamp_ns > reset_ns_) {
        ++counters_["time_reset"];
        if (!partial_.empty()) counters_["incomplete"] += partial_.size();
        partial_.clear();
        last_complete_.reset();
      } else {
        ++counters_["late_part"];
        return std::nullopt;
      }
    }
    auto it = partial_.try_emplace(stamp_ns).first;
    if (!store(it->second)) {
      ++counters_["duplicate_part"];
      return std::nullopt;
    }
    if (it->second.complete()) {
      std::pair<int64_t, Frame> done{stamp_ns, std::move(it->second)};
      const auto older = static_cast<uint64_t>(std::distance(partial_.begin(), it));
      if (older > 0) counters_["incomplete"] += older;
      partial_.erase(partial_.begin(), std::next(it));
      last_complete_ = stamp_ns;
      return done;
    }
    while (partial_.size() > max_partial_) {
      ++counters_["incomplete"];
      partial_.erase(partial_.begin());
    }
    return std::nullopt;
  }

  /// Counter increments since the last call: "incomplete", "late_part", "duplicate_part", "time_reset".
  std::map<std::string, uint64_t> take_counters() {
    std::map<std::string, uint64_t> c;
    c.swap(counters_);
    return c;
  }

  std::size_t partial_frames() const noexcept { return partial_.size(); }

 private:
  std::size_t max_partial_;
  int64_t reset_ns_;
  std::map<int64_t, Frame> partial_;
  std::optional<int64_t> last_complete_;
  std::map<std::string, uint64_t> counters_;
};

}  // namespace cornfusion::sync
