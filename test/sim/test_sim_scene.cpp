// The field model, its meshes and the Embree scene: determinism, statistics against the parameters,
// exact hit geometry and labels, parameter validation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include <Eigen/Geometry>

#include "cornfusion/sim/field.hpp"
#include "cornfusion/sim/mesh.hpp"
#include "cornfusion/sim/scene.hpp"

namespace cornfusion::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// A small field (fast to build) for the geometry tests.
FieldParams small_params(uint64_t seed = 7) {
  FieldParams p;
  p.seed = seed;
  p.rows_per_side = 1;
  p.plants_per_row = 6;
  return p;
}

template <typename T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

std::vector<RayHit> cast_all(const RayCaster& scene, const std::vector<Eigen::Vector3f>& o,
                             const std::vector<Eigen::Vector3f>& d, float max_range) {
  std::vector<RayHit> hits(o.size());
  scene.cast(o.data(), d.data(), o.size(), max_range, hits.data());
  return hits;
}

double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c) {
  // Closest point by barycentric region tests (Ericson, Real-Time Collision Detection §5.1.5).
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

double mesh_distance(const TriangleMesh& m, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : m.triangles) {
    best = std::min(best, point_triangle_distance(p, m.vertices_world[t[0]].cast<double>(),
                                                  m.vertices_world[t[1]].cast<double>(),
                                                  m.vertices_world[t[2]].cast<double>()));
  }
  return best;
}

// ---- determinism ------------------------------------------------------------------------------------

TEST(SimField, SameSeedGivesBitIdenticalMeshes) {
  const FieldParams p = small_params(42);
  const auto a = mesh_field(generate_field(p));
  const auto b = mesh_field(generate_field(p));
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_TRUE(same_bytes(a[k].vertices_world, b[k].vertices_world)) << "mesh " << k;
    EXPECT_TRUE(same_bytes(a[k].normals_world, b[k].normals_world)) << "mesh " << k;
    EXPECT_TRUE(same_bytes(a[k].triangles, b[k].triangles)) << "mesh " << k;
    EXPECT_EQ(a[k].instance_ids, b[k].instance_ids);
    EXPECT_EQ(a[k].object_classes, b[k].object_classes);
    EXPECT_EQ(a[k].plant_ids, b[k].plant_ids);
  }
}

TEST(SimField, DifferentSeedsGiveDifferentFields) {
  const Field a = generate_field(small_params(1));
  const Field b = generate_field(small_params(2));
  ASSERT_EQ(a.plants.size(), b.plants.size());
  std::size_t moved = 0;
  for (std::size_t k = 0; k < a.plants.size(); ++k) moved += (a.plants[k].base_world - b.plants[k].base_world).norm() > 1e-6;
  EXPECT_EQ(moved, a.plants.size());
  EXPECT_FALSE(same_bytes(a.soil.heights_m, b.soil.heights_m));
  EXPECT_FALSE(same_bytes(merge(mesh_field(a)).vertices_world, merge(mesh_field(b)).vertices_world));
}

// ---- statistics against the parameters ----------------------------------------------------------------

TEST(SimField, PlantSpacingMatchesTheParameters) {
  FieldParams p;
  p.seed = 11;
  p.rows_per_side = 1;
  p.plants_per_row = 400;
  p.plant_spacing_m = 0.38;
  p.plant_jitter_along_m = 0.05;
  p.plant_jitter_across_m = 0.03;
  p.leaf_length_m = {0.1, 0.1};  // keep it light; leaves do not matter here
  const Field f = generate_field(p);
  ASSERT_EQ(f.plants.size(), 800u);
  std::vector<double> gaps, across;
  for (std::size_t k = 0; k < f.plants.size(); ++k) {
    const Plant& pl = f.plants[k];
    ASSERT_EQ(pl.plant_id, k + 1);
    across.push_back(pl.base_world.y() - f.row_y_m[static_cast<std::size_t>(pl.row_index)]);
    if (k > 0 && f.plants[k - 1].row_index == pl.row_index) {
      const double gap = pl.base_world.x() - f.plants[k - 1].base_world.x();
      ASSERT_GT(gap, 0.0) << "plant ids run along +x within a row";
      gaps.push_back(gap);
    }
  }
  auto mean_sd = [](const std::vector<double>& v) {
    double m = 0.0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    double s = 0.0;
    for (double x : v) s += (x - m) * (x - m);
    return std::make_pair(m, std::sqrt(s / static_cast<double>(v.size() - 1)));
  };
  const auto [gap_mean, gap_sd] = mean_sd(gaps);
  EXPECT_NEAR(gap_mean, p.plant_spacing_m, 3.0 * gap_sd / std::sqrt(static_cast<double>(gaps.size())));
  // Gaps are differences of two independent position errors: sd = √2 · σ_trunc, σ_trunc = 0.880 σ at ±2σ.
  EXPECT_NEAR(gap_sd, std::sqrt(2.0) * 0.880 * p.plant_jitter_along_m, 0.1 * p.plant_jitter_along_m);
  const auto [across_mean, across_sd] = mean_sd(across);
  EXPECT_NEAR(across_mean, 0.0, 3.0 * across_sd / std::sqrt(static_cast<double>(across.size())));
  EXPECT_NEAR(across_sd, 0.880 * p.plant_jitter_across_m, 0.1 * p.plant_jitter_across_m);
  for (double a : across) EXPECT_LE(std::abs(a), 2.0 * p.plant_jitter_across_m + 1e-12);
}

