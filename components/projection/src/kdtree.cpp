#include "cornfusion/projection/kdtree.hpp"

#include <algorithm>
#include <numeric>

namespace cornfusion::projection {
namespace {
constexpr uint32_t kLeafSize = 8;
}

KdTree3::KdTree3(const std::vector<Eigen::Vector3f>& points) : points_(points), order_(points.size()) {
  std::iota(order_.begin(), order_.end(), 0u);
  if (!points_.empty()) {
    nodes_.reserve(2 * points_.size() / kLeafSize + 1);
    build(0, static_cast<uint32_t>(points_.size()));
  }
}

uint32_t KdTree3::build(uint32_t begin, uint32_t end) {
  const auto id = static_cast<uint32_t>(nodes_.size());
  nodes_.emplace_back();
  if (end - begin <= kLeafSize) {
    nodes_[id].begin = begin;
    nodes_[id].end = end;
    return id;
  }
  Eigen::Vector3f lo = points_[order_[begin]], hi = lo;
  for (uint32_t i = begin + 1; i < end; ++i) {
    lo = lo.cwiseMin(points_[order_[i]]);
    hi = hi.cwiseMax(points_[order_[i]]);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const uint32_t mid = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](uint32_t a, uint32_t b) { return points_[a][axis] < points_[b][axis]; });
  const float split = points_[order_[mid]][axis];
  const uint32_t left = build(begin, mid);
  const uint32_t right = build(mid, end);
  Node& n = nodes_[id];
  n.axis = axis;
  n.split = split;
  n.left = left;
  n.right = right;
  return id;
}

void KdTree3::radius_search(const Eigen::Vector3f& q, float radius, std::vector<uint32_t>& out) const {
  out.clear();
  if (nodes_.empty() || !(radius > 0.0f)) return;
  const float r2 = radius * radius;
  uint32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (n.axis < 0) {
      for (uint32_t i = n.begin; i < n.end; ++i) {
        const uint32_t k = order_[i];
        if ((points_[k] - q).squaredNorm() < r2) out.push_back(k);
      }
      continue;
    }
    // Left holds coordinates <= split, right >= split (the median may sit on both sides' boundary).
    const float d = q[n.axis] - n.split;
    if (d - radius <= 0.0f) stack[top++] = n.left;
    if (d + radius >= 0.0f) stack[top++] = n.right;
  }
}

}  // namespace cornfusion::projection
