#include "cornfusion/projection/euclidean_cluster.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "cornfusion/projection/kdtree.hpp"

namespace cornfusion::projection {

std::vector<std::vector<uint32_t>> euclidean_clusters(const std::vector<Eigen::Vector3f>& points,
                                                      const ClusterOptions& o) {
  if (!std::isfinite(o.tolerance_m) || !(o.tolerance_m > 0.0)) {
    throw std::invalid_argument("ClusterOptions.tolerance_m must be > 0 and finite");
  }
  if (o.min_points > o.max_points) throw std::invalid_argument("ClusterOptions.min_points > max_points");
  std::vector<std::vector<uint32_t>> clusters;
  if (points.empty()) return clusters;
  // Non-finite points are left out of the tree and never seed a cluster.
  std::vector<Eigen::Vector3f> finite;
  std::vector<uint32_t> index_of;
  finite.reserve(points.size());
  index_of.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (points[i].allFinite()) {
      finite.push_back(points[i]);
      index_of.push_back(static_cast<uint32_t>(i));
    }
  }
  const KdTree3 tree(finite);
  const auto radius = static_cast<float>(o.tolerance_m);
  std::vector<char> done(finite.size(), 0);
  std::vector<uint32_t> queue, found;
  for (std::size_t seed = 0; seed < finite.size(); ++seed) {
    if (done[seed]) continue;
    queue.clear();
    queue.push_back(static_cast<uint32_t>(seed));
    done[seed] = 1;
    for (std::size_t head = 0; head < queue.size(); ++head) {
      tree.radius_search(finite[queue[head]], radius, found);
      for (uint32_t k : found) {
        if (!done[k]) {
          done[k] = 1;
          queue.push_back(k);
        }
      }
    }
    if (queue.size() < o.min_points || queue.size() > o.max_points) continue;
    std::vector<uint32_t> c;
    c.reserve(queue.size());
    for (uint32_t k : queue) c.push_back(index_of[k]);
    std::sort(c.begin(), c.end());
    clusters.push_back(std::move(c));
  }
  std::stable_sort(clusters.begin(), clusters.end(),
                   [](const auto& a, const auto& b) { return a.size() > b.size(); });  // seeds ascend: ties by index
  return clusters;
}

MainClusterRule main_cluster_rule(const std::string& name) {
  if (name == "largest") return MainClusterRule::kLargest;
  if (name == "nearest") return MainClusterRule::kNearest;
  throw std::invalid_argument("main cluster rule '" + name + "' (largest, nearest)");
}

int main_cluster(const std::vector<Eigen::Vector3f>& points, const std::vector<std::vector<uint32_t>>& clusters,
                 MainClusterRule rule) {
  int best = -1;
  double best_z = 0.0;
  std::size_t best_n = 0;
  for (std::size_t i = 0; i < clusters.size(); ++i) {
    const auto& c = clusters[i];
    if (c.empty()) continue;
    double z = 0.0;
    for (uint32_t k : c) z += static_cast<double>(points[k].z());
    z /= static_cast<double>(c.size());
    bool better = best < 0;
    if (!better) {
      if (rule == MainClusterRule::kLargest) {
        better = c.size() > best_n || (c.size() == best_n && z < best_z);
      } else {
        better = z < best_z || (z == best_z && c.size() > best_n);
      }
    }
    if (better) {
      best = static_cast<int>(i);
      best_z = z;
      best_n = c.size();
    }
  }
  return best;
}

}  // namespace cornfusion::projection
