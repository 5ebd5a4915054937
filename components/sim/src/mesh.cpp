// Meshing of the field model.
#include "cornfusion/sim/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <Eigen/Geometry>

namespace cornfusion::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument(what); }

Eigen::Vector3f to_f(const Eigen::Vector3d& v) { return v.cast<float>(); }

uint32_t u32(std::size_t v) { return static_cast<uint32_t>(v); }

void label(TriangleMesh& m, std::size_t from, uint32_t instance_id, uint8_t object_class, uint32_t plant_id) {
  const std::size_t n = m.triangles.size();
  m.instance_ids.resize(n, instance_id);
  m.object_classes.resize(n, object_class);
  m.plant_ids.resize(n, plant_id);
  for (std::size_t k = from; k < n; ++k) {
    m.instance_ids[k] = instance_id;
    m.object_classes[k] = object_class;
    m.plant_ids[k] = plant_id;
  }
}

/// Unit vector ⟂ t, deterministic.
Eigen::Vector3d any_perpendicular(const Eigen::Vector3d& t) {
  const Eigen::Vector3d a = std::abs(t.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return (a - a.dot(t) * t).normalized();
}

}  // namespace

void TriangleMesh::append(const TriangleMesh& other) {
  if (other.vertices_world.empty()) return;
  if (vertices_world.empty()) {
    *this = other;
    return;
  }
  outward_closed = outward_closed && other.outward_closed;
  if (normals_world.empty() != other.normals_world.empty())
    fail("TriangleMesh::append: one mesh has vertex normals and the other has none");
  const auto base = u32(vertices_world.size());
  vertices_world.insert(vertices_world.end(), other.vertices_world.begin(), other.vertices_world.end());
  normals_world.insert(normals_world.end(), other.normals_world.begin(), other.normals_world.end());
  triangles.reserve(triangles.size() + other.triangles.size());
  for (const auto& t : other.triangles) triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  instance_ids.insert(instance_ids.end(), other.instance_ids.begin(), other.instance_ids.end());
  object_classes.insert(object_classes.end(), other.object_classes.begin(), other.object_classes.end());
  plant_ids.insert(plant_ids.end(), other.plant_ids.begin(), other.plant_ids.end());
}

void TriangleMesh::check() const {
  const std::size_t n = triangles.size();
  if (instance_ids.size() != n || object_classes.size() != n || plant_ids.size() != n)
    fail("TriangleMesh: instance_ids, object_classes and plant_ids need one entry per triangle");
  if (!normals_world.empty() && normals_world.size() != vertices_world.size())
    fail("TriangleMesh: normals_world must be empty or have one entry per vertex");
  for (const auto& t : triangles) {
    for (uint32_t i : t) {
      if (i >= vertices_world.size()) {
        std::ostringstream os;
        os << "TriangleMesh: vertex index " << i << " out of range (" << vertices_world.size() << " vertices)";
        fail(os.str());
      }
    }
  }
  for (const auto& v : vertices_world) {
    if (!v.allFinite()) fail("TriangleMesh: non-finite vertex");
  }
}

void validate(const MeshParams& p) {
  if (p.stalk_sides < 3) fail("MeshParams.stalk_sides must be >= 3, got " + std::to_string(p.stalk_sides));
  if (p.leaf_half_samples < 1)
    fail("MeshParams.leaf_half_samples must be >= 1, got " + std::to_string(p.leaf_half_samples));
}

double stalk_tessellation_error_m(double radius_m, int sides) {
  return radius_m * (1.0 - std::cos(kPi / sides));
}

