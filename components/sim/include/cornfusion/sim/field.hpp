// The seeded corn-field model: rows of plants (tapered, tilted stalks with leaves at their nodes,
// leaves as curved, twisted, folded ribbons) on uneven soil with clods. Plain data, no geometry
// library: mesh.hpp turns it into triangles, scene.hpp ray casts those.
//
// World frame ("field"): x along the rows, y to the left, z up; z = 0 is the mean soil surface.
// The robot's inter-row is centred on y = 0; rows lie at y = ±(k − ½)·row_spacing_m, k = 1..rows_per_side.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace cornfusion::sim {

/// corn_msgs ObjectClass values carried by every triangle and ray hit.
inline constexpr uint8_t kClassSoil = 0;
inline constexpr uint8_t kClassLeaf = 1;
inline constexpr uint8_t kClassStalk = 2;

/// A closed interval [min, max] a value is drawn from uniformly. min == max gives that value.
struct UniformRange {
  double min = 0.0;
  double max = 0.0;
};

/// How plants are laid out.
enum class FieldLayout {
  kRows,         ///< rows_per_side rows on each side of the inter-row, plants_per_row each
  kSinglePlant,  ///< one plant at (first_plant_x_m, single_plant_y_m), no jitter (the lab's corn model)
};

/// How plant ids are assigned.
enum class PlantNumbering {
  kRowByRow,       ///< row 0 along +x, then row 1, ... (Field::row_y_m order)
  kAlongInterRow,  ///< by nominal x, then by row (left row first): the two plants flanking the inter-row at
                   ///< one position get consecutive ids, as in the paper's field test (site 1 sees plants 1-8)
};

/// Everything that shapes a field. Defaults: a young-to-mid-season maize field as the paper's robot
/// sees it (it only sees the lower ~1 m of the plants). Checked by validate(): see there.
struct FieldParams {
  uint64_t seed = 1;  ///< the only source of randomness; same seed + same params → same field, bit for bit

  // ---- layout -----------------------------------------------------------------------------------
  FieldLayout layout = FieldLayout::kRows;
  PlantNumbering numbering = PlantNumbering::kRowByRow;
  double single_plant_y_m = 0.30;      ///< kSinglePlant: the plant's y (its x is first_plant_x_m)
  int rows_per_side = 2;               ///< rows on each side of the robot's inter-row (≥ 1)
  double row_spacing_m = 0.60;         ///< between neighbouring rows
  int plants_per_row = 25;             ///< ≥ 1; row length ≈ plants_per_row · plant_spacing_m
  double first_plant_x_m = 0.0;        ///< nominal x of the first plant of every row
  double plant_spacing_m = 0.40;       ///< nominal distance between neighbouring plants of a row
  double plant_jitter_along_m = 0.04;  ///< σ of a plant's along-row position error (truncated at ±2σ)
  double plant_jitter_across_m = 0.02; ///< σ of a plant's offset from the row line (truncated at ±2σ)

  // ---- stalk --------------------------------------------------------------------------------------
  UniformRange stalk_height_m{1.0, 1.5};           ///< modelled stalk length above the soil (the upper canopy is omitted)
  UniformRange stalk_base_diameter_m{0.020, 0.030}; ///< diameter at the soil
  double stalk_top_diameter_ratio = 0.6;           ///< top diameter / base diameter (linear taper), in (0, 1]
  double stalk_tilt_max_deg = 6.0;                 ///< tilt from vertical drawn in [0, max], azimuth uniform
  double stalk_bend_max_deg = 4.0;                 ///< total bend of the axis over its length, drawn in [0, max]
  double stalk_segment_length_m = 0.05;            ///< spacing of the axis polyline's vertices
  double stalk_below_soil_m = 0.05;                ///< the axis starts this deep, so no gap shows at the soil