TEST(SimField, StalksAndLeavesStayWithinTheirRanges) {
  const FieldParams p = small_params(5);
  const Field f = generate_field(p);
  for (const Plant& pl : f.plants) {
    const Stalk& s = pl.stalk;
    ASSERT_EQ(s.axis_world.size(), s.radius_m.size());
    const double d_base = 2.0 * s.radius_m.front();
    EXPECT_GE(d_base, p.stalk_base_diameter_m.min);
    EXPECT_LE(d_base, p.stalk_base_diameter_m.max);
    EXPECT_NEAR(s.radius_m.back() / s.radius_m.front(), p.stalk_top_diameter_ratio, 1e-12);
    const Eigen::Vector3d axis = s.axis_world.back() - s.axis_world.front();
    const double tilt_deg = std::acos(axis.normalized().z()) * 180.0 / kPi;
    EXPECT_LE(tilt_deg, p.stalk_tilt_max_deg + p.stalk_bend_max_deg);
    ASSERT_EQ(pl.leaves.size(), pl.node_heights_m.size());
    EXPECT_GE(pl.leaves.size(), 4u);
    for (const Leaf& leaf : pl.leaves) {
      EXPECT_LE(leaf.length_m, p.leaf_length_m.max);
      for (std::size_t i = 0; i < leaf.centreline_world.size(); ++i) {
        const Eigen::Vector3d& c = leaf.centreline_world[i];
        EXPECT_GE(c.z(), f.soil.height_m(c.x(), c.y()) - 1e-9) << "leaf below the soil";
        EXPECT_NEAR(leaf.tangent_world[i].norm(), 1.0, 1e-12);
        EXPECT_NEAR(leaf.tangent_world[i].dot(leaf.side_world[i]), 0.0, 1e-12);
        EXPECT_NEAR((leaf.tangent_world[i].cross(leaf.side_world[i]) - leaf.normal_world[i]).norm(), 0.0, 1e-12);
        EXPECT_LE(2.0 * leaf.half_width_m[i], p.leaf_max_width_m.max);
      }
      EXPECT_EQ(leaf.half_width_m.back(), 0.0);
    }
  }
}

TEST(SimField, InstanceIdsAreUniqueAndLabelsFollowTheObjects) {
  const Field f = generate_field(small_params());
  const auto meshes = mesh_field(f);
  std::set<uint32_t> ids;
  ASSERT_FALSE(meshes.empty());
  EXPECT_EQ(meshes[0].instance_ids.front(), f.soil.instance_id);
  EXPECT_EQ(f.soil.instance_id, 1u);
  for (const auto& m : meshes) {
    ASSERT_FALSE(m.empty());
    m.check();
    const uint32_t id = m.instance_ids.front();
    EXPECT_TRUE(ids.insert(id).second) << "instance " << id << " twice";
    for (std::size_t t = 0; t < m.triangle_count(); ++t) {
      ASSERT_EQ(m.instance_ids[t], id);
      ASSERT_EQ(m.object_classes[t], m.object_classes.front());
      ASSERT_EQ(m.plant_ids[t], m.plant_ids.front());
    }
  }
  EXPECT_EQ(ids.size(), f.max_instance_id);
  EXPECT_EQ(*ids.begin(), 1u);
  EXPECT_EQ(*ids.rbegin(), f.max_instance_id);
  std::size_t k = 1;
  for (const Plant& pl : f.plants) {
    EXPECT_EQ(meshes[k].instance_ids.front(), pl.stalk.instance_id);
    EXPECT_EQ(meshes[k].object_classes.front(), kClassStalk);
    EXPECT_EQ(meshes[k].plant_ids.front(), pl.plant_id);
    ++k;
    for (const Leaf& leaf : pl.leaves) {
      EXPECT_EQ(meshes[k].instance_ids.front(), leaf.instance_id);
      EXPECT_EQ(meshes[k].object_classes.front(), kClassLeaf);
      EXPECT_EQ(meshes[k].plant_ids.front(), pl.plant_id);
      ++k;
    }
  }
  EXPECT_EQ(meshes[0].object_classes.front(), kClassSoil);
  EXPECT_EQ(meshes[0].plant_ids.front(), 0u);
}