TriangleMesh mesh_stalk(const Stalk& stalk, uint32_t plant_id, const MeshParams& params) {
  validate(params);
  const std::size_t rings = stalk.axis_world.size();
  if (rings < 2) fail("mesh_stalk: the axis needs >= 2 vertices");
  if (stalk.radius_m.size() != rings) fail("mesh_stalk: radius_m needs one entry per axis vertex");
  std::vector<Eigen::Vector3d> seg_dir(rings - 1);
  std::vector<double> seg_len(rings - 1);
  for (std::size_t k = 0; k + 1 < rings; ++k) {
    const Eigen::Vector3d d = stalk.axis_world[k + 1] - stalk.axis_world[k];
    seg_len[k] = d.norm();
    if (!(seg_len[k] > 0.0)) fail("mesh_stalk: repeated axis vertex");
    seg_dir[k] = d / seg_len[k];
  }
  for (double r : stalk.radius_m) {
    if (!(r > 0.0)) fail("mesh_stalk: radii must be > 0");
  }

  const auto n = static_cast<std::size_t>(params.stalk_sides);
  TriangleMesh m;
  m.vertices_world.reserve(rings * n + n + 1);
  Eigen::Vector3d u;
  Eigen::Vector3d t_last;
  for (std::size_t k = 0; k < rings; ++k) {
    Eigen::Vector3d t;
    if (k == 0) {
      t = seg_dir.front();
    } else if (k + 1 == rings) {
      t = seg_dir.back();
    } else {
      t = (seg_dir[k - 1] + seg_dir[k]).normalized();
    }
    u = k == 0 ? any_perpendicular(t) : Eigen::Vector3d((u - u.dot(t) * t).normalized());
    const Eigen::Vector3d v = t.cross(u);
    // Taper: the cone's normal leans towards the top by dr/ds.
    const std::size_t a = k == 0 ? 0 : k - 1;
    const std::size_t b = k + 1 == rings ? k : k + 1;
    const double dr_ds = (stalk.radius_m[b] - stalk.radius_m[a]) / (stalk.axis_world[b] - stalk.axis_world[a]).norm();
    for (std::size_t j = 0; j < n; ++j) {
      const double th = 2.0 * kPi * static_cast<double>(j) / static_cast<double>(n);
      const Eigen::Vector3d radial = std::cos(th) * u + std::sin(th) * v;
      m.vertices_world.push_back(to_f(stalk.axis_world[k] + stalk.radius_m[k] * radial));
      if (params.smooth_normals) m.normals_world.push_back(to_f((radial - dr_ds * t).normalized()));
    }
    t_last = t;
  }
  for (std::size_t k = 0; k + 1 < rings; ++k) {
    for (std::size_t j = 0; j < n; ++j) {
      const uint32_t a = u32(k * n + j);
      const uint32_t b = u32(k * n + (j + 1) % n);
      const uint32_t c = u32((k + 1) * n + j);
      const uint32_t d = u32((k + 1) * n + (j + 1) % n);
      m.triangles.push_back({a, b, d});
      m.triangles.push_back({a, d, c});
    }
  }
  if (params.stalk_top_cap) {
    // Own vertices, so the cap's smooth normal is the axis direction, not the tube's radial one.
    const auto first = u32(m.vertices_world.size());
    for (std::size_t j = 0; j < n; ++j) {
      m.vertices_world.push_back(m.vertices_world[(rings - 1) * n + j]);
      if (params.smooth_normals) m.normals_world.push_back(to_f(t_last));
    }
    const auto centre = u32(m.vertices_world.size());
    m.vertices_world.push_back(to_f(stalk.axis_world.back()));
    if (params.smooth_normals) m.normals_world.push_back(to_f(t_last));
    for (std::size_t j = 0; j < n; ++j) {
      m.triangles.push_back({centre, first + u32(j), first + u32((j + 1) % n)});
    }
  }
  label(m, 0, stalk.instance_id, kClassStalk, plant_id);
  // Sides wound outward ((b - a) x (d - a) ~ the ring's radial direction), the cap towards the top;
  // without the cap the tube is open at the top (a sheath): its inside can be seen.
  m.outward_closed = params.stalk_top_cap;
  return m;
}

