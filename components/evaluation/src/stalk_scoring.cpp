// Stalk clustering success and track id stability; the rules are in stalk_scoring.hpp.
#include "cornfusion/evaluation/stalk_scoring.hpp"

#include <algorithm>

#include "cornfusion/evaluation/ranging_error.hpp"

namespace cornfusion::evaluation {

namespace {

constexpr uint8_t kStalkClass = 2;

/// The truth instance of an output / input instance id, or nullptr.
const TruthInstance* truth_of(uint32_t id, const std::map<uint32_t, TruthInstance>& truth) {
  const auto it = truth.find(truth_id_of(id));
  return it == truth.end() ? nullptr : &it->second;
}

}  // namespace

const char* to_string(StalkOutcome o) {
  switch (o) {
    case StalkOutcome::kClustered: return "clustered";
    case StalkOutcome::kMissed: return "missed";
    case StalkOutcome::kSplit: return "split";
    case StalkOutcome::kPartial: return "partial";
    case StalkOutcome::kMerged: return "merged";
  }
  return "unknown";
}

std::vector<PlantStalkScore> score_stalks(const std::vector<uint32_t>& instance_ids_in,
                                          const std::vector<OutputStalk>& stalks,
                                          const std::map<uint32_t, TruthInstance>& truth, StalkFrameExtras* extras) {
  StalkFrameExtras x;
  // The plants' stalk instances in the input.
  std::map<uint32_t, std::set<uint32_t>> instances_of_plant;
  for (uint32_t id : std::set<uint32_t>(instance_ids_in.begin(), instance_ids_in.end())) {
    const TruthInstance* t = truth_of(id, truth);
    if (t == nullptr) {
      ++x.instances_without_truth;
      continue;
    }
    if (t->object_class == kStalkClass && t->plant_id != 0 && t->scored) instances_of_plant[t->plant_id].insert(id);
  }
  for (const OutputStalk& s : stalks) {
    bool holds_stalk = false;
    for (uint32_t id : s.fragment_ids) {
      const TruthInstance* t = truth_of(id, truth);
      holds_stalk = holds_stalk || (t != nullptr && t->object_class == kStalkClass);
    }
    if (!holds_stalk) ++x.stalks_without_plant_stalk;
  }
  std::vector<PlantStalkScore> out;
  for (const auto& [plant, ids] : instances_of_plant) {
    PlantStalkScore r;
    r.plant_id = plant;
    r.instances = ids.size();
    std::set<uint32_t> held;
    const OutputStalk* holder = nullptr;
    for (const OutputStalk& s : stalks) {
      bool holds = false;
      for (uint32_t id : s.fragment_ids) {
        if (ids.count(id) != 0) {
          holds = true;
          held.insert(id);
        }
      }
      if (holds) {
        ++r.stalks_holding;
        holder = &s;
      }
    }
    r.instances_lost = ids.size() - held.size();
    if (r.stalks_holding == 1) {
      r.stalk_id = holder->id;
      for (uint32_t id : holder->fragment_ids) {
        const TruthInstance* t = truth_of(id, truth);
        if (t != nullptr && t->plant_id != 0 && t->plant_id != plant) ++r.foreign_instances;
      }
    }
    if (r.stalks_holding == 0) {
      r.outcome = StalkOutcome::kMissed;
    } else if (r.stalks_holding > 1) {
      r.outcome = StalkOutcome::kSplit;
    } else if (r.instances_lost > 0) {
      r.outcome = StalkOutcome::kPartial;
    } else if (r.foreign_instances > 0) {
      r.outcome = StalkOutcome::kMerged;
    } else {
      r.outcome = StalkOutcome::kClustered;
    }
    out.push_back(r);
  }
  if (extras != nullptr) *extras = x;
  return out;
}

void StalkTally::add(const std::vector<PlantStalkScore>& frame, int group) {
  for (const PlantStalkScore& r : frame) {
    const std::size_t c = r.clustered() ? 1 : 0;
    for (Cell* cell : {&all_, &groups_[group], &plants_[r.plant_id], &group_plants_[{group, r.plant_id}]}) {
      ++cell->frames;
      cell->clustered += c;
    }
    ++outcomes_[static_cast<std::size_t>(r.outcome)];
  }
}

std::size_t StalkTally::group_plants_clustered_majority() const {
  return static_cast<std::size_t>(std::count_if(group_plants_.begin(), group_plants_.end(), [](const auto& g) {
    return 2 * g.second.clustered > g.second.frames;
  }));
}

std::size_t StalkTally::group_plants_clustered_every_frame() const {
  return static_cast<std::size_t>(std::count_if(group_plants_.begin(), group_plants_.end(), [](const auto& g) {
    return g.second.clustered == g.second.frames;
  }));
}

std::size_t StalkTally::plants_clustered_once() const {
  return static_cast<std::size_t>(
      std::count_if(plants_.begin(), plants_.end(), [](const auto& p) { return p.second.clustered > 0; }));
}

std::vector<std::pair<uint32_t, uint32_t>> TrackTally::add(const std::vector<SeenTrack>& frame,
                                                           const std::map<uint32_t, TruthInstance>& truth) {
  ++frames_;
  std::vector<std::pair<uint32_t, uint32_t>> out;
  for (const SeenTrack& t : frame) {
    std::map<uint32_t, std::size_t> votes;
    for (uint32_t id : t.fragment_ids) {
      const TruthInstance* ti = truth_of(id, truth);
      if (ti != nullptr && ti->object_class == kStalkClass && ti->plant_id != 0 && ti->scored) ++votes[ti->plant_id];
    }
    uint32_t plant = 0;
    std::size_t best = 0;
    for (const auto& [p, n] : votes) {  // ascending plant id: ties keep the lower
      if (n > best) {
        plant = p;
        best = n;
      }
    }
    if (plant == 0) continue;
    out.emplace_back(plant, t.track_id);
  }
  for (const auto& [plant, id] : out) {
    const auto last = last_id_.find(plant);
    if (last != last_id_.end() && last->second != id) ++switches_;
    last_id_[plant] = id;
    ids_of_plant_[plant].insert(id);
    plants_of_id_[id].insert(plant);
  }
  return out;
}

std::size_t TrackTally::plants_with_one_id() const {
  return static_cast<std::size_t>(
      std::count_if(ids_of_plant_.begin(), ids_of_plant_.end(), [](const auto& p) { return p.second.size() == 1; }));
}

std::size_t TrackTally::tracks_over_plants() const {
  return static_cast<std::size_t>(
      std::count_if(plants_of_id_.begin(), plants_of_id_.end(), [](const auto& p) { return p.second.size() > 1; }));
}

}  // namespace cornfusion::evaluation
