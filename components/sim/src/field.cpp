// Field generation: soil height field, then the plants row by row.
#include "cornfusion/sim/field.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "sensor_detail.hpp"

namespace cornfusion::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;

// ---- randomness ------------------------------------------------------------------------------------
// mt19937_64 is fully specified by the standard; the uniform and normal draws below are our own, so the
// field does not depend on a standard library's distribution implementation.
using detail::splitmix64;

class Rng {
 public:
  /// An independent stream per (seed, stream): changing one plant's draws never shifts another's.
  Rng(uint64_t seed, uint64_t stream) : engine_(splitmix64(seed ^ splitmix64(stream + 0x51ED2701ull))) {}

  /// Uniform in [0, 1).
  double unit() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * unit(); }
  double uniform(const UniformRange& r) { return uniform(r.min, r.max); }
  /// Standard normal (Box–Muller), truncated to |z| <= limit by rejection.
  double truncated_normal(double limit) {
    for (;;) {
      const double u1 = 1.0 - unit();  // (0, 1]
      const double u2 = unit();
      const double z = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
      if (std::abs(z) <= limit) return z;
    }
  }

 private:
  std::mt19937_64 engine_;
};

constexpr uint64_t kSoilStream = 0;  // plants use their plant_id as stream

// ---- validation ------------------------------------------------------------------------------------
[[noreturn]] void fail(const char* field, const std::string& what, double got) {
  std::ostringstream os;
  os << "FieldParams." << field << " must be " << what << ", got " << got;
  throw std::invalid_argument(os.str());
}

void finite(const char* field, double v) {
  if (!std::isfinite(v)) fail(field, "finite", v);
}
void positive(const char* field, double v) {
  finite(field, v);
  if (!(v > 0.0)) fail(field, "> 0", v);
}
void non_negative(const char* field, double v) {
  finite(field, v);
  if (!(v >= 0.0)) fail(field, ">= 0", v);
}
void at_most(const char* field, double v, double limit, const char* what) {
  if (v > limit) fail(field, what, v);
}
void range(const char* field, const UniformRange& r, bool sizes) {
  const std::string f(field);
  finite((f + ".min").c_str(), r.min);
  finite((f + ".max").c_str(), r.max);
  if (sizes && !(r.min > 0.0)) fail((f + ".min").c_str(), "> 0", r.min);
  if (r.min > r.max) fail((f + ".max").c_str(), ">= " + f + ".min", r.max);
}
void angle_range(const char* field, const UniformRange& r, double limit_deg) {
  range(field, r, false);
  const std::string f(field);
  if (std::abs(r.min) > limit_deg) fail((f + ".min").c_str(), "within ±" + std::to_string(limit_deg) + " deg", r.min);
  if (std::abs(r.max) > limit_deg) fail((f + ".max").c_str(), "within ±" + std::to_string(limit_deg) + " deg", r.max);
}

// ---- soil --------------------------------------------------------------------------------------------
struct Wave {
  Eigen::Vector2d k;  // wave vector, rad/m
  double phase = 0.0;
  double amplitude_m = 0.0;
};