TEST(SimMesh, SizesFollowTheTessellation) {
  const Field f = generate_field(small_params());
  const MeshParams mp;
  const Plant& pl = f.plants.front();
  const TriangleMesh stalk = mesh_stalk(pl.stalk, pl.plant_id, mp);
  const std::size_t rings = pl.stalk.axis_world.size();
  const auto n = static_cast<std::size_t>(mp.stalk_sides);
  EXPECT_EQ(stalk.vertices_world.size(), rings * n + n + 1);
  EXPECT_EQ(stalk.triangle_count(), 2 * (rings - 1) * n + n);
  const Leaf& leaf = pl.leaves.front();
  const TriangleMesh lm = mesh_leaf(leaf, pl.plant_id, mp);
  const std::size_t across = 2 * static_cast<std::size_t>(mp.leaf_half_samples) + 1;
  const std::size_t pts = leaf.centreline_world.size();
  EXPECT_EQ(lm.vertices_world.size(), (pts - 1) * across + 1);
  EXPECT_EQ(lm.triangle_count(), 2 * (pts - 2) * (across - 1) + (across - 1));
  for (std::size_t i = 0; i + 1 < pts; ++i) {  // the midrib vertices are the centreline
    const auto& v = lm.vertices_world[i * across + static_cast<std::size_t>(mp.leaf_half_samples)];
    EXPECT_LT((v.cast<double>() - leaf.centreline_world[i]).norm(), 1e-6);
  }
  const TriangleMesh soil = mesh_soil(f.soil, mp);
  EXPECT_EQ(soil.triangle_count(), 2u * static_cast<std::size_t>(f.soil.nx - 1) * static_cast<std::size_t>(f.soil.ny - 1));
  MeshParams flat = mp;
  flat.smooth_normals = false;
  EXPECT_TRUE(mesh_soil(f.soil, flat).normals_world.empty());
}

// ---- ray casting ------------------------------------------------------------------------------------

TEST(SimScene, RayAtAStalkAxisHitsAtAxisDistanceMinusRadius) {
  FieldParams p = small_params(3);
  p.stalk_bend_max_deg = 0.0;  // a straight (tilted) axis: rings are exactly perpendicular to it
  p.stalk_tilt_max_deg = 10.0;
  const Field f = generate_field(p);
  const MeshParams mp;
  std::vector<TriangleMesh> stalks;
  for (const Plant& pl : f.plants) stalks.push_back(mesh_stalk(pl.stalk, pl.plant_id, mp));
  const EmbreeScene scene(stalks);

  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Eigen::Vector3f> o, d;
  std::vector<double> expected, tolerance;
  std::vector<const Plant*> target;
  constexpr double kStandOff = 0.15;  // nearer than any neighbour
  for (const Plant& pl : f.plants) {
    const auto& axis = pl.stalk.axis_world;
    for (int r = 0; r < 20; ++r) {
      const std::size_t seg = 2 + static_cast<std::size_t>(unit(rng) * static_cast<double>(axis.size() - 4));
      const double t = 0.1 + 0.8 * unit(rng);
      const Eigen::Vector3d c = axis[seg] + t * (axis[seg + 1] - axis[seg]);
      const double radius = pl.stalk.radius_m[seg] + t * (pl.stalk.radius_m[seg + 1] - pl.stalk.radius_m[seg]);
      const Eigen::Vector3d a = (axis[seg + 1] - axis[seg]).normalized();
      Eigen::Vector3d u = Eigen::Vector3d::UnitX() - a.x() * a;
      u.normalize();
      const Eigen::Vector3d v = a.cross(u);
      const double th = 2.0 * kPi * unit(rng);
      const Eigen::Vector3d perp = std::cos(th) * u + std::sin(th) * v;
      o.push_back((c + kStandOff * perp).cast<float>());
      d.push_back((-perp).cast<float>());
      expected.push_back(kStandOff - radius);
      tolerance.push_back(stalk_tessellation_error_m(radius, mp.stalk_sides));
      target.push_back(&pl);
    }
  }
  const auto hits = cast_all(scene, o, d, 10.0f);
  for (std::size_t k = 0; k < hits.size(); ++k) {
    ASSERT_TRUE(hits[k].hit) << k;
    EXPECT_GE(hits[k].distance_m, expected[k] - 2e-6) << "outside the true surface";
    EXPECT_LE(hits[k].distance_m, expected[k] + tolerance[k] + 2e-6) << "deeper than the facet error";
    EXPECT_EQ(hits[k].instance_id, target[k]->stalk.instance_id);
    EXPECT_EQ(hits[k].object_class, kClassStalk);
    EXPECT_EQ(hits[k].plant_id, target[k]->plant_id);
    EXPECT_LT(hits[k].normal_world.dot(d[k]), -0.95f) << "normal faces the ray";
    EXPECT_NEAR(hits[k].normal_world.norm(), 1.0f, 1e-5f);
  }
}

