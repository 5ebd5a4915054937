// Sensor synchronisation on stamps (DESIGN §5 step 2, paper 2.1): the LiDAR scan is the reference; it is
// paired with the camera frame nearest in time within a tolerance and with the IMU samples spanning the
// previous and the current reference. Pure logic on stamps: the payloads (messages) are opaque, the clock
// is passed in. The rules, in the order they apply (docs/algorithms/sync_projection.md):
//
//   Times      every stream's stamp plus its offset parameter (t' = t + offset); "reference time" t_r'.
//   Order      per stream, a stamp equal to the newest one is a duplicate, an older one out of order: both
//              dropped and counted. A stamp more than reset_jump_s older than the newest means time jumped
//              back: every buffer is cleared (counted time_reset) and the stamp accepted.
//   Camera     the buffered frame with the smallest |t_c' - t_r'| <= camera_tolerance_s; ties -> the earlier.
//              Pairings are monotone: a frame is used once, frames older than a used one are dropped
//              (camera_unused), and a frame arriving older than a paired one or more than the tolerance
//              before the last released reference is late (camera_late).
//   IMU        from the last sample at or before the previous reference t_p' to the first sample at or after
//              t_r', both included (so an integrator covers [t_p', t_r'] exactly). No previous reference
//              (start, reset): empty slice, kNoPrevious. Not reaching t_p' or t_r': kImuIncomplete.
//              Consecutive samples more than imu_max_gap_s apart: kImuGap.
//   Release    a reference is released when it is decided (a camera frame at or after t_r' and an IMU
//              sample at or after t_r' have arrived (the latter unless wait_for_imu is off): nothing nearer can
//              come) or when timeout_s of the clock
//              have passed since it arrived (kTimeout, with what there is: Autoware's fusion rule), or when
//              more than max_pending_references wait (the oldest goes, kTimeout). Strictly in stamp order.
//              No camera frame within the tolerance: kCameraMissing.
//   Bounds     camera frames, IMU samples: the oldest dropped beyond their maxima (counted *_overflow).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cornfusion/sync/sync_params.hpp"

namespace cornfusion::sync {

/// Bits of SyncedFrame::flags.
enum SyncFlag : uint32_t {
  kCameraMissing = 1u << 0,   ///< no complete camera frame within the tolerance
  kTimeout = 1u << 1,         ///< released by timeout or overflow, not because every input was decided
  kNoPrevious = 1u << 2,      ///< first reference (after start or a reset): no IMU interval
  kImuIncomplete = 1u << 3,   ///< the IMU slice does not reach back to t_p' or forward to t_r'
  kImuGap = 1u << 4,          ///< two consecutive slice samples further apart than imu_max_gap_s
};

/// "camera_missing|timeout" ("" for 0): the counter names of the set bits, joined by '|'.
std::string flags_to_string(uint32_t flags);

/// What happened to one added stamp.
enum class Admission {
  kAccepted,
  kDuplicate,   ///< equal to the stream's newest stamp: dropped
  kOutOfOrder,  ///< older than the stream's newest (by less than reset_jump_s): dropped
  kLate,        ///< camera frame that no pending or future reference can use: dropped
  kReset,       ///< time jumped back: buffers cleared, then accepted
};

/// "accepted", "duplicate", "out_of_order", "late", "reset".
const char* to_string(Admission a) noexcept;

/// Seconds -> nanoseconds, rounded.
inline int64_t to_ns(double s) { return static_cast<int64_t>(std::llround(s * 1e9)); }

/// One released reference with its partners. Stamps are the header stamps as received (no offsets).
template <typename Reference, typename Camera, typename Imu>
struct SyncedFrame {
  int64_t reference_stamp_ns = 0;
  Reference reference{};
  std::optional<int64_t> camera_stamp_ns;             ///< empty with kCameraMissing
  std::optional<Camera> camera;
  std::optional<int64_t> previous_reference_stamp_ns;  ///< empty with kNoPrevious
  std::vector<int64_t> imu_stamps_ns;                 ///< ascending
  std::vector<Imu> imu;                               ///< same order
  uint32_t flags = 0;                                 ///< SyncFlag bits
};

/// The synchroniser (rules in the file comment). Not thread-safe (a component's callbacks are exclusive).
template <typename Reference, typename Camera, typename Imu>
class Synchronizer {
 public:
  using Frame = SyncedFrame<Reference, Camera, Imu>;