  // ---- nodes and leaves -------------------------------------------------------------------------
  UniformRange first_node_height_m{0.06, 0.14};  ///< along the axis, above the soil
  UniformRange internode_length_m{0.12, 0.20};   ///< between consecutive nodes; one leaf per node
  double top_node_clearance_m = 0.08;            ///< no node closer than this to the stalk top
  UniformRange leaf_plane_azimuth_deg{-40.0, 40.0};  ///< per plant: 0 = leaves point across the row (±y)
  double leaf_azimuth_jitter_deg = 20.0;         ///< leaves alternate sides (180°) ± up to this
  UniformRange leaf_length_m{0.45, 0.85};        ///< midrib length (scaled down for the lowest nodes)
  double lowest_leaf_length_factor = 0.6;        ///< length factor at node 0, rising linearly to 1 at node 4
  UniformRange leaf_max_width_m{0.05, 0.09};     ///< ≈ width at the widest point (~40 % of the length); 30 % at the base, 0 at the tip
  UniformRange leaf_base_elevation_deg{25.0, 60.0};  ///< midrib angle above horizontal at the base
  UniformRange leaf_curvature_per_m{0.8, 3.0};   ///< downward bending rate of the midrib (rad per metre)
  UniformRange leaf_droop_deg{0.0, 45.0};        ///< extra tip droop, growing quadratically along the leaf
  UniformRange leaf_sway_deg{-15.0, 15.0};       ///< horizontal drift of the midrib's azimuth, base → tip
  UniformRange leaf_twist_deg{-60.0, 60.0};      ///< rotation of the blade about the midrib, base → tip
  UniformRange leaf_fold_deg{5.0, 35.0};         ///< V-fold at the base: each half raised by this (fades to 40 % at the tip)
  UniformRange leaf_curl_deg{0.0, 90.0};         ///< rolling: a half-blade's cross-section turns by this, midrib → edge
  int leaf_centreline_points = 25;               ///< midrib polyline vertices (≥ 3)
  /// Leaf sheaths: the part of a leaf wrapped round the stalk from its node up to the collar, as a fraction of
  /// the internode above the node; the blade starts at the collar. {0, 0} (default): no sheaths, blades start
  /// at the node. Sheaths hide the stalk, so they split its visible part into segments (paper Fig. 19).
  UniformRange sheath_fraction{0.0, 0.0};
  double sheath_radius_factor = 1.15;            ///< sheath radius / stalk radius at the same height (> 1)

  // ---- soil ----------------------------------------------------------------------------------------
  double soil_margin_m = 0.5;             ///< soil extends this far beyond the outer rows and the row ends
  double soil_cell_m = 0.02;              ///< height-field grid spacing
  double soil_unevenness_m = 0.015;       ///< RMS of the low-frequency undulation
  double soil_unevenness_wavelength_m = 1.5;  ///< dominant wavelength; components drawn in [0.5, 2]× this
  double soil_ridge_height_m = 0.02;      ///< rows raised by this over the inter-row centres (cosine profile)
  double soil_clod_density_per_m2 = 8.0;  ///< clods (smooth bumps in the height field) per square metre
  UniformRange soil_clod_radius_m{0.015, 0.04};
  UniformRange soil_clod_height_m{0.008, 0.025};
};

/// Checks `p`. @throws std::invalid_argument naming the first offending field (e.g. "FieldParams.row_spacing_m
/// must be > 0, got -0.6"): non-positive spacings/lengths/counts, ranges with min > max or negative where a
/// size is meant, angles outside their sensible span (tilt/bend ≥ 45°, elevation outside ±90°), jitter so
/// large that neighbouring plants could swap (4·σ_along ≥ plant_spacing_m), non-finite values.
void validate(const FieldParams& p);

/// A stalk: its axis as a polyline from below the soil to the top, with the radius at every vertex.
struct Stalk {
  uint32_t instance_id = 0;
  std::vector<Eigen::Vector3d> axis_world;  ///< ≥ 2 vertices, bottom first
  std::vector<double> radius_m;             ///< one per axis vertex, > 0
};