namespace {
/// The leaf's sheath: an open tube round the stalk (no cap), part of the same leaf instance.
TriangleMesh mesh_sheath(const Leaf& leaf, uint32_t plant_id, const MeshParams& params) {
  if (leaf.sheath_radius_m.size() != leaf.sheath_axis_world.size())
    fail("mesh_leaf: the sheath needs one radius per sheath axis vertex");
  Stalk tube;
  tube.instance_id = leaf.instance_id;
  tube.axis_world = leaf.sheath_axis_world;
  tube.radius_m = leaf.sheath_radius_m;
  MeshParams open = params;
  open.stalk_top_cap = false;
  TriangleMesh sheath = mesh_stalk(tube, plant_id, open);
  label(sheath, 0, leaf.instance_id, kClassLeaf, plant_id);
  return sheath;
}
}  // namespace

TriangleMesh mesh_leaf(const Leaf& leaf, uint32_t plant_id, const MeshParams& params) {
  validate(params);
  const std::size_t count = leaf.centreline_world.size();
  if (count < 2) fail("mesh_leaf: the centreline needs >= 2 vertices");
  if (leaf.tangent_world.size() != count || leaf.side_world.size() != count || leaf.normal_world.size() != count ||
      leaf.half_width_m.size() != count || leaf.fold_rad.size() != count || leaf.curl_rad.size() != count)
    fail("mesh_leaf: every per-vertex array needs one entry per centreline vertex");

  const auto h = static_cast<std::size_t>(params.leaf_half_samples);
  const std::size_t across = 2 * h + 1;
  const bool tip = leaf.half_width_m.back() <= 0.0;
  const std::size_t full_rings = tip ? count - 1 : count;
  TriangleMesh m;
  m.vertices_world.reserve(full_rings * across + 1);
  for (std::size_t i = 0; i < full_rings; ++i) {
    const Eigen::Vector3d& c = leaf.centreline_world[i];
    const Eigen::Vector3d& t = leaf.tangent_world[i];
    const Eigen::Vector3d& s = leaf.side_world[i];
    const Eigen::Vector3d& nrm = leaf.normal_world[i];
    const double w = std::max(0.0, leaf.half_width_m[i]);
    const double fold = leaf.fold_rad[i];
    const double curl = leaf.curl_rad[i];
    for (std::size_t q = 0; q < across; ++q) {
      const double sign = q < h ? -1.0 : 1.0;
      const double frac = static_cast<double>(q < h ? h - q : q - h) / static_cast<double>(h);
      const double tt = frac * w;
      double x = 0.0;
      double z = 0.0;
      if (w > 0.0 && std::abs(curl) > 1e-9) {
        const double k = curl / w;
        x = (std::sin(fold + k * tt) - std::sin(fold)) / k;
        z = (std::cos(fold) - std::cos(fold + k * tt)) / k;
      } else {
        x = tt * std::cos(fold);
        z = tt * std::sin(fold);
      }
      m.vertices_world.push_back(to_f(c + sign * x * s + z * nrm));
      if (params.smooth_normals) {
        Eigen::Vector3d n_v = nrm;
        if (q != h) {
          const double alpha = fold + curl * frac;
          const Eigen::Vector3d e = sign * std::cos(alpha) * s + std::sin(alpha) * nrm;  // across, outwards
          n_v = sign > 0.0 ? t.cross(e) : e.cross(t);
        }
        m.normals_world.push_back(to_f(n_v.normalized()));
      }
    }
  }
  for (std::size_t i = 0; i + 1 < full_rings; ++i) {
    for (std::size_t q = 0; q + 1 < across; ++q) {
      const uint32_t a = u32(i * across + q);
      const uint32_t b = u32(i * across + q + 1);
      const uint32_t c = u32((i + 1) * across + q);
      const uint32_t d = u32((i + 1) * across + q + 1);
      m.triangles.push_back({a, d, b});
      m.triangles.push_back({a, c, d});
    }
  }
  if (tip) {
    const auto tip_index = u32(m.vertices_world.size());
    m.vertices_world.push_back(to_f(leaf.centreline_world.back()));
    if (params.smooth_normals) m.normals_world.push_back(to_f(leaf.normal_world.back().normalized()));
    const std::size_t last = full_rings - 1;
    for (std::size_t q = 0; q + 1 < across; ++q) {
      m.triangles.push_back({u32(last * across + q), tip_index, u32(last * across + q + 1)});
    }
  }
  label(m, 0, leaf.instance_id, kClassLeaf, plant_id);
  if (!leaf.sheath_axis_world.empty()) m.append(mesh_sheath(leaf, plant_id, params));
  return m;
}