TEST(SimScene, RaysAtTheSoilHitAtItsHeight) {
  const Field f = generate_field(small_params(4));
  const EmbreeScene scene({mesh_soil(f.soil)});
  std::mt19937_64 rng(5);
  // Oblique rays drift at most 1.5 m · 0.1 · √2 ≈ 0.21 m: start 0.3 m inside the grid.
  std::uniform_real_distribution<double> ux(f.soil.origin_x_m + 0.3, f.soil.origin_x_m + (f.soil.nx - 1) * f.soil.cell_m - 0.3);
  std::uniform_real_distribution<double> uy(f.soil.origin_y_m + 0.3, f.soil.origin_y_m + (f.soil.ny - 1) * f.soil.cell_m - 0.3);
  std::uniform_real_distribution<double> tilt(-0.1, 0.1);
  std::vector<Eigen::Vector3f> o, d;
  for (int k = 0; k < 2000; ++k) {
    o.emplace_back(static_cast<float>(ux(rng)), static_cast<float>(uy(rng)), 1.5f);
    // Half straight down, half oblique.
    const Eigen::Vector3d dir = k % 2 == 0 ? Eigen::Vector3d(0, 0, -1) : Eigen::Vector3d(tilt(rng), tilt(rng), -1).normalized();
    d.push_back(dir.cast<float>());
  }
  const auto hits = cast_all(scene, o, d, 5.0f);
  for (std::size_t k = 0; k < hits.size(); ++k) {
    ASSERT_TRUE(hits[k].hit);
    const Eigen::Vector3d q = o[k].cast<double>() + static_cast<double>(hits[k].distance_m) * d[k].cast<double>();
    EXPECT_NEAR(q.z(), f.soil.height_m(q.x(), q.y()), 2e-5) << k;
    EXPECT_EQ(hits[k].instance_id, f.soil.instance_id);
    EXPECT_EQ(hits[k].object_class, kClassSoil);
    EXPECT_EQ(hits[k].plant_id, 0u);
    EXPECT_LT(hits[k].normal_world.dot(d[k]), 0.0f);
    EXPECT_GT(hits[k].normal_world.z(), 0.8f);
  }
}

TEST(SimScene, HitsInTheFullFieldLieOnTheObjectTheirLabelsName) {
  const Field f = generate_field(small_params(8));
  const auto meshes = mesh_field(f);
  std::unordered_map<uint32_t, const TriangleMesh*> by_id;
  for (const auto& m : meshes) by_id[m.instance_ids.front()] = &m;
  const EmbreeScene scene(meshes);
  // A forward-looking fan from the inter-row, as the camera sees it.
  std::vector<Eigen::Vector3f> o, d;
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 30; ++j) {
      const double az = (-35.0 + 70.0 * i / 39.0) * kPi / 180.0;
      const double el = (-30.0 + 40.0 * j / 29.0) * kPi / 180.0;
      o.emplace_back(-0.3f, 0.0f, 0.4f);
      d.push_back(Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)).cast<float>());
    }
  }
  const auto hits = cast_all(scene, o, d, 10.0f);
  std::set<uint8_t> classes;
  for (std::size_t k = 0; k < hits.size(); ++k) {
    if (!hits[k].hit) continue;
    classes.insert(hits[k].object_class);
    const Eigen::Vector3d q = o[k].cast<double>() + static_cast<double>(hits[k].distance_m) * d[k].cast<double>();
    ASSERT_TRUE(by_id.count(hits[k].instance_id)) << hits[k].instance_id;
    const TriangleMesh& m = *by_id.at(hits[k].instance_id);
    EXPECT_EQ(hits[k].object_class, m.object_classes.front());
    EXPECT_EQ(hits[k].plant_id, m.plant_ids.front());
    if (hits[k].object_class == kClassSoil) {
      EXPECT_NEAR(q.z(), f.soil.height_m(q.x(), q.y()), 5e-5);
    } else {
      EXPECT_LT(mesh_distance(m, q), 5e-5) << "hit " << k << " is not on instance " << hits[k].instance_id;
      const Plant* pl = f.find_plant(hits[k].plant_id);
      ASSERT_NE(pl, nullptr);
    }
    EXPECT_LE(hits[k].normal_world.dot(d[k]), 0.0f);
  }
  EXPECT_EQ(classes, (std::set<uint8_t>{kClassSoil, kClassLeaf, kClassStalk}));
}

