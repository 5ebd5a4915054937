// Stalk clustering success and track id stability (stalk_scoring.hpp) on constructed frames: each outcome of the
// rule (clustered, missed, split, partial, merged), instances without truth, a leaf labelled stalk, the tallies
// per group and plant, and id switches.
#include <gtest/gtest.h>

#include <map>
#include <vector>

#include "cornfusion/evaluation/stalk_scoring.hpp"

namespace {

using namespace cornfusion::evaluation;

constexpr uint8_t kLeaf = 1, kStalk = 2;

/// Plants 1..3: stalk truth ids 10, 20, 30; leaf truth ids 11, 21, 31. Oracle ids: truth id * 256 + piece.
std::map<uint32_t, TruthInstance> truth() {
  std::map<uint32_t, TruthInstance> t;
  for (uint32_t p = 1; p <= 3; ++p) {
    t[10 * p] = {kStalk, p};
    t[10 * p + 1] = {kLeaf, p};
  }
  return t;
}
uint32_t id(uint32_t truth_id, uint32_t piece) { return truth_id * 256 + piece; }

TEST(StalkScoring, OneStalkHoldingAllPiecesIsClustered) {
  const std::vector<uint32_t> in{id(10, 0), id(10, 1), id(10, 2)};
  const auto r = score_stalks(in, {{id(10, 0), {id(10, 0), id(10, 1), id(10, 2)}}}, truth());
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].plant_id, 1u);
  EXPECT_EQ(r[0].instances, 3u);
  EXPECT_EQ(r[0].stalks_holding, 1u);
  EXPECT_EQ(r[0].stalk_id, id(10, 0));
  EXPECT_EQ(r[0].outcome, StalkOutcome::kClustered);
  EXPECT_TRUE(r[0].clustered());
}

TEST(StalkScoring, PiecesInTwoStalksAreSplit) {
  const std::vector<uint32_t> in{id(10, 0), id(10, 1)};
  const auto r = score_stalks(in, {{id(10, 0), {id(10, 0)}}, {id(10, 1), {id(10, 1)}}}, truth());
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].outcome, StalkOutcome::kSplit);
  EXPECT_EQ(r[0].stalks_holding, 2u);
  EXPECT_EQ(r[0].stalk_id, 0u);
}

TEST(StalkScoring, TwoPlantsInOneStalkAreMerged) {
  const std::vector<uint32_t> in{id(10, 0), id(20, 0), id(20, 1)};
  const auto r = score_stalks(in, {{id(10, 0), {id(10, 0), id(20, 0), id(20, 1)}}}, truth());
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].outcome, StalkOutcome::kMerged);
  EXPECT_EQ(r[0].foreign_instances, 2u);
  EXPECT_EQ(r[1].outcome, StalkOutcome::kMerged);
  EXPECT_EQ(r[1].foreign_instances, 1u);
}

// A leaf of another plant labelled stalk in plant 1's stalk: merged (another plant's instance). A leaf of the
// same plant: still clustered (no other plant's instance).
TEST(StalkScoring, ALeafOfAnotherPlantMergesALeafOfTheSamePlantDoesNot) {
  EXPECT_EQ(score_stalks({id(10, 0), id(21, 0)}, {{id(10, 0), {id(10, 0), id(21, 0)}}}, truth())[0].outcome,
            StalkOutcome::kMerged);
  EXPECT_EQ(score_stalks({id(10, 0), id(11, 0)}, {{id(10, 0), {id(10, 0), id(11, 0)}}}, truth())[0].outcome,
            StalkOutcome::kClustered);
}

TEST(StalkScoring, DroppedPiecesArePartialAllDroppedIsMissed) {
  const std::vector<uint32_t> in{id(10, 0), id(10, 1), id(20, 0)};
  const auto r = score_stalks(in, {{id(10, 0), {id(10, 0)}}}, truth());
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].outcome, StalkOutcome::kPartial);
  EXPECT_EQ(r[0].instances_lost, 1u);
  EXPECT_EQ(r[1].plant_id, 2u);
  EXPECT_EQ(r[1].outcome, StalkOutcome::kMissed);
  EXPECT_EQ(r[1].instances_lost, 1u);
}

// Only plants with a stalk instance in the input are scored; ids without truth and stalks holding no truth stalk
// (a leaf labelled stalk on its own) are counted, not scored.
TEST(StalkScoring, ExtrasAreCountedNotScored) {
  StalkFrameExtras x;
  const auto r = score_stalks({id(10, 0), id(31, 0), id(99, 0)},
                              {{id(10, 0), {id(10, 0)}}, {id(31, 0), {id(31, 0)}}, {id(99, 0), {id(99, 0)}}}, truth(), &x);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_TRUE(r[0].clustered());
  EXPECT_EQ(x.instances_without_truth, 1u);
  EXPECT_EQ(x.stalks_without_plant_stalk, 2u);
  EXPECT_TRUE(score_stalks({}, {}, truth()).empty());
}

