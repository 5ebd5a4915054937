// The synchronisation rules (components/sync/include/cornfusion/sync/synchronizer.hpp, stamp_joiner.hpp),
// one test per rule. Stamps in milliseconds for readability (ms() converts); payloads are ints.
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "cornfusion/sync/stamp_joiner.hpp"
#include "cornfusion/sync/synchronizer.hpp"

namespace {

using cornfusion::sync::Admission;
using cornfusion::sync::StampJoiner;
using cornfusion::sync::SyncParams;
namespace cs = cornfusion::sync;
using Sync = cs::Synchronizer<int, int, int>;

constexpr int64_t ms(double v) { return static_cast<int64_t>(v * 1e6); }

SyncParams params() {
  SyncParams p;
  p.camera_tolerance_s = 0.02;
  p.timeout_s = 0.2;
  p.imu_max_gap_s = 0.015;
  return p;
}

/// IMU samples every 5 ms over [from, to] ms.
void imu_grid(Sync& s, int from_ms, int to_ms) {
  for (int t = from_ms; t <= to_ms; t += 5) s.add_imu(ms(t), t);
}

TEST(Synchronizer, PairsTheNearestCameraFrameWithinTolerance) {
  Sync s(params());
  for (int t : {0, 33, 66, 100}) s.add_camera(ms(t), t);
  imu_grid(s, 0, 100);
  s.add_reference(ms(40), 1, 0);
  const auto out = s.poll(0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].reference_stamp_ns, ms(40));
  EXPECT_EQ(out[0].reference, 1);
  ASSERT_TRUE(out[0].camera_stamp_ns.has_value());
  EXPECT_EQ(*out[0].camera_stamp_ns, ms(33));
  EXPECT_EQ(*out[0].camera, 33);
  EXPECT_EQ(out[0].flags & ~uint32_t{cs::kNoPrevious}, 0u);
}

TEST(Synchronizer, TieBetweenTwoFramesChoosesTheEarlier) {
  Sync s(params());
  s.add_camera(ms(30), 30);
  s.add_camera(ms(50), 50);
  imu_grid(s, 0, 60);
  s.add_reference(ms(40), 1, 0);
  const auto out = s.poll(0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(*out[0].camera, 30);
}

TEST(Synchronizer, NoFrameWithinToleranceIsFlaggedCameraMissing) {
  auto p = params();
  p.camera_tolerance_s = 0.005;
  Sync s(p);
  s.add_camera(ms(0), 0);
  s.add_camera(ms(100), 100);
  imu_grid(s, 0, 100);
  s.add_reference(ms(50), 1, 0);
  const auto out = s.poll(0);
  ASSERT_EQ(out.size(), 1u);  // decided (a frame after the reference exists): no timeout needed
  EXPECT_FALSE(out[0].camera.has_value());
  EXPECT_TRUE(out[0].flags & cs::kCameraMissing);
  EXPECT_FALSE(out[0].flags & cs::kTimeout);
  EXPECT_EQ(s.take_counters()["camera_missing"], 1u);
}

TEST(Synchronizer, WaitsUntilNothingNearerCanCome) {
  Sync s(params());
  s.add_camera(ms(40), 40);
  imu_grid(s, 0, 60);
  s.add_reference(ms(50), 1, 0);
  EXPECT_TRUE(s.poll(ms(10)).empty());  // a frame at 50..60 could still come
  s.add_camera(ms(73), 73);
  const auto out = s.poll(ms(20));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(*out[0].camera, 40);
  EXPECT_FALSE(out[0].flags & cs::kTimeout);
}

TEST(Synchronizer, TimeoutPublishesWhatItHasFlagged) {
  Sync s(params());
  s.add_camera(ms(45), 45);
  imu_grid(s, 0, 40);  // no IMU sample at or after the reference yet
  s.add_reference(ms(50), 1, ms(1000));
  EXPECT_TRUE(s.poll(ms(1199)).empty());
  const auto out = s.poll(ms(1200));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(*out[0].camera, 45);
  EXPECT_TRUE(out[0].flags & cs::kTimeout);
  EXPECT_EQ(s.take_counters()["timeout"], 1u);
}

TEST(Synchronizer, WithoutWaitingForTheImuACameraFrameDecides) {
  auto p = params();
  p.wait_for_imu = false;
  Sync s(p);
  s.add_camera(ms(50), 50);
  s.add_reference(ms(50), 1, 0);
  const auto out = s.poll(0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_FALSE(out[0].flags & cs::kTimeout);
  EXPECT_EQ(*out[0].camera, 50);
}

TEST(Synchronizer, TimeoutWithoutAnyCameraFrameIsMissingAndTimeout) {
  Sync s(params());
  imu_grid(s, 0, 100);
  s.add_reference(ms(50), 1, 0);
  const auto out = s.poll(ms(200));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].flags & cs::kCameraMissing);
  EXPECT_TRUE(out[0].flags & cs::kTimeout);
}