TEST(SimScene, LeavesAreHitFromBothSides) {
  const Field f = generate_field(small_params(9));
  const Plant& pl = f.plants[2];
  const Leaf& leaf = pl.leaves[1];
  const TriangleMesh lm = mesh_leaf(leaf, pl.plant_id);
  const EmbreeScene scene({lm});
  std::vector<Eigen::Vector3f> o, d;
  std::vector<float> expected;
  for (std::size_t t = 0; t < lm.triangle_count(); t += 3) {
    const auto& tri = lm.triangles[t];
    const Eigen::Vector3f a = lm.vertices_world[tri[0]], b = lm.vertices_world[tri[1]], c = lm.vertices_world[tri[2]];
    const Eigen::Vector3f n = (b - a).cross(c - a).normalized();
    const Eigen::Vector3f centroid = (a + b + c) / 3.0f;
    for (float side : {1.0f, -1.0f}) {
      o.push_back(centroid + side * 0.004f * n);
      d.push_back(-side * n);
      expected.push_back(0.004f);
    }
  }
  const auto hits = cast_all(scene, o, d, 1.0f);
  for (std::size_t k = 0; k < hits.size(); ++k) {
    ASSERT_TRUE(hits[k].hit) << k;
    EXPECT_NEAR(hits[k].distance_m, expected[k], 2e-6f);
    EXPECT_EQ(hits[k].instance_id, leaf.instance_id);
    EXPECT_EQ(hits[k].object_class, kClassLeaf);
    EXPECT_EQ(hits[k].plant_id, pl.plant_id);
    EXPECT_LT(hits[k].normal_world.dot(d[k]), 0.0f) << "normal faces the ray on both sides";
  }
}

TEST(SimScene, RaysThatMissReportNoHit) {
  const Field f = generate_field(small_params());
  const EmbreeScene scene(mesh_field(f));
  const EmbreeScene soil_only({mesh_soil(f.soil)});
  struct Case {
    const RayCaster* scene;
    Eigen::Vector3f o, d;
    float range;
  };
  // Nothing in the field reaches 3 m: up into the sky; down from 6 m with 2 m of range; level at 4 m;
  // from beside the field, away from it; down from 0.5 m onto bare soil (0.5 ± 0.05 m below) with 0.3 m.
  const std::vector<Case> cases{{&scene, {0.5f, 0.0f, 3.0f}, {0.0f, 0.0f, 1.0f}, 10.0f},
                                {&scene, {0.5f, 0.0f, 6.0f}, {0.0f, 0.0f, -1.0f}, 2.0f},
                                {&scene, {0.5f, 0.0f, 4.0f}, {1.0f, 0.0f, 0.0f}, 10.0f},
                                {&scene, {-5.0f, 0.0f, 0.2f}, {-1.0f, 0.0f, 0.0f}, 10.0f},
                                {&soil_only, {0.5f, 0.0f, 0.5f}, {0.0f, 0.0f, -1.0f}, 0.3f}};
  for (std::size_t k = 0; k < cases.size(); ++k) {
    RayHit hit;
    hit.hit = true;
    hit.instance_id = 77;
    cases[k].scene->cast(&cases[k].o, &cases[k].d, 1, cases[k].range, &hit);
    EXPECT_FALSE(hit.hit) << k;
    EXPECT_EQ(hit.instance_id, 0u);
    EXPECT_EQ(hit.object_class, 0u);
    EXPECT_EQ(hit.plant_id, 0u);
    EXPECT_EQ(hit.distance_m, cases[k].range);
  }
  const std::vector<Eigen::Vector3f> o{cases[0].o}, d{cases[0].d};
  RayHit hit;
  EXPECT_THROW(scene.cast(o.data(), d.data(), 1, 0.0f, &hit), std::invalid_argument);
  EXPECT_THROW(scene.cast(o.data(), d.data(), 1, std::numeric_limits<float>::quiet_NaN(), &hit), std::invalid_argument);
  scene.cast(o.data(), d.data(), 0, 1.0f, nullptr);  // n == 0: nothing
}

