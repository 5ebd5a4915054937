// Delaunay triangulation: incremental insertion with Bowyer-Watson cavities, in Hilbert-curve order.
//
// The unique points are sorted along a Hilbert curve over their bounding box (consecutive points are
// close, so the walk that locates each one is short), the first non-degenerate triangle starts the
// triangulation, and every other point p is inserted:
//   locate: a visibility walk from the last new triangle, crossing any edge p is strictly beyond,
//     ends in the (closed) triangle containing p, or in a ghost triangle when p is outside the hull;
//   cavity: depth-first search from there over the triangles in conflict with p:
//     real (a, b, c): p strictly inside the circumcircle (incircle > 0);
//     ghost (a, b, inf): p strictly left of a->b (outside the hull), or on the open segment ab;
//   retriangulate: with exact predicates the cavity is star-shaped from p; its boundary edges joined
//     to p replace it (k cavity triangles -> k + 2 new ones).
// Points exactly on a circumcircle are not in conflict, so cocircular sets get one valid Delaunay
// triangulation. The walk terminates in any Delaunay triangulation (Edelsbrunner 1990).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <utility>

#include "cornfusion/ranging/delaunay.hpp"
#include "cornfusion/ranging/predicates.hpp"
#include "triangulation.hpp"

namespace cornfusion::ranging {
namespace detail {
namespace {

class Inserter {
 public:
  Inserter(const std::vector<Eigen::Vector2d>& points, std::vector<Triangle>& triangles)
      : p_(points), t_(triangles), start_of_(points.size() + 1, -1),
        end_of_(points.size() + 1, -1), vertex_stamp_(points.size() + 1, 0) {}

  /// The first triangle a, b, c (counter-clockwise) and its three ghosts.
  void initialise(int a, int b, int c) {
    t_.resize(4);
    t_[0].v = {a, b, c};
    t_[0].n = {1, 2, 3};
    t_[1].v = {c, b, kInfinite};  // across b->c
    t_[1].n = {3, 2, 0};
    t_[2].v = {a, c, kInfinite};  // across c->a
    t_[2].n = {1, 3, 0};
    t_[3].v = {b, a, kInfinite};  // across a->b
    t_[3].n = {2, 1, 0};
    last_ = 0;
  }

  void insert(int p) {
    ++stamp_;
    mark_.resize(t_.size(), 0);
    conflict_.resize(t_.size(), 0);
    const int start = locate(p);
    if (!in_conflict(start, p)) throw std::logic_error("delaunay_2d: located triangle not in conflict (internal error)");
    cavity_.clear();
    boundary_.clear();
    stack_.assign(1, start);
    mark_[start] = stamp_;
    conflict_[start] = 1;
    while (!stack_.empty()) {
      const int t = stack_.back();
      stack_.pop_back();
      cavity_.push_back(t);
      for (int i = 0; i < 3; ++i) {
        const int nb = t_[t].n[i];
        if (mark_[nb] != stamp_) {
          mark_[nb] = stamp_;
          conflict_[nb] = in_conflict(nb, p) ? 1 : 0;
          if (conflict_[nb]) stack_.push_back(nb);
        }
        if (!conflict_[nb]) {
          const Triangle& out = t_[nb];
          const int back = out.n[0] == t ? 0 : (out.n[1] == t ? 1 : 2);
          boundary_.push_back({t_[t].v[(i + 1) % 3], t_[t].v[(i + 2) % 3], nb, back});
        }
      }
    }
    // New triangles: cavity slots reused, two appended.
    new_.clear();
    for (std::size_t i = 0; i < boundary_.size(); ++i) {
      int slot = 0;
      if (i < cavity_.size()) {
        slot = cavity_[i];
      } else {
        slot = static_cast<int>(t_.size());
        t_.emplace_back();
      }
      new_.push_back(slot);
    }
    for (std::size_t i = 0; i < boundary_.size(); ++i) {
      const Edge& e = boundary_[i];
      Triangle tri;
      int outside_index = 2;
      if (e.a == kInfinite) {
        tri.v = {e.b, p, kInfinite};
        outside_index = 1;
      } else if (e.b == kInfinite) {
        tri.v = {p, e.a, kInfinite};
        outside_index = 0;
      } else {
        tri.v = {e.a, e.b, p};
      }
      tri.n[outside_index] = e.outside;
      t_[new_[i]] = tri;
      t_[e.outside].n[e.back] = new_[i];
      vertex_stamp_[e.a + 1] = stamp_;
      start_of_[e.a + 1] = new_[i];
      end_of_[e.b + 1] = new_[i];
    }
    for (std::size_t i = 0; i < boundary_.size(); ++i) {
      const Edge& e = boundary_[i];
      Triangle& tri = t_[new_[i]];
      if (vertex_stamp_[e.b + 1] != stamp_) throw std::logic_error("delaunay_2d: open cavity (internal error)");
      tri.n[tri.index_of(e.a)] = start_of_[e.b + 1];  // across (b, p)
      tri.n[tri.index_of(e.b)] = end_of_[e.a + 1];    // across (p, a)
    }
    last_ = new_[0];
  }