// A plant outside the protocol's range (scored = false, stalk_max_distance_m) is not scored, but its instance in
// another plant's stalk still makes that one merged; its tracks have no plant.
TEST(StalkScoring, PlantsOutOfRangeAreNotScoredButStillMerge) {
  auto t = truth();
  t[20].scored = false;
  const auto r = score_stalks({id(10, 0), id(20, 0)}, {{id(10, 0), {id(10, 0), id(20, 0)}}}, t);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].plant_id, 1u);
  EXPECT_EQ(r[0].outcome, StalkOutcome::kMerged);
  TrackTally tracks;
  EXPECT_TRUE(tracks.add({{3, {id(20, 0)}}}, t).empty());
}

TEST(StalkScoring, TallyPerGroupAndPlant) {
  StalkTally t;
  auto frame = [](bool p1, bool p2) {
    std::vector<PlantStalkScore> f(2);
    f[0].plant_id = 1;
    f[0].outcome = p1 ? StalkOutcome::kClustered : StalkOutcome::kSplit;
    f[1].plant_id = 2;
    f[1].outcome = p2 ? StalkOutcome::kClustered : StalkOutcome::kMissed;
    return f;
  };
  // Group 1: plant 1 clustered 2 of 3 frames, plant 2 never. Group 2: plant 1 in 1 of 2 (not a majority),
  // plant 2 in 2 of 2.
  t.add(frame(true, false), 1);
  t.add(frame(true, false), 1);
  t.add(frame(false, false), 1);
  t.add(frame(true, true), 2);
  t.add(frame(false, true), 2);
  EXPECT_EQ(t.all().frames, 10u);
  EXPECT_EQ(t.all().clustered, 5u);
  EXPECT_EQ(t.groups().at(1).clustered, 2u);
  EXPECT_EQ(t.groups().at(2).frames, 4u);
  EXPECT_EQ(t.group_plants().size(), 4u);
  EXPECT_EQ(t.group_plants_clustered_majority(), 2u);    // (1, plant 1) 2/3, (2, plant 2) 2/2
  EXPECT_EQ(t.group_plants_clustered_every_frame(), 1u);  // (2, plant 2)
  EXPECT_EQ(t.plants_clustered_once(), 2u);
  EXPECT_EQ(t.outcome(StalkOutcome::kSplit), 2u);
  EXPECT_EQ(t.outcome(StalkOutcome::kMissed), 3u);
  EXPECT_EQ(t.plants().at(2).clustered, 2u);
}

TEST(TrackTally, CountsIdSwitchesPerPlant) {
  TrackTally t;
  const auto tr = truth();
  // Frame 1: plant 1 track 7, plant 2 track 8. Frame 2: plant 1 seen with track 9 (a switch); plant 2 unseen.
  // Frame 3: plant 1 back to 7 (a second switch), plant 2 track 8. A track of a leaf only has no plant.
  auto seen = t.add({{7, {id(10, 0), id(10, 1)}}, {8, {id(20, 0)}}, {5, {id(11, 0)}}}, tr);
  EXPECT_EQ(seen.size(), 2u);
  t.add({{9, {id(10, 0)}}}, tr);
  t.add({{7, {id(10, 0)}}, {8, {id(20, 0)}}}, tr);
  EXPECT_EQ(t.frames(), 3u);
  EXPECT_EQ(t.plants(), 2u);
  EXPECT_EQ(t.id_switches(), 2u);
  EXPECT_EQ(t.plants_with_one_id(), 1u);
  EXPECT_EQ(t.ids_of_plant().at(1), (std::set<uint32_t>{7, 9}));
  EXPECT_EQ(t.tracks_over_plants(), 0u);
  // Track 8 now on plant 3: it was given to two plants.
  t.add({{8, {id(30, 0)}}}, tr);
  EXPECT_EQ(t.tracks_over_plants(), 1u);
}

// A track's plant is the majority of its fragments' plants (ties: the lower plant id).
TEST(TrackTally, MajorityPlantOfTheFragments) {
  TrackTally t;
  const auto seen = t.add({{4, {id(20, 0), id(20, 1), id(10, 0)}}, {5, {id(30, 0), id(20, 2)}}}, truth());
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0], (std::pair<uint32_t, uint32_t>{2, 4}));
  EXPECT_EQ(seen[1], (std::pair<uint32_t, uint32_t>{2, 5}));
}

}  // namespace