class SimSceneTraceModes : public ::testing::TestWithParam<TraceMode> {};

TEST_P(SimSceneTraceModes, AgreeWithSingleRays) {
  const Field f = generate_field(small_params(12));
  const auto meshes = mesh_field(f);
  EmbreeSceneOptions single;
  single.trace = TraceMode::kSingle;
  EmbreeSceneOptions packets;
  packets.trace = GetParam();
  const EmbreeScene a(meshes, single);
  const EmbreeScene b(meshes, packets);
  EXPECT_NE(b.trace_mode(), TraceMode::kAuto);
  std::vector<Eigen::Vector3f> o, d;
  for (int i = 0; i < 64; ++i) {
    for (int j = 0; j < 37; ++j) {  // 2368 rays: not a multiple of 16, so a partial packet too
      o.emplace_back(0.1f, 0.0f, 0.35f);
      const double az = (-34.5 + 69.0 * i / 63.0) * kPi / 180.0;
      const double el = (-31.0 + 42.0 * j / 36.0) * kPi / 180.0;
      d.push_back(Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)).cast<float>());
    }
  }
  const auto ha = cast_all(a, o, d, 8.0f);
  const auto hb = cast_all(b, o, d, 8.0f);
  std::size_t hits = 0;
  for (std::size_t k = 0; k < ha.size(); ++k) {
    ASSERT_EQ(ha[k].hit, hb[k].hit) << k;
    hits += ha[k].hit;
    EXPECT_EQ(ha[k].instance_id, hb[k].instance_id) << k;
    EXPECT_NEAR(ha[k].distance_m, hb[k].distance_m, 1e-5f) << k;
    EXPECT_LT((ha[k].normal_world - hb[k].normal_world).norm(), 1e-4f) << k;
  }
  EXPECT_GT(hits, ha.size() / 2);
}

INSTANTIATE_TEST_SUITE_P(Modes, SimSceneTraceModes,
                         ::testing::Values(TraceMode::kAuto, TraceMode::kPacket4, TraceMode::kPacket8, TraceMode::kPacket16));

TEST(SimScene, ConcurrentCastsGiveTheSameHits) {
  const Field f = generate_field(small_params(13));
  const EmbreeScene scene(mesh_field(f));
  std::vector<Eigen::Vector3f> o(3000, Eigen::Vector3f(0.0f, 0.0f, 0.4f)), d;
  for (std::size_t k = 0; k < o.size(); ++k) {
    const double az = 2.0 * kPi * static_cast<double>(k) / static_cast<double>(o.size());
    d.push_back(Eigen::Vector3d(std::cos(az), std::sin(az), -0.2).normalized().cast<float>());
  }
  const auto reference = cast_all(scene, o, d, 10.0f);
  std::vector<std::vector<RayHit>> results(2);
  std::vector<std::thread> threads;
  for (auto& r : results) threads.emplace_back([&] { r = cast_all(scene, o, d, 10.0f); });
  for (auto& t : threads) t.join();
  for (const auto& r : results) {
    for (std::size_t k = 0; k < r.size(); ++k) {
      ASSERT_EQ(r[k].instance_id, reference[k].instance_id);
      ASSERT_EQ(r[k].distance_m, reference[k].distance_m);
    }
  }
}