 private:
  struct Edge {
    int a, b;     ///< the cavity is left of a->b
    int outside;  ///< the triangle across, not in conflict
    int back;     ///< the index in `outside` of its edge back into the cavity
                  ///< (slots are reused: an id alone could already name a new triangle)
  };

  /// Visibility walk from the last new triangle (see the file comment).
  int locate(int p) {
    int t = last_;
    if (t_[t].ghost()) t = t_[t].n[2];
    int came_from = -1;
    for (;;) {
      const Triangle& tri = t_[t];
      if (tri.ghost()) return t;
      int next = -1;
      const int offset = static_cast<int>(walk_steps_++ % 3);  // vary the first edge tried
      for (int k = 0; k < 3 && next < 0; ++k) {
        const int i = (k + offset) % 3;
        if (tri.n[i] == came_from) continue;
        if (orient2d_sign(p_[tri.v[(i + 1) % 3]], p_[tri.v[(i + 2) % 3]], p_[p]) < 0) next = tri.n[i];
      }
      if (next < 0) return t;
      came_from = t;
      t = next;
    }
  }

  bool in_conflict(int t, int p) const {
    const Triangle& tri = t_[t];
    if (tri.ghost()) {
      const Eigen::Vector2d& a = p_[tri.v[0]];
      const Eigen::Vector2d& b = p_[tri.v[1]];
      const Eigen::Vector2d& q = p_[p];
      const int side = orient2d_sign(a, b, q);
      if (side != 0) return side > 0;
      // On the hull edge's line: in conflict only on the open segment.
      return (q - a).dot(b - a) > 0.0 && (q - b).dot(a - b) > 0.0;
    }
    return incircle_sign(p_[tri.v[0]], p_[tri.v[1]], p_[tri.v[2]], p_[p]) > 0;
  }

