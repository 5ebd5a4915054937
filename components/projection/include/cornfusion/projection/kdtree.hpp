// A static 3D kd-tree for radius searches (the Euclidean clustering of paper 2.3 / eq. 3).
// Built once over a point set (split on the widest axis at the median, leaves of <= 8 points); the points
// are copied, so the input may go away.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace cornfusion::projection {

class KdTree3 {
 public:
  /// @pre every point finite (non-finite points are never found).
  explicit KdTree3(const std::vector<Eigen::Vector3f>& points);

  /// Replaces `out` with the indices of the points p with |p - query| < radius (strictly; eq. 3 distance),
  /// in no particular order. radius <= 0 or an empty tree: empty.
  void radius_search(const Eigen::Vector3f& query, float radius, std::vector<uint32_t>& out) const;

  std::size_t size() const noexcept { return points_.size(); }

 private:
  struct Node {
    float split = 0.0f;
    int axis = -1;          // -1: leaf
    uint32_t begin = 0, end = 0;  // leaf: index range in order_
    uint32_t left = 0, right = 0;
  };
  uint32_t build(uint32_t begin, uint32_t end);

  std::vector<Eigen::Vector3f> points_;
  std::vector<uint32_t> order_;
  std::vector<Node> nodes_;
};

}  // namespace cornfusion::projection
