// FILL-DBSCAN: the steps and definitions are in fill_dbscan.hpp.
#include "cornfusion/stalks/fill_dbscan.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "cornfusion/stalks/error.hpp"

namespace cornfusion::stalks {

namespace {

[[noreturn]] void bad_parameter(const char* name, const std::string& why) {
  throw StalksError(StalksErrorCode::kInvalidParameter, std::string("FillDbscanParams.") + name + ": " + why);
}

struct Segment {
  std::uint32_t mask = 0;
  std::vector<std::size_t> indices;  ///< into the input, ascending
};

double median_of(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const std::size_t n = v.size(), mid = n / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double upper = v[mid];
  if (n % 2 == 1) return upper;
  const double lower = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

/// Extent of 2D points along their principal axis.
double principal_extent(const std::vector<Eigen::Vector2d>& pts) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Vector2d axis = eig.eigenvectors().col(1);  // largest eigenvalue last
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& p : pts) {
    const double t = axis.dot(p - mean);
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  return hi - lo;
}

double diameter_of(const std::vector<Eigen::Vector2d>& plane, const std::vector<double>& height,
                   const FillDbscanParams& params) {
  const double h0 = *std::min_element(height.begin(), height.end());
  std::map<long, std::vector<Eigen::Vector2d>> slabs;
  for (std::size_t i = 0; i < plane.size(); ++i) {
    slabs[static_cast<long>(std::floor((height[i] - h0) / params.diameter_slab_m))].push_back(plane[i]);
  }
  std::vector<double> extents;
  for (const auto& [slab, pts] : slabs) {
    if (pts.size() >= static_cast<std::size_t>(params.diameter_min_slab_points)) extents.push_back(principal_extent(pts));
  }
  return median_of(std::move(extents));
}

/// Appends the stalk of the given member points (and the masks they came from) to `result`, with its centre,
/// extent and diameter (fill_dbscan.hpp), and marks its points in stalk_of_point.
void add_stalk(const std::vector<Eigen::Vector3d>& points_m, std::vector<std::size_t> indices,
               std::vector<std::uint32_t> masks, std::size_t num_segments, const FillDbscanParams& params,
               FillDbscanResult& result) {
  const GroundBasis& basis = result.basis;
  Stalk stalk;
  stalk.num_segments = num_segments;
  stalk.point_indices = std::move(indices);
  stalk.mask_ids = std::move(masks);
  std::sort(stalk.point_indices.begin(), stalk.point_indices.end());
  std::sort(stalk.mask_ids.begin(), stalk.mask_ids.end());
  stalk.mask_ids.erase(std::unique(stalk.mask_ids.begin(), stalk.mask_ids.end()), stalk.mask_ids.end());

  std::vector<Eigen::Vector2d> uv;
  std::vector<double> h;
  uv.reserve(stalk.point_indices.size());
  h.reserve(stalk.point_indices.size());
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (std::size_t i : stalk.point_indices) {
    uv.emplace_back(points_m[i].dot(basis.e1), points_m[i].dot(basis.e2));
    h.push_back(points_m[i].dot(basis.up));
    sum += uv.back();
  }
  stalk.centre_plane_m = sum / static_cast<double>(uv.size());
  double h_sum = 0.0;
  for (double v : h) h_sum += v;
  const double h_mean = h_sum / static_cast<double>(h.size());
  stalk.centre_m = stalk.centre_plane_m.x() * basis.e1 + stalk.centre_plane_m.y() * basis.e2 + h_mean * basis.up;
  stalk.height_min_m = *std::min_element(h.begin(), h.end());
  stalk.height_max_m = *std::max_element(h.begin(), h.end());
  stalk.diameter_m = diameter_of(uv, h, params);

  const int id = static_cast<int>(result.stalks.size());
  for (std::size_t i : stalk.point_indices) result.stalk_of_point[i] = id;
  result.stalks.push_back(std::move(stalk));
}

}  // namespace

void validate(const FillDbscanParams& params) {
  auto positive = [](const char* name, double v) {
    if (!(std::isfinite(v) && v > 0.0)) bad_parameter(name, "must be a finite number > 0, got " + std::to_string(v));
  };
  positive("plane_eps_m", params.plane_eps_m);
  positive("segment_eps_m", params.segment_eps_m);
  positive("diameter_slab_m", params.diameter_slab_m);
  if (params.plane_min_points < 1) bad_parameter("plane_min_points", "must be >= 1");
  if (params.segment_min_points < 1) bad_parameter("segment_min_points", "must be >= 1");
  if (params.diameter_min_slab_points < 2) bad_parameter("diameter_min_slab_points", "must be >= 2");
  validate(params.plane());
  validate(params.segment());
}

GroundBasis ground_basis(const Eigen::Vector3d& up) {
  if (!up.allFinite() || !(up.norm() > 0.0)) {
    throw StalksError(StalksErrorCode::kBadUpVector, "fill_dbscan: the up vector must be finite and non-zero");
  }
  GroundBasis b;
  b.up = up.normalized();
  const Eigen::Vector3d ref = std::fabs(b.up.x()) < std::sqrt(0.5) ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  b.e1 = (ref - ref.dot(b.up) * b.up).normalized();
  b.e2 = b.up.cross(b.e1);
  return b;
}

FillDbscanResult fill_dbscan(const std::vector<Eigen::Vector3d>& points_m, const std::vector<std::uint32_t>& mask_ids,
                             const Eigen::Vector3d& up, const FillDbscanParams& params) {
  validate(params);
  if (!mask_ids.empty() && mask_ids.size() != points_m.size()) {
    throw StalksError(StalksErrorCode::kSizeMismatch, "fill_dbscan: " + std::to_string(mask_ids.size()) +
                                                          " mask ids for " + std::to_string(points_m.size()) + " points");
  }
  FillDbscanResult result;
  result.basis = ground_basis(up);
  const GroundBasis& basis = result.basis;
  result.stalk_of_point.assign(points_m.size(), FillDbscanResult::kNone);

  // 1-2. Finite points per mask, then segments.
  std::map<std::uint32_t, std::vector<std::size_t>> masks;
  for (std::size_t i = 0; i < points_m.size(); ++i) {
    if (!points_m[i].allFinite()) {
      ++result.num_non_finite;
      continue;
    }
    masks[mask_ids.empty() ? 0u : mask_ids[i]].push_back(i);
  }
  std::vector<Segment> segments;
  for (const auto& [mask, indices] : masks) {
    if (!params.segment_clustering) {
      segments.push_back({mask, indices});
      continue;
    }
    std::vector<Eigen::Vector3d> pts;
    pts.reserve(indices.size());
    for (std::size_t i : indices) pts.push_back(points_m[i]);
    const DbscanResult db = dbscan(pts, params.segment());
    const std::size_t first = segments.size();
    segments.resize(first + static_cast<std::size_t>(db.num_clusters), Segment{mask, {}});
    for (std::size_t k = 0; k < indices.size(); ++k) {
      if (db.labels[k] == DbscanResult::kNoise) {
        ++result.num_segment_noise;
      } else {
        segments[first + static_cast<std::size_t>(db.labels[k])].indices.push_back(indices[k]);
      }
    }
  }
  result.num_segments = segments.size();

  // 3-4. Ground-plane projection and 2D DBSCAN.
  std::vector<Eigen::Vector2d> plane;
  std::vector<std::size_t> owner;  // segment of each projected point
  for (std::size_t s = 0; s < segments.size(); ++s) {
    for (std::size_t i : segments[s].indices) {
      plane.emplace_back(points_m[i].dot(basis.e1), points_m[i].dot(basis.e2));
      owner.push_back(s);
    }
  }
  const DbscanResult db2 = dbscan(plane, params.plane());
  result.num_plane_noise = db2.num_noise;

  // 5. Each segment to the 2D cluster holding most of its points.
  std::vector<std::map<int, std::size_t>> votes(segments.size());
  for (std::size_t k = 0; k < plane.size(); ++k) {
    if (db2.labels[k] != DbscanResult::kNoise) ++votes[owner[k]][db2.labels[k]];
  }
  std::vector<std::vector<std::size_t>> segments_of_cluster(static_cast<std::size_t>(db2.num_clusters));
  for (std::size_t s = 0; s < segments.size(); ++s) {
    int best = DbscanResult::kNoise;
    std::size_t best_votes = 0;
    for (const auto& [label, n] : votes[s]) {  // ascending label: ties keep the lower one
      if (n > best_votes) {
        best = label;
        best_votes = n;
      }
    }
    if (best == DbscanResult::kNoise) {
      ++result.num_segments_dropped;
    } else {
      segments_of_cluster[static_cast<std::size_t>(best)].push_back(s);
    }
  }

  for (const auto& members : segments_of_cluster) {
    if (members.empty()) continue;
    std::vector<std::size_t> indices;
    std::vector<std::uint32_t> masks_of_stalk;
    for (std::size_t s : members) {
      indices.insert(indices.end(), segments[s].indices.begin(), segments[s].indices.end());
      masks_of_stalk.push_back(segments[s].mask);
    }
    add_stalk(points_m, std::move(indices), std::move(masks_of_stalk), members.size(), params, result);
  }
  return result;
}

FillDbscanResult dbscan_3d_stalks(const std::vector<Eigen::Vector3d>& points_m,
                                  const std::vector<std::uint32_t>& mask_ids, const Eigen::Vector3d& up,
                                  const FillDbscanParams& params) {
  validate(params);
  if (!mask_ids.empty() && mask_ids.size() != points_m.size()) {
    throw StalksError(StalksErrorCode::kSizeMismatch, "dbscan_3d_stalks: " + std::to_string(mask_ids.size()) +
                                                          " mask ids for " + std::to_string(points_m.size()) + " points");
  }
  FillDbscanResult result;
  result.basis = ground_basis(up);
  result.stalk_of_point.assign(points_m.size(), FillDbscanResult::kNone);
  std::vector<std::size_t> finite;
  std::vector<Eigen::Vector3d> pts;
  for (std::size_t i = 0; i < points_m.size(); ++i) {
    if (!points_m[i].allFinite()) {
      ++result.num_non_finite;
      continue;
    }
    finite.push_back(i);
    pts.push_back(points_m[i]);
  }
  const DbscanResult db = dbscan(pts, params.segment());
  std::vector<std::vector<std::size_t>> members(static_cast<std::size_t>(db.num_clusters));
  for (std::size_t k = 0; k < pts.size(); ++k) {
    if (db.labels[k] == DbscanResult::kNoise) {
      ++result.num_segment_noise;
    } else {
      members[static_cast<std::size_t>(db.labels[k])].push_back(finite[k]);
    }
  }
  result.num_segments = members.size();
  for (auto& indices : members) {
    std::vector<std::uint32_t> masks;
    for (std::size_t i : indices) masks.push_back(mask_ids.empty() ? 0u : mask_ids[i]);
    add_stalk(points_m, std::move(indices), std::move(masks), 1, params, result);
  }
  return result;
}

double suggest_eps_m(const std::vector<Eigen::Vector3d>& points_m, int min_points, double quantile) {
  if (min_points < 1) {
    throw StalksError(StalksErrorCode::kInvalidParameter, "suggest_eps_m: min_points must be >= 1");
  }
  if (!(quantile >= 0.0 && quantile <= 1.0)) {
    throw StalksError(StalksErrorCode::kInvalidParameter, "suggest_eps_m: quantile must be in [0, 1]");
  }
  std::vector<Eigen::Vector3d> finite;
  finite.reserve(points_m.size());
  for (const auto& p : points_m) {
    if (p.allFinite()) finite.push_back(p);
  }
  if (finite.empty()) return kNaN;
  std::vector<double> d = k_distances_m(finite, min_points);
  std::sort(d.begin(), d.end());
  const double pos = quantile * static_cast<double>(d.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, d.size() - 1);
  return d[lo] + (pos - static_cast<double>(lo)) * (d[hi] - d[lo]);
}

}  // namespace cornfusion::stalks
