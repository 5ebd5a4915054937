// Pairing by exact stamp (stamp_join.hpp): complete sets are emitted once, older partial sets are dropped
// as unmatched, late and duplicate messages and buffer overflows are counted.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "cornfusion/leaf_postprocess/stamp_join.hpp"

namespace cornfusion::leaf_postprocess {
namespace {

using Join = ExactStampJoin<int, double, char>;

struct Seen {
  std::vector<int64_t> stamps;
};

Join make(Seen& seen, std::size_t depth = 4) {
  return Join(depth, [&seen](int64_t t, const std::shared_ptr<const int>& a, const std::shared_ptr<const double>& b,
                             const std::shared_ptr<const char>& c) {
    EXPECT_EQ(*a, static_cast<int>(t));
    EXPECT_EQ(*b, static_cast<double>(t));
    EXPECT_EQ(*c, 'x');
    seen.stamps.push_back(t);
  });
}

void offer(Join& j, int which, int64_t t) {
  if (which == 0) j.add<0>(t, std::make_shared<const int>(static_cast<int>(t)));
  if (which == 1) j.add<1>(t, std::make_shared<const double>(static_cast<double>(t)));
  if (which == 2) j.add<2>(t, std::make_shared<const char>('x'));
}

TEST(LeafStampJoin, EmitsCompleteSetsInAnyArrivalOrder) {
  Seen seen;
  Join j = make(seen);
  offer(j, 1, 10);
  offer(j, 2, 10);
  offer(j, 1, 20);
  EXPECT_TRUE(seen.stamps.empty());
  offer(j, 0, 10);
  offer(j, 0, 20);
  offer(j, 2, 20);
  EXPECT_EQ(seen.stamps, (std::vector<int64_t>{10, 20}));
  EXPECT_EQ(j.matched(), 2u);
  EXPECT_EQ(j.pending<0>() + j.pending<1>() + j.pending<2>(), 0u);
}

TEST(LeafStampJoin, OlderIncompleteSetsAreDroppedAsUnmatched) {
  Seen seen;
  Join j = make(seen);
  offer(j, 1, 10);  // depth 10 never gets its instances
  offer(j, 2, 10);
  for (int w = 0; w < 3; ++w) offer(j, w, 30);
  EXPECT_EQ(seen.stamps, (std::vector<int64_t>{30}));
  EXPECT_EQ(j.drops().unmatched[1], 1u);
  EXPECT_EQ(j.drops().unmatched[2], 1u);
  offer(j, 0, 10);  // arrives after 30 was emitted
  EXPECT_EQ(j.drops().late[0], 1u);
}

TEST(LeafStampJoin, DuplicatesReplaceAndOverflowDropsTheOldest) {
  Seen seen;
  Join j = make(seen, 2);
  offer(j, 1, 10);
  offer(j, 1, 10);
  EXPECT_EQ(j.drops().duplicate[1], 1u);
  offer(j, 1, 20);
  offer(j, 1, 30);  // 3 waiting > 2: 10 goes
  EXPECT_EQ(j.drops().overflow[1], 1u);
  EXPECT_EQ(j.pending<1>(), 2u);
  offer(j, 0, 10);
  offer(j, 2, 10);
  EXPECT_TRUE(seen.stamps.empty());  // its depth was dropped
}

}  // namespace
}  // namespace cornfusion::leaf_postprocess