Soil make_soil(const FieldParams& p, const std::vector<double>& row_y, uint32_t instance_id) {
  Rng rng(p.seed, kSoilStream);
  double y_outer = 0.0;
  for (double y : row_y) y_outer = std::max(y_outer, std::abs(y));
  const double x0 = p.first_plant_x_m - p.soil_margin_m;
  const int plants_along = p.layout == FieldLayout::kSinglePlant ? 1 : p.plants_per_row;
  const double x1 = p.first_plant_x_m + (plants_along - 1) * p.plant_spacing_m + p.soil_margin_m;
  const double y0 = -y_outer - p.soil_margin_m;
  const double y1 = y_outer + p.soil_margin_m;

  Soil soil;
  soil.instance_id = instance_id;
  soil.cell_m = p.soil_cell_m;
  soil.origin_x_m = x0;
  soil.origin_y_m = y0;
  soil.nx = static_cast<int>(std::ceil((x1 - x0) / p.soil_cell_m)) + 1;
  soil.ny = static_cast<int>(std::ceil((y1 - y0) / p.soil_cell_m)) + 1;
  soil.nx = std::max(soil.nx, 2);
  soil.ny = std::max(soil.ny, 2);

  // Low-frequency undulation: a few plane waves; RMS of K sinusoids of amplitude a is a·sqrt(K/2).
  constexpr int kWaves = 6;
  std::vector<Wave> waves(kWaves);
  for (auto& w : waves) {
    const double wavelength = p.soil_unevenness_wavelength_m * rng.uniform(0.5, 2.0);
    const double dir = rng.uniform(0.0, 2.0 * kPi);
    w.k = (2.0 * kPi / wavelength) * Eigen::Vector2d(std::cos(dir), std::sin(dir));
    w.phase = rng.uniform(0.0, 2.0 * kPi);
    w.amplitude_m = p.soil_unevenness_m * std::sqrt(2.0 / kWaves);
  }
  const double ridge_k = 2.0 * kPi / p.row_spacing_m;
  const double ridge_y0 = 0.5 * p.row_spacing_m;  // a row line

  soil.heights_m.resize(static_cast<std::size_t>(soil.nx) * static_cast<std::size_t>(soil.ny));
  for (int j = 0; j < soil.ny; ++j) {
    const double y = y0 + j * soil.cell_m;
    for (int i = 0; i < soil.nx; ++i) {
      const double x = x0 + i * soil.cell_m;
      double h = 0.0;
      for (const auto& w : waves) h += w.amplitude_m * std::sin(w.k.x() * x + w.k.y() * y + w.phase);
      h += 0.5 * p.soil_ridge_height_m * std::cos(ridge_k * (y - ridge_y0));
      soil.heights_m[static_cast<std::size_t>(j) * static_cast<std::size_t>(soil.nx) + static_cast<std::size_t>(i)] = h;
    }
  }

  // Clods: smooth cos² bumps added to the grid.
  const double area = (x1 - x0) * (y1 - y0);
  const auto clods = static_cast<long>(std::floor(p.soil_clod_density_per_m2 * area + 0.5));
  for (long c = 0; c < clods; ++c) {
    const double cx = rng.uniform(x0, x1);
    const double cy = rng.uniform(y0, y1);
    const double r = rng.uniform(p.soil_clod_radius_m);
    const double hc = rng.uniform(p.soil_clod_height_m);
    const int i0 = std::max(0, static_cast<int>(std::floor((cx - r - x0) / soil.cell_m)));
    const int i1 = std::min(soil.nx - 1, static_cast<int>(std::ceil((cx + r - x0) / soil.cell_m)));
    const int j0 = std::max(0, static_cast<int>(std::floor((cy - r - y0) / soil.cell_m)));
    const int j1 = std::min(soil.ny - 1, static_cast<int>(std::ceil((cy + r - y0) / soil.cell_m)));
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const double d = std::hypot(x0 + i * soil.cell_m - cx, y0 + j * soil.cell_m - cy);
        if (d >= r) continue;
        const double c2 = std::cos(0.5 * kPi * d / r);
        soil.heights_m[static_cast<std::size_t>(j) * static_cast<std::size_t>(soil.nx) + static_cast<std::size_t>(i)] +=
            hc * c2 * c2;
      }
    }
  }
  return soil;
}

// ---- plants ------------------------------------------------------------------------------------------
Eigen::Vector3d rotate(const Eigen::Vector3d& v, const Eigen::Vector3d& axis_unit, double angle_rad) {
  return Eigen::AngleAxisd(angle_rad, axis_unit) * v;
}

/// Point and index on a polyline at arc length s (clamped).
Eigen::Vector3d polyline_at(const std::vector<Eigen::Vector3d>& pts, double s, std::size_t* segment) {
  double acc = 0.0;
  for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
    const double len = (pts[k + 1] - pts[k]).norm();
    if (s <= acc + len || k + 2 == pts.size()) {
      const double t = len > 0.0 ? std::clamp((s - acc) / len, 0.0, 1.0) : 0.0;
      *segment = k;
      return pts[k] + t * (pts[k + 1] - pts[k]);
    }
    acc += len;
  }
  *segment = 0;
  return pts.front();
}

double leaf_width_profile(double s) {
  // 30 % of the maximum at the base, ≈ 1 at ~40 % of the length, 0 at the tip.
  return (0.3 + 0.7 * std::sin(kPi * std::pow(s, 0.8))) * (1.0 - s * s * s * s);
}