  /// @throws std::invalid_argument as validate(params).
  explicit Synchronizer(const SyncParams& params) : p_(params) {
    validate(p_);
    tol_ns_ = to_ns(p_.camera_tolerance_s);
    off_lidar_ns_ = to_ns(p_.lidar_time_offset_s);
    off_camera_ns_ = to_ns(p_.camera_time_offset_s);
    off_imu_ns_ = to_ns(p_.imu_time_offset_s);
    timeout_ns_ = to_ns(p_.timeout_s);
    gap_ns_ = to_ns(p_.imu_max_gap_s);
    reset_ns_ = to_ns(p_.reset_jump_s);
  }

  /// A LiDAR scan stamped `stamp_ns`, arriving at clock time `now_ns`. An overflow releases the oldest
  /// pending reference at once (returned by the next poll()).
  Admission add_reference(int64_t stamp_ns, Reference ref, int64_t now_ns) {
    const Admission a = order(newest_ref_, stamp_ns, "reference");
    if (a != Admission::kAccepted && a != Admission::kReset) return a;
    newest_ref_ = stamp_ns;
    pending_.push_back(Pending{stamp_ns, stamp_ns + off_lidar_ns_, now_ns, std::move(ref)});
    while (pending_.size() > static_cast<std::size_t>(p_.max_pending_references)) {
      ++counters_["reference_overflow"];
      release_front(kTimeout);
    }
    return a;
  }

  /// A complete camera frame (depth + camera info + instances of one stamp).
  Admission add_camera(int64_t stamp_ns, Camera cam) {
    const Admission a = order(newest_camera_, stamp_ns, "camera");
    if (a != Admission::kAccepted && a != Admission::kReset) return a;
    newest_camera_ = stamp_ns;
    const int64_t t = stamp_ns + off_camera_ns_;
    if ((last_paired_camera_ && t <= *last_paired_camera_) || (last_released_ && t < *last_released_ - tol_ns_)) {
      ++counters_["camera_late"];
      return Admission::kLate;
    }
    cameras_.push_back(Stamped<Camera>{stamp_ns, t, std::move(cam)});
    while (cameras_.size() > static_cast<std::size_t>(p_.max_camera_frames)) {
      ++counters_["camera_overflow"];
      cameras_.pop_front();
    }
    return a;
  }

  /// One IMU sample.
  Admission add_imu(int64_t stamp_ns, Imu sample) {
    const Admission a = order(newest_imu_, stamp_ns, "imu");
    if (a != Admission::kAccepted && a != Admission::kReset) return a;
    newest_imu_ = stamp_ns;
    imu_.push_back(Stamped<Imu>{stamp_ns, stamp_ns + off_imu_ns_, std::move(sample)});
    while (imu_.size() > static_cast<std::size_t>(p_.max_imu_samples)) {
      ++counters_["imu_overflow"];
      imu_.pop_front();
    }
    return a;
  }

  /// Releases, in stamp order, every pending reference that is decided or has waited timeout_s at
  /// clock time `now_ns`, plus those released by overflow since the last call. Empty if none.
  std::vector<Frame> poll(int64_t now_ns) {
    while (!pending_.empty()) {
      const Pending& r = pending_.front();
      const bool camera_decided = newest_camera_ && *newest_camera_ + off_camera_ns_ >= r.t;
      const bool imu_decided = !p_.wait_for_imu || (newest_imu_ && *newest_imu_ + off_imu_ns_ >= r.t);
      if (camera_decided && imu_decided) {
        release_front(0);
      } else if (now_ns - r.arrival_ns >= timeout_ns_) {
        release_front(kTimeout);
      } else {
        break;
      }
    }
    std::vector<Frame> out;
    out.swap(ready_);
    return out;
  }

  /// Counter increments since the last call (stable names: "<stream>_duplicate", "<stream>_out_of_order",
  /// "camera_late", "camera_unused", "time_reset", "reset_dropped_references", "reference_overflow",
  /// "camera_overflow", "imu_overflow", and one per SyncFlag of a released frame: "camera_missing", ...).
  std::map<std::string, uint64_t> take_counters() {
    std::map<std::string, uint64_t> c;
    c.swap(counters_);
    return c;
  }

  std::size_t pending_references() const noexcept { return pending_.size(); }
  std::size_t camera_frames() const noexcept { return cameras_.size(); }
  std::size_t imu_samples() const noexcept { return imu_.size(); }

 private:
  struct Pending {
    int64_t stamp_ns;
    int64_t t;  // with offset
    int64_t arrival_ns;
    Reference ref;
  };
  template <typename T>
  struct Stamped {
    int64_t stamp_ns;
    int64_t t;  // with offset
    T payload;
  };