/// A leaf blade as a ribbon: the midrib polyline and, at every vertex, a right-handed orthonormal frame
/// (tangent along the midrib, side across the blade, normal = tangent × side = the upper face) and the
/// local cross-section shape (see mesh_leaf() for how it is swept). All vectors have one entry per midrib
/// vertex. A scenario may edit a leaf (e.g. move its tip) and re-mesh it; keep the frames orthonormal.
struct Leaf {
  uint32_t instance_id = 0;
  int node_index = 0;                          ///< 0 = lowest node of its plant
  double length_m = 0.0;                       ///< midrib length
  std::vector<Eigen::Vector3d> centreline_world;  ///< base (on the stalk surface) first
  std::vector<Eigen::Vector3d> tangent_world;     ///< unit, towards the tip
  std::vector<Eigen::Vector3d> side_world;        ///< unit, across the blade, ⟂ tangent
  std::vector<Eigen::Vector3d> normal_world;      ///< unit, the upper face, = tangent × side
  std::vector<double> half_width_m;            ///< half the blade width (0 at the tip)
  std::vector<double> fold_rad;                ///< each half raised by this at the midrib (V-fold)
  std::vector<double> curl_rad;                ///< a half's cross-section turns by this from midrib to edge
  /// The sheath round the stalk (same instance): an axis polyline (bottom = node first) with radii; empty = none.
  std::vector<Eigen::Vector3d> sheath_axis_world;
  std::vector<double> sheath_radius_m;
};

/// One plant: a stalk and the leaves at its nodes.
struct Plant {
  uint32_t plant_id = 0;   ///< 1..N: row by row (see Field::row_y_m), along +x within a row
  int row_index = 0;
  int index_in_row = 0;
  Eigen::Vector3d base_world = Eigen::Vector3d::Zero();  ///< where the axis meets the soil
  Stalk stalk;
  std::vector<double> node_heights_m;  ///< arc length along the axis above the soil, one per leaf
  std::vector<Leaf> leaves;            ///< leaves[i] attaches at node_heights_m[i]
};

/// The soil as a height field over a regular grid. Cell (i, j) spans [x_i, x_{i+1}] × [y_j, y_{j+1}] and is
/// split into two triangles along its (x_i, y_j)–(x_{i+1}, y_{j+1}) diagonal, exactly as mesh_soil() does.
struct Soil {
  uint32_t instance_id = 0;
  double origin_x_m = 0.0;  ///< x of grid column 0
  double origin_y_m = 0.0;  ///< y of grid row 0
  double cell_m = 0.0;
  int nx = 0;  ///< vertices along x (≥ 2)
  int ny = 0;  ///< vertices along y (≥ 2)
  std::vector<double> heights_m;  ///< nx·ny, index j·nx + i

  /// Height of the triangulated surface at (x, y); outside the grid the nearest edge value is used.
  double height_m(double x_m, double y_m) const;
  double vertex_height_m(int i, int j) const { return heights_m[static_cast<std::size_t>(j) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(i)]; }
};

/// A generated field. Instance ids: soil 1, then per plant (in plant_id order) its stalk, then its leaves
/// bottom to top; all unique, none 0. row_y_m has one entry for kSinglePlant.
struct Field {
  FieldParams params;
  std::vector<double> row_y_m;  ///< row r's line: y = row_y_m[r]; order: +½s, −½s, +1½s, −1½s, ...
  std::vector<Plant> plants;    ///< plants[k].plant_id == k + 1
  Soil soil;
  uint32_t max_instance_id = 0;

  /// @return the plant with this id, or nullptr.
  const Plant* find_plant(uint32_t plant_id) const;
};

/// Generates the field described by `p`. Deterministic: a local std::mt19937_64 seeded with p.seed drives
/// every draw in a fixed order (std distributions are those of libstdc++, so results are bit-identical
/// for a given standard library).
/// @throws std::invalid_argument as validate().
Field generate_field(const FieldParams& p);

}  // namespace cornfusion::sim