TEST(Synchronizer, DuplicatesAreDroppedAndCounted) {
  Sync s(params());
  EXPECT_EQ(s.add_reference(ms(50), 1, 0), Admission::kAccepted);
  EXPECT_EQ(s.add_reference(ms(50), 2, 0), Admission::kDuplicate);
  EXPECT_EQ(s.add_camera(ms(40), 40), Admission::kAccepted);
  EXPECT_EQ(s.add_camera(ms(40), 41), Admission::kDuplicate);
  EXPECT_EQ(s.add_imu(ms(45), 45), Admission::kAccepted);
  EXPECT_EQ(s.add_imu(ms(45), 46), Admission::kDuplicate);
  EXPECT_EQ(s.pending_references(), 1u);
  EXPECT_EQ(s.camera_frames(), 1u);
  EXPECT_EQ(s.imu_samples(), 1u);
  auto c = s.take_counters();
  EXPECT_EQ(c["reference_duplicate"], 1u);
  EXPECT_EQ(c["camera_duplicate"], 1u);
  EXPECT_EQ(c["imu_duplicate"], 1u);
  EXPECT_TRUE(s.take_counters().empty());  // increments are taken once
}

TEST(Synchronizer, BackwardsStampsAreDroppedAndCounted) {
  Sync s(params());
  s.add_reference(ms(100), 1, 0);
  EXPECT_EQ(s.add_reference(ms(90), 2, 0), Admission::kOutOfOrder);
  s.add_camera(ms(100), 100);
  EXPECT_EQ(s.add_camera(ms(66), 66), Admission::kOutOfOrder);
  s.add_imu(ms(100), 100);
  EXPECT_EQ(s.add_imu(ms(95), 95), Admission::kOutOfOrder);
  auto c = s.take_counters();
  EXPECT_EQ(c["reference_out_of_order"], 1u);
  EXPECT_EQ(c["camera_out_of_order"], 1u);
  EXPECT_EQ(c["imu_out_of_order"], 1u);
  EXPECT_EQ(s.pending_references(), 1u);
}

TEST(Synchronizer, ALargeJumpBackResetsEveryBuffer) {
  Sync s(params());
  s.add_camera(ms(5000), 1);
  imu_grid(s, 4900, 5000);
  s.add_reference(ms(5000), 1, 0);
  EXPECT_EQ(s.add_reference(ms(100), 2, 0), Admission::kReset);  // 4.9 s back > reset_jump_s
  EXPECT_EQ(s.camera_frames(), 0u);
  EXPECT_EQ(s.imu_samples(), 0u);
  EXPECT_EQ(s.pending_references(), 1u);  // the new one
  auto c = s.take_counters();
  EXPECT_EQ(c["time_reset"], 1u);
  EXPECT_EQ(c["reset_dropped_references"], 1u);
  // The new timeline works, and its first reference has no previous one.
  s.add_camera(ms(100), 100);
  s.add_imu(ms(100), 100);
  const auto out = s.poll(0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].reference, 2);
  EXPECT_TRUE(out[0].flags & cs::kNoPrevious);
}

TEST(Synchronizer, FirstReferenceHasNoImuInterval) {
  Sync s(params());
  s.add_camera(ms(100), 100);
  imu_grid(s, 0, 100);
  s.add_reference(ms(100), 1, 0);
  const auto out = s.poll(0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].flags & cs::kNoPrevious);
  EXPECT_FALSE(out[0].previous_reference_stamp_ns.has_value());
  EXPECT_TRUE(out[0].imu.empty());
}

TEST(Synchronizer, ImuSliceSpansPreviousToCurrentReferenceExactly) {
  Sync s(params());
  imu_grid(s, 0, 300);
  for (int t : {102, 202}) s.add_camera(ms(t), t);
  s.add_reference(ms(102), 1, 0);
  s.add_reference(ms(202), 2, 0);
  const auto out = s.poll(0);
  ASSERT_EQ(out.size(), 2u);
  const auto& f = out[1];
  EXPECT_EQ(f.flags, 0u);
  ASSERT_TRUE(f.previous_reference_stamp_ns.has_value());
  EXPECT_EQ(*f.previous_reference_stamp_ns, ms(102));
  // Last sample <= 102 ms is 100 ms; first sample >= 202 ms is 205 ms; all between.
  ASSERT_EQ(f.imu.size(), 22u);
  EXPECT_EQ(f.imu_stamps_ns.front(), ms(100));
  EXPECT_EQ(f.imu_stamps_ns.back(), ms(205));
  for (std::size_t i = 0; i < f.imu.size(); ++i) EXPECT_EQ(f.imu[i], 100 + 5 * static_cast<int>(i));
}

