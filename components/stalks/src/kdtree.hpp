// A static kd-tree over D-dimensional double points, for DBSCAN's fixed-radius queries (dbscan.cpp,
// k_distance in fill_dbscan.cpp). Private to cornfusion_stalks.
//
// Exactness: a point p is within radius r of q iff sum_d (p_d - q_d)^2 <= r * r, summed in dimension
// order in double: the same arithmetic as scikit-learn's kd-tree / ball-tree radius queries (squared
// "reduced" Euclidean distance against r * r), so both agree on every tie. Subtrees are pruned only if
// the squared distance along the split axis alone exceeds r * r; with IEEE rounding the full sum of a
// point beyond the split plane is at least that, so pruning never drops a point the brute-force test
// would keep.
//
// Marks (for DBSCAN's expansion): mark(i) takes point i out of radius_unmarked() queries; every node
// counts its unmarked points, so a query skips whole subtrees that are done. In a dense cluster most
// of a core point's neighbourhood is already labelled when it is expanded: this keeps the expansion
// near O(n log n) instead of O(n x neighbours).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <vector>

namespace cornfusion::stalks::detail {

template <int D>
class KdTree {
 public:
  using Point = std::array<double, D>;

  /// Builds over `points` (copied, reordered internally). Empty input gives an empty tree.
  explicit KdTree(std::vector<Point> points) : points_(std::move(points)) {
    order_.resize(points_.size());
    std::iota(order_.begin(), order_.end(), std::size_t{0});
    if (!points_.empty()) {
      nodes_.reserve(2 * points_.size() / kLeafSize + 2);
      build(0, points_.size());
    }
    // Points in tree order, for locality in the leaves.
    sorted_.resize(points_.size());
    position_.resize(points_.size());
    for (std::size_t i = 0; i < order_.size(); ++i) {
      sorted_[i] = points_[order_[i]];
      position_[order_[i]] = i;
    }
    leaf_of_.assign(points_.size(), 0);
    unmarked_.resize(nodes_.size());
    for (std::size_t id = 0; id < nodes_.size(); ++id) {
      const Node& n = nodes_[id];
      unmarked_[id] = static_cast<std::uint32_t>(n.end - n.begin);
      if (n.axis == kLeaf) {
        for (std::size_t i = n.begin; i < n.end; ++i) leaf_of_[i] = static_cast<std::uint32_t>(id);
      }
    }
    marked_.assign(points_.size(), 0);
  }

  /// Takes point `index` (input order) out of radius_unmarked(). Marking twice is a no-op.
  void mark(std::size_t index) {
    const std::size_t pos = position_[index];
    if (marked_[pos]) return;
    marked_[pos] = 1;
    for (std::uint32_t id = leaf_of_[pos];; id = nodes_[id].parent) {
      --unmarked_[id];
      if (id == 0) break;
    }
  }

  /// As radius(), over the unmarked points only.
  template <typename Visit>
  void radius_unmarked(const Point& q, double r2, Visit&& visit) const {
    if (nodes_.empty()) return;
    visit_unmarked(0, q, r2, visit);
  }

  std::size_t size() const noexcept { return points_.size(); }
  const Point& point(std::size_t i) const { return points_[i]; }

  static double squared_distance(const Point& a, const Point& b) noexcept {
    double s = 0.0;
    for (int d = 0; d < D; ++d) {
      const double t = a[static_cast<std::size_t>(d)] - b[static_cast<std::size_t>(d)];
      s += t * t;
    }
    return s;
  }

  /// Calls visit(index) for every point within r2 (squared radius) of q, in no particular order.
  template <typename Visit>
  void radius(const Point& q, double r2, Visit&& visit) const {
    if (nodes_.empty()) return;
    visit_radius(0, q, r2, visit);
  }

  /// The number of points within r2 of q, counting stops at `limit`.
  std::size_t count_radius(const Point& q, double r2, std::size_t limit) const {
    std::size_t n = 0;
    if (!nodes_.empty() && limit > 0) count_node(0, q, r2, limit, n);
    return n;
  }

  /// The squared distances of the k nearest points to q (q itself included if it is in the tree),
  /// ascending; fewer if the tree holds fewer than k points.
  std::vector<double> k_nearest_squared(const Point& q, std::size_t k) const {
    std::vector<double> heap;  // max-heap of the best k
    heap.reserve(k + 1);
    if (!nodes_.empty() && k > 0) knn_node(0, q, k, heap);
    std::sort(heap.begin(), heap.end());
    return heap;
  }

 private:
  static constexpr std::size_t kLeafSize = 12;
  static constexpr std::uint32_t kLeaf = 0xffffffffu;

  struct Node {
    std::size_t begin = 0, end = 0;  ///< range in order_ / sorted_
    double split = 0.0;
    std::uint32_t axis = kLeaf;      ///< kLeaf for a leaf
    std::uint32_t left = 0, right = 0;
    std::uint32_t parent = 0;
  };