TriangleMesh transformed(const TriangleMesh& mesh, const Eigen::Isometry3d& T) {
  TriangleMesh out = mesh;
  const Eigen::Isometry3f Tf = T.cast<float>();
  const Eigen::Matrix3f R = Tf.linear();
  for (auto& v : out.vertices_world) v = Tf * v;
  for (auto& n : out.normals_world) n = (R * n).normalized();
  return out;
}

TriangleMesh mesh_soil(const Soil& soil, const MeshParams& params) {
  validate(params);
  if (soil.nx < 2 || soil.ny < 2 || soil.heights_m.size() != static_cast<std::size_t>(soil.nx) * static_cast<std::size_t>(soil.ny))
    fail("mesh_soil: the grid needs nx, ny >= 2 and nx * ny heights");
  const auto nx = static_cast<std::size_t>(soil.nx);
  const auto ny = static_cast<std::size_t>(soil.ny);
  TriangleMesh m;
  m.vertices_world.reserve(nx * ny);
  for (std::size_t j = 0; j < ny; ++j) {
    for (std::size_t i = 0; i < nx; ++i) {
      m.vertices_world.emplace_back(static_cast<float>(soil.origin_x_m + static_cast<double>(i) * soil.cell_m),
                                    static_cast<float>(soil.origin_y_m + static_cast<double>(j) * soil.cell_m),
                                    static_cast<float>(soil.heights_m[j * nx + i]));
    }
  }
  if (params.smooth_normals) {
    m.normals_world.reserve(nx * ny);
    for (std::size_t j = 0; j < ny; ++j) {
      for (std::size_t i = 0; i < nx; ++i) {
        const std::size_t i0 = i == 0 ? 0 : i - 1;
        const std::size_t i1 = i + 1 == nx ? i : i + 1;
        const std::size_t j0 = j == 0 ? 0 : j - 1;
        const std::size_t j1 = j + 1 == ny ? j : j + 1;
        const double dzdx = (soil.heights_m[j * nx + i1] - soil.heights_m[j * nx + i0]) /
                            (static_cast<double>(i1 - i0) * soil.cell_m);
        const double dzdy = (soil.heights_m[j1 * nx + i] - soil.heights_m[j0 * nx + i]) /
                            (static_cast<double>(j1 - j0) * soil.cell_m);
        m.normals_world.push_back(to_f(Eigen::Vector3d(-dzdx, -dzdy, 1.0).normalized()));
      }
    }
  }
  m.triangles.reserve(2 * (nx - 1) * (ny - 1));
  for (std::size_t j = 0; j + 1 < ny; ++j) {
    for (std::size_t i = 0; i + 1 < nx; ++i) {
      const uint32_t v00 = u32(j * nx + i);
      const uint32_t v10 = u32(j * nx + i + 1);
      const uint32_t v01 = u32((j + 1) * nx + i);
      const uint32_t v11 = u32((j + 1) * nx + i + 1);
      m.triangles.push_back({v00, v10, v11});
      m.triangles.push_back({v00, v11, v01});
    }
  }
  label(m, 0, soil.instance_id, kClassSoil, 0);
  return m;
}