TEST(Synchronizer, ImuSliceIncludesSamplesExactlyAtTheBounds) {
  Sync s(params());
  imu_grid(s, 0, 300);
  s.add_camera(ms(100), 100);
  s.add_camera(ms(200), 200);
  s.add_reference(ms(100), 1, 0);
  s.add_reference(ms(200), 2, 0);
  const auto out = s.poll(0);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[1].imu_stamps_ns.front(), ms(100));
  EXPECT_EQ(out[1].imu_stamps_ns.back(), ms(200));
  EXPECT_EQ(out[1].imu.size(), 21u);
}

TEST(Synchronizer, ImuGapIsFlagged) {
  Sync s(params());
  for (int t = 0; t <= 300; t += 5) {
    if (t < 150 || t > 170) s.add_imu(ms(t), t);  // 145 -> 175: 30 ms > 15 ms
  }
  s.add_camera(ms(100), 100);
  s.add_camera(ms(200), 200);
  s.add_reference(ms(100), 1, 0);
  s.add_reference(ms(200), 2, 0);
  const auto out = s.poll(0);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(out[1].flags & cs::kImuGap);
  EXPECT_FALSE(out[1].flags & cs::kImuIncomplete);
  EXPECT_EQ(s.take_counters()["imu_gap"], 1u);
}

TEST(Synchronizer, ImuNotReachingBackIsIncomplete) {
  Sync s(params());
  s.add_camera(ms(100), 100);
  s.add_camera(ms(200), 200);
  s.add_reference(ms(100), 1, 0);
  EXPECT_TRUE(s.poll(0).empty());           // waits for an IMU sample >= 100 ms
  ASSERT_EQ(s.poll(ms(200)).size(), 1u);    // timeout
  imu_grid(s, 150, 250);                    // nothing at or before 100 ms
  s.add_reference(ms(200), 2, ms(200));
  const auto out = s.poll(ms(200));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].flags & cs::kImuIncomplete);
  EXPECT_EQ(out[0].imu_stamps_ns.front(), ms(150));
  EXPECT_EQ(out[0].imu_stamps_ns.back(), ms(200));
}

TEST(Synchronizer, ACameraFrameIsUsedOnceAndPairingsAreMonotone) {
  auto p = params();
  p.camera_tolerance_s = 0.05;
  Sync s(p);
  imu_grid(s, 0, 200);
  s.add_camera(ms(20), 20);
  s.add_camera(ms(50), 50);
  s.add_camera(ms(120), 120);
  s.add_reference(ms(50), 1, 0);  // takes 50; 20 is older than a used frame: unused
  s.add_reference(ms(90), 2, 0);  // 50 is used, 120 is 30 ms away: within 50 ms
  const auto out = s.poll(0);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(*out[0].camera, 50);
  EXPECT_EQ(*out[1].camera, 120);
  EXPECT_EQ(s.take_counters()["camera_unused"], 1u);
}

TEST(Synchronizer, LateCameraFrameIsDroppedAndCounted) {
  Sync s(params());
  imu_grid(s, 0, 200);
  s.add_reference(ms(100), 1, 0);
  ASSERT_EQ(s.poll(ms(200)).size(), 1u);  // released by timeout, camera missing
  EXPECT_EQ(s.add_camera(ms(70), 70), Admission::kLate);  // 30 ms before a released reference
  EXPECT_EQ(s.take_counters()["camera_late"], 1u);
  EXPECT_EQ(s.camera_frames(), 0u);
}

TEST(Synchronizer, TimeOffsetsShiftTheMatch) {
  auto p = params();
  p.camera_time_offset_s = 0.030;  // camera stamps are 30 ms early
  Sync s(p);
  imu_grid(s, 0, 200);
  s.add_camera(ms(66), 66);   // -> 96
  s.add_camera(ms(100), 100); // -> 130
  s.add_reference(ms(100), 1, 0);
  const auto out = s.poll(0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(*out[0].camera, 66);
  EXPECT_EQ(*out[0].camera_stamp_ns, ms(66));  // reported as received
}

TEST(Synchronizer, TooManyPendingReferencesReleaseTheOldest) {
  auto p = params();
  p.max_pending_references = 2;
  Sync s(p);
  s.add_reference(ms(100), 1, 0);
  s.add_reference(ms(200), 2, 0);
  s.add_reference(ms(300), 3, 0);
  EXPECT_EQ(s.pending_references(), 2u);
  const auto out = s.poll(0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].reference, 1);
  EXPECT_TRUE(out[0].flags & cs::kTimeout);
  EXPECT_EQ(s.take_counters()["reference_overflow"], 1u);
}