TEST(SimScene, UpdateObjectMovesOneLeaf) {
  const Field f = generate_field(small_params(14));
  const auto meshes = mesh_field(f);
  EmbreeScene scene(meshes);
  const Plant& pl = f.plants[1];
  const Leaf& leaf = pl.leaves[2];
  const TriangleMesh original = mesh_leaf(leaf, pl.plant_id);
  // A ray down onto the leaf's midrib at 40 % of its length, from 2 mm above.
  const std::size_t i = leaf.centreline_world.size() * 2 / 5;
  const Eigen::Vector3f target = ((leaf.centreline_world[i] + leaf.centreline_world[i + 1]) / 2).cast<float>();
  const Eigen::Vector3f n = leaf.normal_world[i].cast<float>();
  const Eigen::Vector3f o = target + 0.002f * n;
  const Eigen::Vector3f d = -n;
  RayHit hit;
  scene.cast(&o, &d, 1, 1.0f, &hit);
  ASSERT_TRUE(hit.hit);
  EXPECT_EQ(hit.instance_id, leaf.instance_id);

  // Move the leaf 5 cm along its normal: the ray no longer meets it there.
  TriangleMesh moved = original;
  for (auto& v : moved.vertices_world) v += 0.05f * n;
  const std::size_t triangles = scene.triangle_count();
  scene.update_object(leaf.instance_id, moved);
  EXPECT_EQ(scene.triangle_count(), triangles);
  scene.cast(&o, &d, 1, 1.0f, &hit);
  EXPECT_NE(hit.instance_id, leaf.instance_id);
  const Eigen::Vector3f o2 = o + 0.05f * n;
  scene.cast(&o2, &d, 1, 1.0f, &hit);
  ASSERT_TRUE(hit.hit);
  EXPECT_EQ(hit.instance_id, leaf.instance_id);

  // Hide it (empty mesh), then bring it back.
  scene.update_object(leaf.instance_id, TriangleMesh{});
  EXPECT_EQ(scene.triangle_count(), triangles - original.triangle_count());
  scene.cast(&o2, &d, 1, 1.0f, &hit);
  EXPECT_NE(hit.instance_id, leaf.instance_id);
  scene.update_object(leaf.instance_id, original);
  scene.cast(&o, &d, 1, 1.0f, &hit);
  EXPECT_EQ(hit.instance_id, leaf.instance_id);

  EXPECT_THROW(scene.update_object(f.max_instance_id + 1, original), std::invalid_argument);
  EXPECT_THROW(scene.update_object(pl.stalk.instance_id, original), std::invalid_argument) << "wrong id in the mesh";
  EmbreeScene merged_scene({merge(meshes)});
  EXPECT_THROW(merged_scene.update_object(leaf.instance_id, original), std::invalid_argument) << "not its own geometry";
}

TEST(SimScene, RejectsInconsistentMeshesAndOptions) {
  TriangleMesh m;
  m.vertices_world = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 3}};
  m.instance_ids = {1};
  m.object_classes = {0};
  m.plant_ids = {0};
  EXPECT_THROW(EmbreeScene({m}), std::invalid_argument);
  m.triangles = {{0, 1, 2}};
  m.plant_ids.clear();
  EXPECT_THROW(EmbreeScene({m}), std::invalid_argument);
  m.plant_ids = {0};
  EmbreeSceneOptions bad;
  bad.build_quality = "best";
  EXPECT_THROW(EmbreeScene({m}, bad), std::invalid_argument);
  EXPECT_NO_THROW(EmbreeScene({m}));
  EXPECT_NO_THROW(EmbreeScene({}));
}

// ---- parameter validation ---------------------------------------------------------------------------

struct BadParam {
  const char* name;  // expected in the message
  std::function<void(FieldParams&)> spoil;
};

class SimFieldBadParams : public ::testing::TestWithParam<BadParam> {};