TriangleMesh mesh_leaf_stand_in(const Leaf& leaf, uint32_t plant_id, const MeshParams& params) {
  validate(params);
  const std::size_t count = leaf.centreline_world.size();
  if (count < 2) fail("mesh_leaf_stand_in: the centreline needs >= 2 vertices");
  // Every second centreline vertex and the last; mesh_leaf() checks the arrays' sizes on the copy.
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < count; i += 2) keep.push_back(i);
  if (keep.back() != count - 1) keep.push_back(count - 1);
  auto pick = [&](const auto& values) {
    std::remove_cv_t<std::remove_reference_t<decltype(values)>> out;
    if (values.size() != count) return values;  // mesh_leaf() reports the mismatch
    out.reserve(keep.size());
    for (std::size_t i : keep) out.push_back(values[i]);
    return out;
  };
  Leaf coarse = leaf;
  coarse.centreline_world = pick(leaf.centreline_world);
  coarse.tangent_world = pick(leaf.tangent_world);
  coarse.side_world = pick(leaf.side_world);
  coarse.normal_world = pick(leaf.normal_world);
  coarse.half_width_m = pick(leaf.half_width_m);
  coarse.fold_rad = pick(leaf.fold_rad);
  coarse.curl_rad = pick(leaf.curl_rad);
  // The blade with fewer cross-section segments; the sheath as mesh_leaf() makes it (a tube's error would
  // not halve with half its sides).
  MeshParams p = params;
  p.leaf_half_samples = std::max(1, params.leaf_half_samples / 2);
  coarse.sheath_axis_world.clear();
  coarse.sheath_radius_m.clear();
  TriangleMesh m = mesh_leaf(coarse, plant_id, p);
  if (!leaf.sheath_axis_world.empty()) m.append(mesh_sheath(leaf, plant_id, params));
  return m;
}

TriangleMesh mesh_stalk_stand_in(const Stalk& stalk, uint32_t plant_id, const MeshParams& params) {
  validate(params);
  if (params.stalk_sides < 6 || params.stalk_sides % 2 != 0) return {};
  MeshParams p = params;
  p.stalk_sides = params.stalk_sides / 2;
  return mesh_stalk(stalk, plant_id, p);
}

TriangleMesh submesh(const TriangleMesh& mesh, const std::vector<uint32_t>& triangles) {
  TriangleMesh out;
  std::vector<int64_t> local(mesh.vertices_world.size(), -1);
  const bool normals = !mesh.normals_world.empty();
  for (uint32_t t : triangles) {
    if (t >= mesh.triangles.size()) fail("submesh: triangle " + std::to_string(t) + " of " + std::to_string(mesh.triangles.size()));
    std::array<uint32_t, 3> tri{};
    for (std::size_t c = 0; c < 3; ++c) {
      const uint32_t v = mesh.triangles[t][c];
      if (local[v] < 0) {
        local[v] = static_cast<int64_t>(out.vertices_world.size());
        out.vertices_world.push_back(mesh.vertices_world[v]);
        if (normals) out.normals_world.push_back(mesh.normals_world[v]);
      }
      tri[c] = static_cast<uint32_t>(local[v]);
    }
    out.triangles.push_back(tri);
    out.instance_ids.push_back(mesh.instance_ids[t]);
    out.object_classes.push_back(mesh.object_classes[t]);
    out.plant_ids.push_back(mesh.plant_ids[t]);
  }
  out.outward_closed = false;  // a part of a closed mesh is open
  return out;
}