  Admission order(std::optional<int64_t>& newest, int64_t stamp_ns, const char* stream) {
    if (!newest) return Admission::kAccepted;
    if (stamp_ns == *newest) {
      ++counters_[std::string(stream) + "_duplicate"];
      return Admission::kDuplicate;
    }
    if (stamp_ns < *newest) {
      if (*newest - stamp_ns > reset_ns_) {
        reset();
        return Admission::kReset;
      }
      ++counters_[std::string(stream) + "_out_of_order"];
      return Admission::kOutOfOrder;
    }
    return Admission::kAccepted;
  }

  void reset() {
    ++counters_["time_reset"];
    if (!pending_.empty()) counters_["reset_dropped_references"] += pending_.size();
    pending_.clear();
    cameras_.clear();
    imu_.clear();
    newest_ref_.reset();
    newest_camera_.reset();
    newest_imu_.reset();
    last_released_.reset();
    last_released_stamp_.reset();
    last_paired_camera_.reset();
  }

  void release_front(uint32_t flags) {
    Pending r = std::move(pending_.front());
    pending_.pop_front();
    Frame f;
    f.reference_stamp_ns = r.stamp_ns;
    f.reference = std::move(r.ref);
    f.flags = flags;

    // Camera: nearest within the tolerance, ties -> earlier (strict < keeps the first of equals).
    std::optional<std::size_t> best;
    int64_t best_d = 0;
    for (std::size_t i = 0; i < cameras_.size(); ++i) {
      const int64_t d = cameras_[i].t >= r.t ? cameras_[i].t - r.t : r.t - cameras_[i].t;
      if (d <= tol_ns_ && (!best || d < best_d)) {
        best = i;
        best_d = d;
      }
    }
    if (best) {
      f.camera_stamp_ns = cameras_[*best].stamp_ns;
      f.camera = std::move(cameras_[*best].payload);
      last_paired_camera_ = cameras_[*best].t;
      if (*best > 0) counters_["camera_unused"] += *best;
      cameras_.erase(cameras_.begin(), cameras_.begin() + static_cast<std::ptrdiff_t>(*best) + 1);
    } else {
      f.flags |= kCameraMissing;
    }
    while (!cameras_.empty() && cameras_.front().t < r.t - tol_ns_) {
      ++counters_["camera_unused"];
      cameras_.pop_front();
    }

    // IMU slice [last sample <= t_p', first sample >= t_r'].
    if (!last_released_) {
      f.flags |= kNoPrevious;
    } else {
      f.previous_reference_stamp_ns = last_released_stamp_;
      const int64_t tp = *last_released_;
      std::size_t first = 0;
      bool reaches_back = false;
      for (std::size_t i = 0; i < imu_.size() && imu_[i].t <= tp; ++i) {
        first = i;
        reaches_back = true;
      }
      bool reaches_forward = false;
      std::size_t last = first;
      for (std::size_t i = first; i < imu_.size(); ++i) {
        last = i;
        if (imu_[i].t >= r.t) {
          reaches_forward = true;
          break;
        }
      }
      if (!imu_.empty()) {
        for (std::size_t i = first; i <= last; ++i) {
          if (i > first && imu_[i].t - imu_[i - 1].t > gap_ns_) f.flags |= kImuGap;
          f.imu_stamps_ns.push_back(imu_[i].stamp_ns);
          f.imu.push_back(imu_[i].payload);
        }
      }
      if (!reaches_back || !reaches_forward) f.flags |= kImuIncomplete;
    }
    // Keep the last sample at or before t_r': the next slice starts there.
    while (imu_.size() >= 2 && imu_[1].t <= r.t) imu_.pop_front();

    last_released_ = r.t;
    last_released_stamp_ = r.stamp_ns;
    for (uint32_t bit = 1; bit <= kImuGap; bit <<= 1) {
      if (f.flags & bit) ++counters_[flags_to_string(bit)];
    }
    ready_.push_back(std::move(f));
  }

  SyncParams p_;
  int64_t tol_ns_ = 0, off_lidar_ns_ = 0, off_camera_ns_ = 0, off_imu_ns_ = 0, timeout_ns_ = 0, gap_ns_ = 0,
          reset_ns_ = 0;
  std::deque<Pending> pending_;
  std::deque<Stamped<Camera>> cameras_;
  std::deque<Stamped<Imu>> imu_;
  std::optional<int64_t> newest_ref_, newest_camera_, newest_imu_;  // raw stamps
  std::optional<int64_t> last_released_;                          // with offset
  std::optional<int64_t> last_released_stamp_;                    // raw
  std::optional<int64_t> last_paired_camera_;                     // with offset
  std::vector<Frame> ready_;
  std::map<std::string, uint64_t> counters_;
};

}  // namespace cornfusion::sync