TEST_P(SimFieldBadParams, ThrowNamingTheField) {
  FieldParams p = small_params();
  GetParam().spoil(p);
  try {
    generate_field(p);
    FAIL() << "no exception for " << GetParam().name;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(std::string("FieldParams.") + GetParam().name), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Fields, SimFieldBadParams,
    ::testing::Values(BadParam{"row_spacing_m", [](FieldParams& p) { p.row_spacing_m = -0.6; }},
                      BadParam{"row_spacing_m", [](FieldParams& p) { p.row_spacing_m = std::nan(""); }},
                      BadParam{"plant_spacing_m", [](FieldParams& p) { p.plant_spacing_m = -0.4; }},
                      BadParam{"plant_spacing_m", [](FieldParams& p) { p.plant_spacing_m = 0.0; }},
                      BadParam{"rows_per_side", [](FieldParams& p) { p.rows_per_side = 0; }},
                      BadParam{"plants_per_row", [](FieldParams& p) { p.plants_per_row = -3; }},
                      BadParam{"plant_jitter_along_m", [](FieldParams& p) { p.plant_jitter_along_m = 0.2; }},
                      BadParam{"plant_jitter_across_m", [](FieldParams& p) { p.plant_jitter_across_m = -0.01; }},
                      BadParam{"stalk_base_diameter_m.max", [](FieldParams& p) { p.stalk_base_diameter_m = {0.03, 0.02}; }},
                      BadParam{"stalk_base_diameter_m.min", [](FieldParams& p) { p.stalk_base_diameter_m = {-0.01, 0.02}; }},
                      BadParam{"stalk_top_diameter_ratio", [](FieldParams& p) { p.stalk_top_diameter_ratio = 1.5; }},
                      BadParam{"stalk_tilt_max_deg", [](FieldParams& p) { p.stalk_tilt_max_deg = 60.0; }},
                      BadParam{"stalk_segment_length_m", [](FieldParams& p) { p.stalk_segment_length_m = 0.0; }},
                      BadParam{"internode_length_m.min", [](FieldParams& p) { p.internode_length_m = {0.0, 0.1}; }},
                      BadParam{"leaf_length_m.min", [](FieldParams& p) { p.leaf_length_m = {-0.5, 0.5}; }},
                      BadParam{"leaf_base_elevation_deg.max", [](FieldParams& p) { p.leaf_base_elevation_deg = {10, 120}; }},
                      BadParam{"leaf_centreline_points", [](FieldParams& p) { p.leaf_centreline_points = 2; }},
                      BadParam{"soil_cell_m", [](FieldParams& p) { p.soil_cell_m = 0.0; }},
                      BadParam{"soil_cell_m", [](FieldParams& p) { p.soil_cell_m = 1e-5; }},
                      BadParam{"soil_clod_density_per_m2", [](FieldParams& p) { p.soil_clod_density_per_m2 = -1.0; }},
                      BadParam{"soil_clod_radius_m.max", [](FieldParams& p) { p.soil_clod_radius_m = {0.05, 0.01}; }}));

/// Nearest point to p on the polyline `axis`.
Eigen::Vector3d nearest_on_axis(const std::vector<Eigen::Vector3d>& axis, const Eigen::Vector3d& p) {
  Eigen::Vector3d best = axis.front();
  for (std::size_t k = 0; k + 1 < axis.size(); ++k) {
    const Eigen::Vector3d d = axis[k + 1] - axis[k];
    const double t = std::clamp((p - axis[k]).dot(d) / d.squaredNorm(), 0.0, 1.0);
    const Eigen::Vector3d q = axis[k] + t * d;
    if ((q - p).squaredNorm() < (best - p).squaredNorm()) best = q;
  }
  return best;
}

TEST(SimMesh, StalksAreClosedTubesWoundOutward) {
  // What TriangleMesh::outward_closed promises the raster (it skips such meshes' back faces).
  const Field f = generate_field(small_params());
  for (const Plant& pl : f.plants) {
    const TriangleMesh m = mesh_stalk(pl.stalk, pl.plant_id);
    ASSERT_TRUE(m.outward_closed);
    const std::vector<Eigen::Vector3d>& axis = pl.stalk.axis_world;
    const Eigen::Vector3d top_dir = (axis.back() - axis[axis.size() - 2]).normalized();
    for (const auto& t : m.triangles) {
      const Eigen::Vector3d a = m.vertices_world[t[0]].cast<double>(), b = m.vertices_world[t[1]].cast<double>(),
                            d = m.vertices_world[t[2]].cast<double>();
      const Eigen::Vector3d n = (b - a).cross(d - a);
      const bool cap = (a - axis.back()).norm() < 1e-6;  // the cap's fan starts at the top axis vertex
      const Eigen::Vector3d c = (a + b + d) / 3.0;
      const Eigen::Vector3d out = cap ? top_dir : Eigen::Vector3d(c - nearest_on_axis(axis, c));
      ASSERT_GT(n.dot(out), 0.0) << "plant " << pl.plant_id;
    }
    EXPECT_TRUE(transformed(m, Eigen::Isometry3d(Eigen::Translation3d(1, 2, 0))).outward_closed);
    MeshParams open;
    open.stalk_top_cap = false;
    EXPECT_FALSE(mesh_stalk(pl.stalk, pl.plant_id, open).outward_closed);
    const TriangleMesh leaf = mesh_leaf(pl.leaves.front(), pl.plant_id);
    EXPECT_FALSE(leaf.outward_closed);
    EXPECT_FALSE(merge({m, leaf}).outward_closed);
    EXPECT_TRUE(merge({m, m}).outward_closed);
  }
}

TEST(SimMesh, BadMeshParamsThrowNamingTheField) {
  const Field f = generate_field(small_params());
  MeshParams mp;
  mp.stalk_sides = 2;
  try {
    mesh_field(f, mp);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("MeshParams.stalk_sides"), std::string::npos);
  }
  mp = {};
  mp.leaf_half_samples = 0;
  EXPECT_THROW(mesh_field(f, mp), std::invalid_argument);
  Stalk broken = f.plants[0].stalk;
  broken.radius_m.pop_back();
  EXPECT_THROW(mesh_stalk(broken, 1), std::invalid_argument);
  Leaf broken_leaf = f.plants[0].leaves[0];
  broken_leaf.fold_rad.pop_back();
  EXPECT_THROW(mesh_leaf(broken_leaf, 1), std::invalid_argument);
}

}  // namespace
}  // namespace cornfusion::sim