std::vector<StandIn> mesh_soil_stand_ins(const Soil& soil, const MeshParams& params, int tile_cells) {
  if (tile_cells < 4 || tile_cells % 2 != 0)
    fail("mesh_soil_stand_ins: tile_cells must be even and >= 4, got " + std::to_string(tile_cells));
  const TriangleMesh fine = mesh_soil(soil, params);
  const int nx = soil.nx, cells_x = soil.nx - 1, cells_y = soil.ny - 1, n = tile_cells, h = tile_cells / 2;
  std::vector<StandIn> out;
  for (int j0 = 0; j0 + n <= cells_y; j0 += n) {
    for (int i0 = 0; i0 + n <= cells_x; i0 += n) {
      StandIn st;
      for (int j = j0; j < j0 + n; ++j) {
        for (int i = i0; i < i0 + n; ++i) {
          const auto cell = static_cast<uint32_t>(j * cells_x + i);
          st.replaces.push_back(2 * cell);
          st.replaces.push_back(2 * cell + 1);
        }
      }
      TriangleMesh& m = st.mesh;
      std::vector<int> local(static_cast<std::size_t>((n + 1) * (n + 1)), -1);
      // Vertex (a, b) of the tile (0..n each) as a vertex of the stand-in: the fine mesh's vertex there.
      auto vertex = [&](int a, int b) {
        int& l = local[static_cast<std::size_t>(b * (n + 1) + a)];
        if (l < 0) {
          l = static_cast<int>(m.vertices_world.size());
          const auto g = static_cast<std::size_t>((j0 + b) * nx + (i0 + a));
          m.vertices_world.push_back(fine.vertices_world[g]);
          if (!fine.normals_world.empty()) m.normals_world.push_back(fine.normals_world[g]);
        }
        return static_cast<uint32_t>(l);
      };
      for (int cj = 0; cj < h; ++cj) {
        for (int ci = 0; ci < h; ++ci) {
          const int a = 2 * ci, b = 2 * cj;
          // The cell's outline counter-clockwise seen from above (+z, as mesh_soil() winds its triangles), with
          // the midpoint of each edge on the tile's boundary; the corners A, B, C, D are outline[0, 2, 4, 6].
          std::array<std::pair<int, int>, 8> outline{{{a, b}, {a + 1, b}, {a + 2, b}, {a + 2, b + 1}, {a + 2, b + 2}, {a + 1, b + 2}, {a, b + 2}, {a, b + 1}}};
          const bool mid[4] = {cj == 0, ci == h - 1, cj == h - 1, ci == 0};  // bottom, right, top, left
          // Fan from a corner that touches no edge with a midpoint (h >= 2: the midpoints sit on at most two
          // adjacent edges, so the opposite corner is free), tried in the order C, D, A, B; an inner cell fans from
          // C, its diagonal A-C as mesh_soil()'s. Corner c's edges: A left, bottom; B bottom, right; C right, top;
          // D top, left.
          const int corner_edges[4][2] = {{3, 0}, {0, 1}, {1, 2}, {2, 3}};
          int apex = 0;
          for (int c : {2, 3, 0, 1}) {
            if (!mid[corner_edges[c][0]] && !mid[corner_edges[c][1]]) {
              apex = c;
              break;
            }
          }
          std::vector<uint32_t> ring;
          for (int k = 0; k < 8; ++k) {
            const int q = (2 * apex + k) % 8;
            if (q % 2 == 1 && !mid[q / 2]) continue;  // no midpoint on that edge
            ring.push_back(vertex(outline[static_cast<std::size_t>(q)].first, outline[static_cast<std::size_t>(q)].second));
          }
          for (std::size_t k = 1; k + 1 < ring.size(); ++k) m.triangles.push_back({ring[0], ring[k], ring[k + 1]});
        }
      }
      label(m, 0, soil.instance_id, kClassSoil, 0);
      out.push_back(std::move(st));
    }
  }
  return out;
}

std::vector<std::vector<StandIn>> mesh_field_stand_ins(const Field& field, const MeshParams& params) {
  validate(params);
  std::vector<std::vector<StandIn>> out;
  out.reserve(1 + field.plants.size() * 10);
  out.push_back(mesh_soil_stand_ins(field.soil, params));
  auto whole = [](TriangleMesh m) {
    std::vector<StandIn> v;
    if (!m.empty()) v.push_back(StandIn{{}, std::move(m)});
    return v;
  };
  for (const Plant& plant : field.plants) {
    out.push_back(whole(mesh_stalk_stand_in(plant.stalk, plant.plant_id, params)));
    for (const Leaf& leaf : plant.leaves) out.push_back(whole(mesh_leaf_stand_in(leaf, plant.plant_id, params)));
  }
  return out;
}

