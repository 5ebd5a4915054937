// Alpha shape: filter the Delaunay triangles by circumradius, group the kept ones into edge-connected
// components, trace each component's boundary.
//
// Ring tracing is topological, on the full triangulation (ghost triangles included, so the star of
// every vertex is a closed cycle): a boundary edge u->v has its component's triangle on the left.
// The next edge is found by turning counter-clockwise around v through the triangles that are not in
// this component, starting from the one right of u->v, until a triangle of the component is met: its
// edge v->w is next. Walking through the outside splits rings where one outside face touches another
// (hole touching hole or shell), and treating other components as outside keeps components apart, so
// every ring is simple. Each component has exactly one counter-clockwise ring (its shell, the one with
// the largest signed area); the others are its holes.
#include "cornfusion/ranging/alpha_shape.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "triangulation.hpp"

namespace cornfusion::ranging {
namespace {

double triangle_area_m2(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Eigen::Vector2d ab = b - a, ac = c - a;
  return 0.5 * std::fabs(ab.x() * ac.y() - ab.y() * ac.x());
}

double ring_signed_area_m2(const std::vector<Eigen::Vector2d>& points, const std::vector<std::size_t>& ring) {
  const Eigen::Vector2d& o = points[ring.front()];
  double twice = 0.0;
  for (std::size_t i = 1; i + 1 < ring.size(); ++i) {
    const Eigen::Vector2d a = points[ring[i]] - o, b = points[ring[i + 1]] - o;
    twice += a.x() * b.y() - a.y() * b.x();
  }
  return 0.5 * twice;
}

void rotate_to_smallest(std::vector<std::size_t>& ring) {
  std::rotate(ring.begin(), std::min_element(ring.begin(), ring.end()), ring.end());
}

}  // namespace

double circumradius_m(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Eigen::Vector2d ab = b - a, ac = c - a, bc = c - b;
  const double twice_area = std::fabs(ab.x() * ac.y() - ab.y() * ac.x());
  if (twice_area == 0.0) return std::numeric_limits<double>::infinity();
  return ab.norm() * bc.norm() * ac.norm() / (2.0 * twice_area);
}

AlphaShape alpha_shape_2d(const std::vector<Eigen::Vector2d>& points_m, const AlphaShapeOptions& options) {
  if (!(options.alpha_radius_m > 0.0))
    throw std::invalid_argument("alpha_shape_2d: alpha_radius_m must be > 0 (+inf for the convex hull), got " +
                                std::to_string(options.alpha_radius_m));
  detail::Triangulation tri = detail::triangulate(points_m);
  AlphaShape shape;
  shape.canonical_index = std::move(tri.canonical_index);
  shape.num_unique_points = tri.num_unique_points;
  shape.num_duplicate_points = tri.num_duplicate_points;
  shape.num_non_finite_points = tri.num_non_finite_points;
  shape.collinear = tri.collinear;
  const std::vector<detail::Triangle>& t = tri.triangles;
  const int num_triangles = static_cast<int>(t.size());

  // Keep by circumradius; area per kept triangle.
  std::vector<int> component(t.size(), -1);  // -2: kept, not yet labelled
  std::vector<double> area(t.size(), 0.0);
  for (int i = 0; i < num_triangles; ++i) {
    if (t[i].ghost()) continue;
    ++shape.num_delaunay_triangles;
    const Eigen::Vector2d& a = points_m[t[i].v[0]];
    const Eigen::Vector2d& b = points_m[t[i].v[1]];
    const Eigen::Vector2d& c = points_m[t[i].v[2]];
    if (circumradius_m(a, b, c) <= options.alpha_radius_m) {
      component[i] = -2;
      area[i] = triangle_area_m2(a, b, c);
      shape.area_m2 += area[i];
      shape.triangles.push_back({static_cast<std::size_t>(t[i].v[0]), static_cast<std::size_t>(t[i].v[1]),
                                 static_cast<std::size_t>(t[i].v[2])});
    }
  }

  // Edge-connected components (flood fill over kept neighbours).
  std::vector<double> component_area;
  std::vector<int> stack;
  for (int seed = 0; seed < num_triangles; ++seed) {
    if (component[seed] != -2) continue;
    const int id = static_cast<int>(component_area.size());
    component_area.push_back(0.0);
    component[seed] = id;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const int cur = stack.back();
      stack.pop_back();
      component_area[id] += area[cur];
      for (const int nb : t[cur].n) {
        if (component[nb] == -2) {
          component[nb] = id;
          stack.push_back(nb);
        }
      }
    }
  }

  // Rings: every boundary edge (kept triangle, edge index) once.
  std::vector<std::vector<std::vector<std::size_t>>> rings(component_area.size());
  std::vector<char> visited(3 * t.size(), 0);
  for (int t0 = 0; t0 < num_triangles; ++t0) {
    if (component[t0] < 0) continue;
    const int id = component[t0];
    for (int i0 = 0; i0 < 3; ++i0) {
      if (component[t[t0].n[i0]] == id || visited[3 * t0 + i0]) continue;
      std::vector<std::size_t> ring;
      int cur = t0, edge = i0;
      while (!visited[3 * cur + edge]) {
        visited[3 * cur + edge] = 1;
        const int u = t[cur].v[(edge + 1) % 3];
        const int v = t[cur].v[(edge + 2) % 3];
        ring.push_back(static_cast<std::size_t>(u));
        // Turn counter-clockwise around v through the outside, starting right of u->v.
        int r = t[cur].n[edge];
        for (;;) {
          const int j = t[r].index_of(v);
          const int s = t[r].n[(j + 1) % 3];  // across the edge (r.v[j+2] -> v)
          if (component[s] == id) {
            cur = s;
            edge = (t[s].index_of(v) + 2) % 3;  // s's edge v -> w
            break;
          }
          r = s;
        }
      }
      if (cur != t0 || edge != i0) throw std::logic_error("alpha_shape_2d: ring did not close (internal error)");
      rings[id].push_back(std::move(ring));
    }
  }

  for (std::size_t id = 0; id < rings.size(); ++id) {
    IndexPolygon polygon;
    polygon.area_m2 = component_area[id];
    std::size_t shell = 0;
    double best = -std::numeric_limits<double>::infinity();
    for (std::size_t r = 0; r < rings[id].size(); ++r) {
      const double signed_area = ring_signed_area_m2(points_m, rings[id][r]);
      if (signed_area > best) {
        best = signed_area;
        shell = r;
      }
    }
    for (std::size_t r = 0; r < rings[id].size(); ++r) {
      rotate_to_smallest(rings[id][r]);
      if (r == shell) {
        polygon.outer = std::move(rings[id][r]);
      } else {
        polygon.holes.push_back(std::move(rings[id][r]));
      }
    }
    std::sort(polygon.holes.begin(), polygon.holes.end(),
              [](const auto& a, const auto& b) { return a.front() < b.front(); });
    shape.polygons.push_back(std::move(polygon));
  }
  std::sort(shape.polygons.begin(), shape.polygons.end(), [](const IndexPolygon& a, const IndexPolygon& b) {
    if (a.area_m2 != b.area_m2) return a.area_m2 > b.area_m2;
    return a.outer.front() < b.outer.front();
  });
  return shape;
}

std::vector<std::size_t> boundary_vertices(const AlphaShape& shape) {
  std::vector<std::size_t> out;
  for (const IndexPolygon& polygon : shape.polygons) {
    out.insert(out.end(), polygon.outer.begin(), polygon.outer.end());
    for (const auto& hole : polygon.holes) out.insert(out.end(), hole.begin(), hole.end());
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace cornfusion::ranging
