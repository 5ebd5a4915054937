// Stalk clustering success against the simulator's truth (paper 3.3 turntable 69/72, 3.4 field 26/26), and the
// stability of the stalk track ids (docs/algorithms/evaluation.md, "Stalk clustering").
//
// Association: a stalk instance id of the oracle segmenter is truth id × 256 + piece (truth_id_of()); the truth
// object of that id gives its class and plant. A plant's stalk instances in a frame are the instances given to
// the clustering stage (StalkArray.instance_ids_in) whose truth object is that plant's stalk.
// Rule, per frame and per scored plant with >= 1 stalk instance in the input ("the pipeline had instances of it"):
//   clustered  iff exactly one output stalk holds any of the plant's stalk instances, it holds all of them, and it
//              holds no instance of another plant (of any class).
// Otherwise, the first that applies: missed (no output stalk holds any of them: all dropped as noise), split (two
// or more output stalks hold them), partial (one holds some, the others were dropped), merged (one holds all, and
// an instance of another plant as well).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace cornfusion::evaluation {

/// What the truth says of one truth instance.
struct TruthInstance {
  uint8_t object_class = 0;  ///< ObjectClass values (2 = stalk)
  uint32_t plant_id = 0;
  /// For a stalk: whether its plant is scored (false: e.g. beyond the protocol's measurement range). Its
  /// instances still count as another plant's in a merged stalk.
  bool scored = true;
};

/// One output stalk: its id and the input instances it merged.
struct OutputStalk {
  uint32_t id = 0;
  std::vector<uint32_t> fragment_ids;
};

enum class StalkOutcome : uint8_t { kClustered = 0, kMissed, kSplit, kPartial, kMerged };
inline constexpr std::size_t kStalkOutcomes = 5;
/// "clustered", "missed", "split", "partial", "merged".
const char* to_string(StalkOutcome o);

/// How one plant's stalk was clustered in one frame.
struct PlantStalkScore {
  uint32_t plant_id = 0;
  std::size_t instances = 0;          ///< its stalk instances in the input
  std::size_t stalks_holding = 0;     ///< output stalks holding at least one of them
  std::size_t instances_lost = 0;     ///< of its instances, in no output stalk
  std::size_t foreign_instances = 0;  ///< instances of other plants in the one stalk holding its instances
  uint32_t stalk_id = 0;              ///< the output stalk holding its instances, when exactly one does (else 0)
  StalkOutcome outcome = StalkOutcome::kMissed;
  bool clustered() const { return outcome == StalkOutcome::kClustered; }
};

/// Counts of one frame's scoring that are not per plant.
struct StalkFrameExtras {
  std::size_t instances_without_truth = 0;  ///< input ids with no truth object (not oracle ids, or not in view)
  std::size_t stalks_without_plant_stalk = 0;  ///< output stalks holding no truth stalk instance (a leaf labelled stalk)
};

/// Scores one frame by the rule of the file comment. `truth`: per truth instance id. Plants ascending.
std::vector<PlantStalkScore> score_stalks(const std::vector<uint32_t>& instance_ids_in,
                                          const std::vector<OutputStalk>& stalks,
                                          const std::map<uint32_t, TruthInstance>& truth,
                                          StalkFrameExtras* extras = nullptr);

/// Running stalk clustering figures of one series, over frames, per group (turntable step, field site) and per plant.
class StalkTally {
 public:
  void add(const std::vector<PlantStalkScore>& frame, int group = 0);

  struct Cell {
    std::size_t frames = 0, clustered = 0;
  };
  const Cell& all() const { return all_; }                        ///< (frame, plant) pairs
  const std::map<int, Cell>& groups() const { return groups_; }   ///< per group, over its (frame, plant) pairs
  const std::map<uint32_t, Cell>& plants() const { return plants_; }
  const std::map<std::pair<int, uint32_t>, Cell>& group_plants() const { return group_plants_; }
  std::size_t outcome(StalkOutcome o) const { return outcomes_[static_cast<std::size_t>(o)]; }

  /// (group, plant) pairs clustered in more than half of their frames / in every frame; and how many there are.
  std::size_t group_plants_clustered_majority() const;
  std::size_t group_plants_clustered_every_frame() const;
  /// Plants clustered in at least one frame (the paper's field count: a plant occluded at one site is clustered
  /// at another).
  std::size_t plants_clustered_once() const;

 private:
  Cell all_;
  std::map<int, Cell> groups_;
  std::map<uint32_t, Cell> plants_;
  std::map<std::pair<int, uint32_t>, Cell> group_plants_;
  std::size_t outcomes_[kStalkOutcomes] = {};
};

/// One track seen in one frame: its id and the instances of the frame's stalk it was associated with.
struct SeenTrack {
  uint32_t track_id = 0;
  std::vector<uint32_t> fragment_ids;
};

/// Track id stability per plant. A seen track belongs to the plant most of its fragments' truth stalks belong to
/// (ties: the lower plant id; fragments that are no truth stalk do not vote; none voting: no plant).
/// id switch: a frame in which a plant's track id differs from the one it had the last time it was seen.
class TrackTally {
 public:
  /// Returns, per seen track that belongs to a plant, {plant, track id}.
  std::vector<std::pair<uint32_t, uint32_t>> add(const std::vector<SeenTrack>& frame,
                                                 const std::map<uint32_t, TruthInstance>& truth);
  std::size_t frames() const { return frames_; }
  std::size_t plants() const { return ids_of_plant_.size(); }
  std::size_t plants_with_one_id() const;
  std::size_t id_switches() const { return switches_; }
  /// Track ids that were given to more than one plant over the run (two plants' stalks confused).
  std::size_t tracks_over_plants() const;
  const std::map<uint32_t, std::set<uint32_t>>& ids_of_plant() const { return ids_of_plant_; }

 private:
  std::size_t frames_ = 0, switches_ = 0;
  std::map<uint32_t, uint32_t> last_id_;
  std::map<uint32_t, std::set<uint32_t>> ids_of_plant_;
  std::map<uint32_t, std::set<uint32_t>> plants_of_id_;
};

}  // namespace cornfusion::evaluation