Leaf make_leaf(const FieldParams& p, const Soil& soil, Rng& rng, const Eigen::Vector3d& base_world,
               double azimuth_rad, int node_index, uint32_t instance_id) {
  Leaf leaf;
  leaf.instance_id = instance_id;
  leaf.node_index = node_index;
  const double ramp = std::min(1.0, node_index / 4.0);
  const double factor = p.lowest_leaf_length_factor + (1.0 - p.lowest_leaf_length_factor) * ramp;
  const double length = rng.uniform(p.leaf_length_m) * factor;
  const double width = rng.uniform(p.leaf_max_width_m);
  const double elevation = rng.uniform(p.leaf_base_elevation_deg) * kDegToRad;
  const double curvature = rng.uniform(p.leaf_curvature_per_m);
  const double droop = rng.uniform(p.leaf_droop_deg) * kDegToRad;
  const double sway = rng.uniform(p.leaf_sway_deg) * kDegToRad;
  const double twist = rng.uniform(p.leaf_twist_deg) * kDegToRad;
  const double fold = rng.uniform(p.leaf_fold_deg) * kDegToRad;
  const double curl = rng.uniform(p.leaf_curl_deg) * kDegToRad;
  leaf.length_m = length;

  const int n = p.leaf_centreline_points;
  const double dl = length / (n - 1);
  const double limit = 85.0 * kDegToRad;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  auto direction = [&](double l) {
    const double u = l / length;
    const double theta = std::clamp(elevation - curvature * l - droop * u * u, -limit, limit);
    const double a = azimuth_rad + sway * u;
    return Eigen::Vector3d(std::cos(theta) * std::cos(a), std::cos(theta) * std::sin(a), std::sin(theta));
  };
  constexpr double kSoilClearance = 0.005;
  leaf.centreline_world.reserve(static_cast<std::size_t>(n));
  Eigen::Vector3d pos = base_world;
  leaf.centreline_world.push_back(pos);
  for (int i = 1; i < n; ++i) {
    pos += dl * direction((i - 0.5) * dl);
    const double floor_z = soil.height_m(pos.x(), pos.y()) + kSoilClearance;
    if (pos.z() < floor_z) pos.z() = floor_z;  // lies on the ground from here
    leaf.centreline_world.push_back(pos);
  }

  const auto count = static_cast<std::size_t>(n);
  leaf.tangent_world.resize(count);
  leaf.side_world.resize(count);
  leaf.normal_world.resize(count);
  leaf.half_width_m.resize(count);
  leaf.fold_rad.resize(count);
  leaf.curl_rad.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t a = i == 0 ? 0 : i - 1;
    const std::size_t b = i + 1 == count ? i : i + 1;
    Eigen::Vector3d t = leaf.centreline_world[b] - leaf.centreline_world[a];
    t = t.norm() > 0.0 ? Eigen::Vector3d(t.normalized()) : direction(static_cast<double>(i) * dl);
    Eigen::Vector3d n0 = up - up.dot(t) * t;
    n0.normalize();  // |t·z| <= sin 85° (or ground-hugging), never degenerate
    const Eigen::Vector3d s0 = n0.cross(t);
    const double u = static_cast<double>(i) / static_cast<double>(count - 1);
    const double phi = twist * u;
    const Eigen::Vector3d side = std::cos(phi) * s0 + std::sin(phi) * n0;
    leaf.tangent_world[i] = t;
    leaf.side_world[i] = side;
    leaf.normal_world[i] = t.cross(side);
    leaf.half_width_m[i] = i + 1 == count ? 0.0 : 0.5 * width * leaf_width_profile(u);
    leaf.fold_rad[i] = fold * (1.0 - 0.6 * u);
    leaf.curl_rad[i] = curl;
  }
  return leaf;
}