TEST(Synchronizer, BuffersAreBounded) {
  auto p = params();
  p.max_camera_frames = 3;
  p.max_imu_samples = 4;
  Sync s(p);
  for (int t = 0; t < 10; ++t) s.add_camera(ms(t), t);
  for (int t = 0; t < 10; ++t) s.add_imu(ms(t), t);
  EXPECT_EQ(s.camera_frames(), 3u);
  EXPECT_EQ(s.imu_samples(), 4u);
  auto c = s.take_counters();
  EXPECT_EQ(c["camera_overflow"], 7u);
  EXPECT_EQ(c["imu_overflow"], 6u);
}

TEST(Synchronizer, InvalidParametersThrowNamingTheField) {
  auto p = params();
  p.timeout_s = 0.0;
  try {
    Sync s(p);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("timeout_s"), std::string::npos) << e.what();
  }
  p = params();
  p.camera_tolerance_s = -1.0;
  EXPECT_THROW(Sync{p}, std::invalid_argument);
}

TEST(Synchronizer, FlagNames) {
  EXPECT_EQ(cs::flags_to_string(0), "");
  EXPECT_EQ(cs::flags_to_string(cs::kCameraMissing | cs::kTimeout), "camera_missing|timeout");
  EXPECT_EQ(cs::flags_to_string(cs::kImuGap), "imu_gap");
}

// ---- StampJoiner --------------------------------------------------------------------------------

struct Two {
  std::optional<int> a, b;
  bool complete() const { return a && b; }
};
auto set_a(int v) {
  return [v](Two& t) {
    if (t.a) return false;
    t.a = v;
    return true;
  };
}
auto set_b(int v) {
  return [v](Two& t) {
    if (t.b) return false;
    t.b = v;
    return true;
  };
}

TEST(StampJoiner, ReturnsTheFrameWhenItsLastPartArrives) {
  StampJoiner<Two> j(10, ms(1000));
  EXPECT_FALSE(j.add(ms(10), set_a(1)).has_value());
  const auto done = j.add(ms(10), set_b(2));
  ASSERT_TRUE(done.has_value());
  EXPECT_EQ(done->first, ms(10));
  EXPECT_EQ(*done->second.a, 1);
  EXPECT_EQ(*done->second.b, 2);
  EXPECT_EQ(j.partial_frames(), 0u);
}

TEST(StampJoiner, OlderPartialFramesAreDroppedWhenANewerCompletes) {
  StampJoiner<Two> j(10, ms(1000));
  j.add(ms(10), set_a(1));  // b never comes for 10 and 20 (e.g. the segmenter skipped them)
  j.add(ms(20), set_a(2));
  j.add(ms(30), set_a(3));
  ASSERT_TRUE(j.add(ms(30), set_b(3)).has_value());
  EXPECT_EQ(j.partial_frames(), 0u);
  EXPECT_EQ(j.take_counters()["incomplete"], 2u);
}

TEST(StampJoiner, DuplicateAndLatePartsAreCounted) {
  StampJoiner<Two> j(10, ms(1000));
  j.add(ms(10), set_a(1));
  EXPECT_FALSE(j.add(ms(10), set_a(9)).has_value());
  ASSERT_TRUE(j.add(ms(10), set_b(2)).has_value());
  EXPECT_FALSE(j.add(ms(5), set_a(3)).has_value());  // at or before the last completed stamp
  auto c = j.take_counters();
  EXPECT_EQ(c["duplicate_part"], 1u);
  EXPECT_EQ(c["late_part"], 1u);
  EXPECT_EQ(j.partial_frames(), 0u);
}

TEST(StampJoiner, PartialFramesAreBounded) {
  StampJoiner<Two> j(3, ms(1000));
  for (int t = 0; t < 5; ++t) j.add(ms(t), set_a(t));
  EXPECT_EQ(j.partial_frames(), 3u);
  EXPECT_EQ(j.take_counters()["incomplete"], 2u);
}

TEST(StampJoiner, ALargeJumpBackResets) {
  StampJoiner<Two> j(10, ms(1000));
  j.add(ms(5000), set_a(1));
  ASSERT_TRUE(j.add(ms(5000), set_b(1)).has_value());
  j.add(ms(6000), set_a(2));
  EXPECT_FALSE(j.add(ms(10), set_a(3)).has_value());
  ASSERT_TRUE(j.add(ms(10), set_b(3)).has_value());
  auto c = j.take_counters();
  EXPECT_EQ(c["time_reset"], 1u);
  EXPECT_EQ(c["incomplete"], 1u);
}

}  // namespace