  const std::vector<Eigen::Vector2d>& p_;
  std::vector<Triangle>& t_;
  std::vector<unsigned> mark_;
  std::vector<char> conflict_;
  std::vector<int> start_of_, end_of_;  ///< per vertex + 1: new triangle whose boundary edge starts / ends there
  std::vector<unsigned> vertex_stamp_;
  unsigned stamp_ = 0;
  int last_ = 0;  ///< a triangle made by the last insertion
  std::uint64_t walk_steps_ = 0;
  std::vector<int> cavity_, stack_, new_;
  std::vector<Edge> boundary_;
};

/// Position of cell (x, y) along the Hilbert curve filling a 2^16 x 2^16 grid.
std::uint32_t hilbert_key(std::uint32_t x, std::uint32_t y) {
  std::uint32_t d = 0;
  for (std::uint32_t s = 1u << 15; s > 0; s >>= 1) {
    const std::uint32_t rx = (x & s) ? 1u : 0u;
    const std::uint32_t ry = (y & s) ? 1u : 0u;
    d += s * s * ((3u * rx) ^ ry);
    if (ry == 0) {  // rotate the quadrant
      if (rx == 1) {
        x = s - 1 - (x & (s - 1));
        y = s - 1 - (y & (s - 1));
      }
      std::swap(x, y);
    }
  }
  return d;
}

/// Sorts `ids` along a Hilbert curve over the points' bounding box (ties: by id).
void hilbert_sort(const std::vector<Eigen::Vector2d>& points, std::vector<int>& ids) {
  Eigen::Vector2d lo = points[ids[0]], hi = points[ids[0]];
  for (const int i : ids) {
    lo = lo.cwiseMin(points[i]);
    hi = hi.cwiseMax(points[i]);
  }
  const double extent = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  const double scale = extent > 0.0 ? 65535.0 / extent : 0.0;
  std::vector<std::pair<std::uint32_t, int>> keyed;
  keyed.reserve(ids.size());
  for (const int i : ids) {
    const auto cell = [&](double v, double origin) {
      return static_cast<std::uint32_t>(std::min(65535.0, std::max(0.0, (v - origin) * scale)));
    };
    keyed.emplace_back(hilbert_key(cell(points[i].x(), lo.x()), cell(points[i].y(), lo.y())), i);
  }
  std::sort(keyed.begin(), keyed.end());
  for (std::size_t k = 0; k < ids.size(); ++k) ids[k] = keyed[k].second;
}

}  // namespace

Triangulation triangulate(const std::vector<Eigen::Vector2d>& points_m) {
  if (points_m.size() > (std::size_t{1} << 30)) throw std::length_error("delaunay_2d: more than 2^30 points");
  Triangulation result;
  const std::size_t n = points_m.size();
  result.canonical_index.assign(n, kNoIndex);
  std::vector<int> order;
  order.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isfinite(points_m[i].x()) && std::isfinite(points_m[i].y())) {
      order.push_back(static_cast<int>(i));
    } else {
      ++result.num_non_finite_points;
    }
  }
  const auto less = [&](int a, int b) {
    const Eigen::Vector2d& pa = points_m[a];
    const Eigen::Vector2d& pb = points_m[b];
    if (pa.x() != pb.x()) return pa.x() < pb.x();
    if (pa.y() != pb.y()) return pa.y() < pb.y();
    return a < b;
  };
  std::sort(order.begin(), order.end(), less);
  std::vector<int> unique;
  unique.reserve(order.size());
  for (const int i : order) {
    if (!unique.empty() && points_m[unique.back()] == points_m[i]) {
      result.canonical_index[i] = static_cast<std::size_t>(unique.back());
      ++result.num_duplicate_points;
    } else {
      unique.push_back(i);
      result.canonical_index[i] = static_cast<std::size_t>(i);
    }
  }
  result.num_unique_points = unique.size();
  if (unique.size() < 3) return result;
  hilbert_sort(points_m, unique);
  std::size_t k = 2;
  while (k < unique.size() && orient2d_sign(points_m[unique[0]], points_m[unique[1]], points_m[unique[k]]) == 0) ++k;
  if (k == unique.size()) {
    result.collinear = true;
    return result;
  }
  result.triangles.reserve(2 * unique.size() + 4);
  Inserter sweep(points_m, result.triangles);
  if (orient2d_sign(points_m[unique[0]], points_m[unique[1]], points_m[unique[k]]) > 0) {
    sweep.initialise(unique[0], unique[1], unique[k]);
  } else {
    sweep.initialise(unique[1], unique[0], unique[k]);
  }
  for (std::size_t i = 2; i < unique.size(); ++i)
    if (i != k) sweep.insert(unique[i]);
  return result;
}

}  // namespace detail

DelaunayTriangulation delaunay_2d(const std::vector<Eigen::Vector2d>& points_m) {
  detail::Triangulation full = detail::triangulate(points_m);
  DelaunayTriangulation result;
  for (const detail::Triangle& tri : full.triangles) {
    if (tri.ghost()) continue;
    result.triangles.push_back({static_cast<std::size_t>(tri.v[0]), static_cast<std::size_t>(tri.v[1]),
                                static_cast<std::size_t>(tri.v[2])});
  }
  result.canonical_index = std::move(full.canonical_index);
  result.num_unique_points = full.num_unique_points;
  result.num_duplicate_points = full.num_duplicate_points;
  result.num_non_finite_points = full.num_non_finite_points;
  result.collinear = full.collinear;
  return result;
}

}  // namespace cornfusion::ranging