Plant make_plant(const FieldParams& p, const Soil& soil, double row_y, int row_index, int index_in_row,
                 uint32_t plant_id, uint32_t* next_instance_id) {
  Rng rng(p.seed, plant_id);
  Plant plant;
  plant.plant_id = plant_id;
  plant.row_index = row_index;
  plant.index_in_row = index_in_row;

  const bool single = p.layout == FieldLayout::kSinglePlant;
  const double jitter_along = p.plant_jitter_along_m * rng.truncated_normal(2.0);
  const double jitter_across = p.plant_jitter_across_m * rng.truncated_normal(2.0);
  const double x = p.first_plant_x_m + index_in_row * p.plant_spacing_m + (single ? 0.0 : jitter_along);
  const double y = row_y + (single ? 0.0 : jitter_across);
  plant.base_world = Eigen::Vector3d(x, y, soil.height_m(x, y));

  const double height = rng.uniform(p.stalk_height_m);
  const double r_base = 0.5 * rng.uniform(p.stalk_base_diameter_m);
  const double tilt = rng.uniform(0.0, p.stalk_tilt_max_deg) * kDegToRad;
  const double tilt_az = rng.uniform(0.0, 2.0 * kPi);
  const double bend = rng.uniform(0.0, p.stalk_bend_max_deg) * kDegToRad;
  const double bend_az = rng.uniform(0.0, 2.0 * kPi);
  const double leaf_plane = rng.uniform(p.leaf_plane_azimuth_deg) * kDegToRad + 0.5 * kPi;

  // Axis: a circular arc (constant bend rate) starting in the tilted direction, sampled every segment.
  const Eigen::Vector3d dir0(std::sin(tilt) * std::cos(tilt_az), std::sin(tilt) * std::sin(tilt_az), std::cos(tilt));
  const Eigen::Vector3d bend_axis(-std::sin(bend_az), std::cos(bend_az), 0.0);
  const double below = p.stalk_below_soil_m;
  const double total = below + height;
  const int segments = std::max(1, static_cast<int>(std::ceil(total / p.stalk_segment_length_m)));
  const double ds = total / segments;
  auto radius_at = [&](double s) {
    const double above = std::clamp((s - below) / height, 0.0, 1.0);
    return r_base * (1.0 - (1.0 - p.stalk_top_diameter_ratio) * above);
  };
  plant.stalk.instance_id = (*next_instance_id)++;
  Eigen::Vector3d pos = plant.base_world - below * dir0;
  plant.stalk.axis_world.push_back(pos);
  plant.stalk.radius_m.push_back(radius_at(0.0));
  for (int k = 1; k <= segments; ++k) {
    pos += ds * rotate(dir0, bend_axis, bend * ((k - 0.5) * ds / total));
    plant.stalk.axis_world.push_back(pos);
    plant.stalk.radius_m.push_back(radius_at(k * ds));
  }

  // Nodes, one leaf each, alternating sides.
  for (double h = rng.uniform(p.first_node_height_m); h <= height - p.top_node_clearance_m;
       h += rng.uniform(p.internode_length_m)) {
    plant.node_heights_m.push_back(h);
  }
  const bool sheaths = p.sheath_fraction.max > 0.0;
  for (std::size_t k = 0; k < plant.node_heights_m.size(); ++k) {
    // The collar (where the blade leaves the stalk) is a sheath's length above the node.
    double sheath_m = 0.0;
    if (sheaths) {
      const double next = k + 1 < plant.node_heights_m.size() ? plant.node_heights_m[k + 1] : height;
      sheath_m = rng.uniform(p.sheath_fraction) * (next - plant.node_heights_m[k]);
    }
    const double s_node = below + plant.node_heights_m[k];
    const double s = s_node + sheath_m;
    std::size_t seg = 0;
    const Eigen::Vector3d on_axis = polyline_at(plant.stalk.axis_world, s, &seg);
    const Eigen::Vector3d t = (plant.stalk.axis_world[seg + 1] - plant.stalk.axis_world[seg]).normalized();
    const double az = leaf_plane + (k % 2 == 1 ? kPi : 0.0) +
                      rng.uniform(-p.leaf_azimuth_jitter_deg, p.leaf_azimuth_jitter_deg) * kDegToRad;
    Eigen::Vector3d d(std::cos(az), std::sin(az), 0.0);
    d = (d - d.dot(t) * t).normalized();
    const double r_surface = sheaths ? p.sheath_radius_factor * radius_at(s) : radius_at(s);
    const Eigen::Vector3d leaf_base = on_axis + r_surface * d;
    Leaf leaf = make_leaf(p, soil, rng, leaf_base, std::atan2(d.y(), d.x()), static_cast<int>(k), (*next_instance_id)++);
    if (sheath_m > 0.0) {
      const int pieces = std::max(1, static_cast<int>(std::ceil(sheath_m / p.stalk_segment_length_m)));
      for (int i = 0; i <= pieces; ++i) {
        const double si = s_node + sheath_m * i / pieces;
        std::size_t unused = 0;
        leaf.sheath_axis_world.push_back(polyline_at(plant.stalk.axis_world, si, &unused));
        leaf.sheath_radius_m.push_back(p.sheath_radius_factor * radius_at(si));
      }
    }
    plant.leaves.push_back(std::move(leaf));
  }
  return plant;
}

}  // namespace