namespace {
/// The squared distance from p to triangle (a, b, c) (its closest point by the Voronoi regions of the
/// corners, edges and face).
double point_triangle_distance_sq(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                  const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return ap.squaredNorm();  // corner a
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return bp.squaredNorm();  // corner b
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return (ap - ab * (d1 / (d1 - d3))).squaredNorm();  // edge ab
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return cp.squaredNorm();  // corner c
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return (ap - ac * (d2 / (d2 - d6))).squaredNorm();  // edge ac
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    return (bp - (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))).squaredNorm();  // edge bc
  const double sum = va + vb + vc;
  if (!(sum > 0.0)) {  // degenerate: the nearest of its edges' ends
    return std::min({ap.squaredNorm(), bp.squaredNorm(), cp.squaredNorm()});
  }
  const double v = vb / sum, w = vc / sum;
  return (ap - ab * v - ac * w).squaredNorm();  // the face
}
}  // namespace

double max_vertex_distance_m(const TriangleMesh& from, const TriangleMesh& to) {
  if (from.vertices_world.empty()) return 0.0;
  if (to.triangles.empty()) return std::numeric_limits<double>::infinity();
  struct Tri {
    Eigen::Vector3d a, b, c, centre;
    double radius;
  };
  std::vector<Tri> tris;
  tris.reserve(to.triangles.size());
  for (const auto& t : to.triangles) {
    Tri q;
    q.a = to.vertices_world[t[0]].cast<double>();
    q.b = to.vertices_world[t[1]].cast<double>();
    q.c = to.vertices_world[t[2]].cast<double>();
    q.centre = (q.a + q.b + q.c) / 3.0;
    q.radius = std::sqrt(std::max({(q.a - q.centre).squaredNorm(), (q.b - q.centre).squaredNorm(), (q.c - q.centre).squaredNorm()}));
    tris.push_back(q);
  }
  double worst = 0.0;
  std::size_t last = 0;  // the previous vertex's nearest triangle: a good first guess for the next
  for (const Eigen::Vector3f& vf : from.vertices_world) {
    const Eigen::Vector3d p = vf.cast<double>();
    double best_sq = point_triangle_distance_sq(p, tris[last].a, tris[last].b, tris[last].c);
    double best = std::sqrt(best_sq);
    for (std::size_t k = 0; k < tris.size(); ++k) {
      const Tri& q = tris[k];
      // No point of q is nearer than |p - centre| - radius: skip q where that is >= best.
      const double reach = q.radius + best;
      if ((p - q.centre).squaredNorm() >= reach * reach) continue;
      const double d = point_triangle_distance_sq(p, q.a, q.b, q.c);
      if (d < best_sq) {
        best_sq = d;
        best = std::sqrt(d);
        last = k;
      }
    }
    worst = std::max(worst, best);
  }
  return worst;
}

std::vector<TriangleMesh> mesh_field(const Field& field, const MeshParams& params) {
  validate(params);
  std::vector<TriangleMesh> meshes;
  meshes.reserve(1 + field.plants.size() * 10);
  meshes.push_back(mesh_soil(field.soil, params));
  for (const Plant& plant : field.plants) {
    meshes.push_back(mesh_stalk(plant.stalk, plant.plant_id, params));
    for (const Leaf& leaf : plant.leaves) meshes.push_back(mesh_leaf(leaf, plant.plant_id, params));
  }
  return meshes;
}

TriangleMesh merge(const std::vector<TriangleMesh>& meshes) {
  TriangleMesh out;
  std::size_t v = 0;
  std::size_t t = 0;
  for (const auto& m : meshes) {
    v += m.vertices_world.size();
    t += m.triangles.size();
  }
  out.vertices_world.reserve(v);
  out.triangles.reserve(t);
  for (const auto& m : meshes) out.append(m);
  return out;
}

}  // namespace cornfusion::sim