  std::uint32_t build(std::size_t begin, std::size_t end, std::uint32_t parent = 0) {
    const auto id = static_cast<std::uint32_t>(nodes_.size());
    nodes_.push_back(Node{begin, end, 0.0, kLeaf, 0, 0, parent});
    if (end - begin <= kLeafSize) return id;
    // Split the widest axis at the median.
    Point lo = points_[order_[begin]], hi = lo;
    for (std::size_t i = begin; i < end; ++i) {
      const Point& p = points_[order_[i]];
      for (std::size_t d = 0; d < static_cast<std::size_t>(D); ++d) {
        lo[d] = std::min(lo[d], p[d]);
        hi[d] = std::max(hi[d], p[d]);
      }
    }
    std::size_t axis = 0;
    for (std::size_t d = 1; d < static_cast<std::size_t>(D); ++d) {
      if (hi[d] - lo[d] > hi[axis] - lo[axis]) axis = d;
    }
    if (!(hi[axis] > lo[axis])) return id;  // all points equal: one leaf
    const std::size_t mid = begin + (end - begin) / 2;
    std::nth_element(order_.begin() + static_cast<std::ptrdiff_t>(begin), order_.begin() + static_cast<std::ptrdiff_t>(mid),
                     order_.begin() + static_cast<std::ptrdiff_t>(end),
                     [&](std::size_t a, std::size_t b) { return points_[a][axis] < points_[b][axis]; });
    // Left: [begin, mid) with coordinate <= split; right: [mid, end) with coordinate >= split.
    const double split = points_[order_[mid]][axis];
    const std::uint32_t left = build(begin, mid, id);
    const std::uint32_t right = build(mid, end, id);
    Node& n = nodes_[id];
    n.split = split;
    n.axis = static_cast<std::uint32_t>(axis);
    n.left = left;
    n.right = right;
    return id;
  }

  template <typename Visit>
  void visit_radius(std::uint32_t id, const Point& q, double r2, Visit& visit) const {
    const Node& n = nodes_[id];
    if (n.axis == kLeaf) {
      for (std::size_t i = n.begin; i < n.end; ++i) {
        if (squared_distance(sorted_[i], q) <= r2) visit(order_[i]);
      }
      return;
    }
    const double diff = q[n.axis] - n.split;
    const double d2 = diff * diff;
    if (diff <= 0.0) {
      visit_radius(n.left, q, r2, visit);
      if (d2 <= r2) visit_radius(n.right, q, r2, visit);
    } else {
      visit_radius(n.right, q, r2, visit);
      if (d2 <= r2) visit_radius(n.left, q, r2, visit);
    }
  }

  template <typename Visit>
  void visit_unmarked(std::uint32_t id, const Point& q, double r2, Visit& visit) const {
    if (unmarked_[id] == 0) return;
    const Node& n = nodes_[id];
    if (n.axis == kLeaf) {
      for (std::size_t i = n.begin; i < n.end; ++i) {
        if (!marked_[i] && squared_distance(sorted_[i], q) <= r2) visit(order_[i]);
      }
      return;
    }
    const double diff = q[n.axis] - n.split;
    const double d2 = diff * diff;
    const std::uint32_t near = diff <= 0.0 ? n.left : n.right, far = diff <= 0.0 ? n.right : n.left;
    visit_unmarked(near, q, r2, visit);
    if (d2 <= r2) visit_unmarked(far, q, r2, visit);
  }

  void count_node(std::uint32_t id, const Point& q, double r2, std::size_t limit, std::size_t& count) const {
    const Node& n = nodes_[id];
    if (n.axis == kLeaf) {
      for (std::size_t i = n.begin; i < n.end && count < limit; ++i) {
        if (squared_distance(sorted_[i], q) <= r2) ++count;
      }
      return;
    }
    const double diff = q[n.axis] - n.split;
    const double d2 = diff * diff;
    const std::uint32_t near = diff <= 0.0 ? n.left : n.right, far = diff <= 0.0 ? n.right : n.left;
    count_node(near, q, r2, limit, count);
    if (count < limit && d2 <= r2) count_node(far, q, r2, limit, count);
  }

  void knn_node(std::uint32_t id, const Point& q, std::size_t k, std::vector<double>& heap) const {
    const Node& n = nodes_[id];
    if (n.axis == kLeaf) {
      for (std::size_t i = n.begin; i < n.end; ++i) {
        const double d2 = squared_distance(sorted_[i], q);
        if (heap.size() < k) {
          heap.push_back(d2);
          std::push_heap(heap.begin(), heap.end());
        } else if (d2 < heap.front()) {
          std::pop_heap(heap.begin(), heap.end());
          heap.back() = d2;
          std::push_heap(heap.begin(), heap.end());
        }
      }
      return;
    }
    const double diff = q[n.axis] - n.split;
    const std::uint32_t near = diff <= 0.0 ? n.left : n.right, far = diff <= 0.0 ? n.right : n.left;
    knn_node(near, q, k, heap);
    if (heap.size() < k || diff * diff <= heap.front()) knn_node(far, q, k, heap);
  }

  std::vector<Point> points_;   ///< input order
  std::vector<Point> sorted_;   ///< tree order
  std::vector<std::size_t> order_;  ///< tree position -> input index
  std::vector<std::size_t> position_;  ///< input index -> tree position
  std::vector<std::uint32_t> leaf_of_;  ///< tree position -> its leaf node
  std::vector<std::uint32_t> unmarked_;  ///< per node
  std::vector<std::uint8_t> marked_;     ///< per tree position
  std::vector<Node> nodes_;
};

}  // namespace cornfusion::stalks::detail