double Soil::height_m(double x_m, double y_m) const {
  const double fx = std::clamp((x_m - origin_x_m) / cell_m, 0.0, static_cast<double>(nx - 1));
  const double fy = std::clamp((y_m - origin_y_m) / cell_m, 0.0, static_cast<double>(ny - 1));
  const int i = std::min(static_cast<int>(fx), nx - 2);
  const int j = std::min(static_cast<int>(fy), ny - 2);
  const double u = fx - i;
  const double v = fy - j;
  const double h00 = vertex_height_m(i, j);
  const double h10 = vertex_height_m(i + 1, j);
  const double h01 = vertex_height_m(i, j + 1);
  const double h11 = vertex_height_m(i + 1, j + 1);
  if (u >= v) return h00 + u * (h10 - h00) + v * (h11 - h10);
  return h00 + v * (h01 - h00) + u * (h11 - h01);
}

const Plant* Field::find_plant(uint32_t plant_id) const {
  if (plant_id == 0 || plant_id > plants.size()) return nullptr;
  return &plants[plant_id - 1];
}

void validate(const FieldParams& p) {
  if (p.rows_per_side < 1) fail("rows_per_side", ">= 1", p.rows_per_side);
  positive("row_spacing_m", p.row_spacing_m);
  if (p.plants_per_row < 1) fail("plants_per_row", ">= 1", p.plants_per_row);
  finite("first_plant_x_m", p.first_plant_x_m);
  positive("plant_spacing_m", p.plant_spacing_m);
  non_negative("plant_jitter_along_m", p.plant_jitter_along_m);
  if (4.0 * p.plant_jitter_along_m >= p.plant_spacing_m)
    fail("plant_jitter_along_m", "< plant_spacing_m / 4 (plants could swap)", p.plant_jitter_along_m);
  non_negative("plant_jitter_across_m", p.plant_jitter_across_m);
  if (4.0 * p.plant_jitter_across_m >= p.row_spacing_m)
    fail("plant_jitter_across_m", "< row_spacing_m / 4", p.plant_jitter_across_m);

  range("stalk_height_m", p.stalk_height_m, true);
  range("stalk_base_diameter_m", p.stalk_base_diameter_m, true);
  positive("stalk_top_diameter_ratio", p.stalk_top_diameter_ratio);
  at_most("stalk_top_diameter_ratio", p.stalk_top_diameter_ratio, 1.0, "in (0, 1]");
  non_negative("stalk_tilt_max_deg", p.stalk_tilt_max_deg);
  if (p.stalk_tilt_max_deg >= 45.0) fail("stalk_tilt_max_deg", "< 45", p.stalk_tilt_max_deg);
  non_negative("stalk_bend_max_deg", p.stalk_bend_max_deg);
  if (p.stalk_bend_max_deg >= 45.0) fail("stalk_bend_max_deg", "< 45", p.stalk_bend_max_deg);
  positive("stalk_segment_length_m", p.stalk_segment_length_m);
  non_negative("stalk_below_soil_m", p.stalk_below_soil_m);

  range("first_node_height_m", p.first_node_height_m, false);
  non_negative("first_node_height_m.min", p.first_node_height_m.min);
  range("internode_length_m", p.internode_length_m, true);
  non_negative("top_node_clearance_m", p.top_node_clearance_m);
  angle_range("leaf_plane_azimuth_deg", p.leaf_plane_azimuth_deg, 180.0);
  non_negative("leaf_azimuth_jitter_deg", p.leaf_azimuth_jitter_deg);
  at_most("leaf_azimuth_jitter_deg", p.leaf_azimuth_jitter_deg, 90.0, "<= 90");
  range("leaf_length_m", p.leaf_length_m, true);
  positive("lowest_leaf_length_factor", p.lowest_leaf_length_factor);
  at_most("lowest_leaf_length_factor", p.lowest_leaf_length_factor, 1.0, "in (0, 1]");
  range("leaf_max_width_m", p.leaf_max_width_m, true);
  angle_range("leaf_base_elevation_deg", p.leaf_base_elevation_deg, 90.0);
  range("leaf_curvature_per_m", p.leaf_curvature_per_m, false);
  non_negative("leaf_curvature_per_m.min", p.leaf_curvature_per_m.min);
  angle_range("leaf_droop_deg", p.leaf_droop_deg, 180.0);
  angle_range("leaf_sway_deg", p.leaf_sway_deg, 180.0);
  angle_range("leaf_twist_deg", p.leaf_twist_deg, 360.0);
  angle_range("leaf_fold_deg", p.leaf_fold_deg, 90.0);
  angle_range("leaf_curl_deg", p.leaf_curl_deg, 270.0);
  if (p.leaf_centreline_points < 3) fail("leaf_centreline_points", ">= 3", p.leaf_centreline_points);
  range("sheath_fraction", p.sheath_fraction, false);
  non_negative("sheath_fraction.min", p.sheath_fraction.min);
  at_most("sheath_fraction.max", p.sheath_fraction.max, 0.95, "<= 0.95 (a blade needs room above its collar)");
  if (!(p.sheath_radius_factor > 1.0)) fail("sheath_radius_factor", "> 1", p.sheath_radius_factor);
  finite("single_plant_y_m", p.single_plant_y_m);

  non_negative("soil_margin_m", p.soil_margin_m);
  positive("soil_cell_m", p.soil_cell_m);
  non_negative("soil_unevenness_m", p.soil_unevenness_m);
  positive("soil_unevenness_wavelength_m", p.soil_unevenness_wavelength_m);
  finite("soil_ridge_height_m", p.soil_ridge_height_m);
  non_negative("soil_clod_density_per_m2", p.soil_clod_density_per_m2);
  range("soil_clod_radius_m", p.soil_clod_radius_m, true);
  range("soil_clod_height_m", p.soil_clod_height_m, false);
  // A grid of more than ~50 M vertices is certainly a unit mistake (cm for m); refuse before allocating.
  const double extent_x = (p.plants_per_row - 1) * p.plant_spacing_m + 2.0 * p.soil_margin_m;
  const double extent_y = (2.0 * p.rows_per_side - 1.0) * p.row_spacing_m + 2.0 * p.soil_margin_m;
  const double cells = (extent_x / p.soil_cell_m + 1.0) * (extent_y / p.soil_cell_m + 1.0);
  if (cells > 5e7) fail("soil_cell_m", "coarse enough for <= 5e7 grid vertices", p.soil_cell_m);
}

