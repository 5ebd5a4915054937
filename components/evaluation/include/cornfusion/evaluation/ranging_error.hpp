// Ranging errors against the simulator's truth (paper 3.2, Tables 2-3): per ranged object, the error of its mean
// distance and of its four hull feature points' distances, against the truth object it came from, tallied per
// group (measurement point / site) and split at 30 cm of true distance as the paper does.
//
// Association: an output object carries the id of an oracle instance (oracle_instance_id(): truth id × 256 +
// piece; merged objects keep the smallest fragment id), so truth id = id / 256. Outputs of other segmenters have no
// truth association and are not scored.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

namespace cornfusion::evaluation {

/// One object's distances: the mean forward distance and the left/right/top/bottom feature points' depths [m].
struct RangedDistances {
  uint32_t id = 0;          ///< instance id (output) or truth instance id (truth)
  uint8_t object_class = 0; ///< ObjectClass values (1 leaf, 2 stalk)
  double mean_m = 0.0;
  double left_m = 0.0, right_m = 0.0, top_m = 0.0, bottom_m = 0.0;
};

/// The truth id of an output object id (oracle encoding; see the file comment).
inline uint32_t truth_id_of(uint32_t output_id) { return output_id / 256u; }

struct RangingMatch {
  uint32_t truth_id = 0;
  uint8_t object_class = 0;
  double true_mean_m = 0.0;
  double error_mean_m = 0.0;       ///< measured − true
  double error_hull_max_m = 0.0;   ///< the largest |error| of the four feature points
  /// The four hull feature points' distances (kLeft, kRight, kTop, kBottom): true, and measured − true.
  std::array<double, 4> true_feature_m{};
  std::array<double, 4> error_feature_m{};
};

/// Index of a hull feature point in RangingMatch / RangingTally::Cell arrays.
enum HullFeature : std::size_t { kLeft = 0, kRight = 1, kTop = 2, kBottom = 3 };

/// Output objects matched to truth objects by truth_id_of(); outputs without a truth object, and non-finite values,
/// are skipped (counted in `unmatched`). Several outputs of one truth object: each is matched (fragments).
std::vector<RangingMatch> match_ranging(const std::vector<RangedDistances>& measured,
                                        const std::vector<RangedDistances>& truth, std::size_t* unmatched = nullptr);

/// Truth objects with a finite true mean that no match refers to: what the pipeline did not range at all (an
/// object no sensor measured, or a stage dropped).
std::size_t count_unranged(const std::vector<RangingMatch>& matches, const std::vector<RangedDistances>& truth);

/// Mean absolute errors per group and split at `split_m` of true distance.
class RangingTally {
 public:
  explicit RangingTally(double split_m = 0.30) : split_m_(split_m) {}
  void add(const std::vector<RangingMatch>& matches, int group = 0);

  struct Cell {
    std::size_t n = 0;
    double abs_mean_sum_m = 0.0;
    double hull_max_m = 0.0;       ///< the largest hull feature error seen
    double true_mean_sum_m = 0.0;
    double measured_mean_sum_m = 0.0;
    std::array<double, 4> true_feature_sum_m{};      ///< per HullFeature
    std::array<double, 4> measured_feature_sum_m{};
    std::array<double, 4> abs_feature_sum_m{};
    double mean_abs_error_m() const;  ///< NaN when empty
  };
  const Cell& below() const { return below_; }
  const Cell& beyond() const { return beyond_; }
  const Cell& all() const { return all_; }
  const std::map<int, Cell>& groups() const { return groups_; }

 private:
  double split_m_;
  Cell below_, beyond_, all_;
  std::map<int, Cell> groups_;
};

/// One series' error per object-frame (frame stamp, truth id); several fragments of one truth object: their mean.
/// Lets series that range different subsets (LiDAR-only ranges fewer objects) be compared on the same ones.
class ObjectFrameErrors {
 public:
  struct Entry {
    double abs_error_sum_m = 0.0;  ///< sum of |mean-distance error| of the object-frame's matches
    std::size_t n = 0;
    double true_mean_m = 0.0;
  };
  void add(int64_t stamp_ns, const std::vector<RangingMatch>& matches);
  const std::map<std::pair<int64_t, uint32_t>, Entry>& entries() const { return entries_; }

 private:
  std::map<std::pair<int64_t, uint32_t>, Entry> entries_;
};

struct CommonSetErrors {
  std::size_t object_frames = 0;                 ///< object-frames beyond split_m that every series ranged
  std::vector<double> mean_abs_error_m;          ///< per series (input order): mean over them; NaN when none
};

/// Each series' mean absolute error over the object-frames with a true distance >= split_m that every series has.
CommonSetErrors common_set_errors(const std::vector<const ObjectFrameErrors*>& series, double split_m = 0.30);

}  // namespace cornfusion::evaluation