Field generate_field(const FieldParams& p) {
  validate(p);
  Field field;
  field.params = p;
  if (p.layout == FieldLayout::kSinglePlant) {
    field.row_y_m.push_back(p.single_plant_y_m);
  } else {
    for (int k = 1; k <= p.rows_per_side; ++k) {
      const double y = (k - 0.5) * p.row_spacing_m;
      field.row_y_m.push_back(y);
      field.row_y_m.push_back(-y);
    }
  }
  uint32_t next_id = 1;
  field.soil = make_soil(p, field.row_y_m, next_id++);
  // (row, index in row) in plant-id order.
  std::vector<std::pair<int, int>> order;
  const int per_row = p.layout == FieldLayout::kSinglePlant ? 1 : p.plants_per_row;
  const int rows = static_cast<int>(field.row_y_m.size());
  if (p.numbering == PlantNumbering::kAlongInterRow) {
    // By x, then the rows nearest the inter-row first, left (y > 0) before right.
    std::vector<int> by_distance(static_cast<std::size_t>(rows));
    for (int r = 0; r < rows; ++r) by_distance[static_cast<std::size_t>(r)] = r;  // row_y_m is already +-½s, +-1½s, ...
    for (int k = 0; k < per_row; ++k) {
      for (int r : by_distance) order.emplace_back(r, k);
    }
  } else {
    for (int r = 0; r < rows; ++r) {
      for (int k = 0; k < per_row; ++k) order.emplace_back(r, k);
    }
  }
  uint32_t plant_id = 1;
  for (const auto& [r, k] : order) {
    field.plants.push_back(make_plant(p, field.soil, field.row_y_m[static_cast<std::size_t>(r)], r, k, plant_id++, &next_id));
  }
  field.max_instance_id = next_id - 1;
  return field;
}

}  // namespace cornfusion::sim
