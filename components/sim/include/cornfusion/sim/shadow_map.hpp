// A shadow map along one fixed direction (the sun's): an orthographic grid of rays cast through a scene
// against that direction (or, the same first hits up to float rounding, its triangles rasterised along
// it: TriangleRaster::render_parallel()), covering the scene's bounding box, each storing how far along
// the direction its first hit lies. It answers "is the ray from p along the direction blocked?" without
// casting it where the answer is clear, and says "don't know" where it is not (the caller then casts
// the ray).
//
// A query looks at the 2 x 2 texel lines around p. Each line's first hit is compared with the plane
// through p parallel to the receiving surface (normal m, on the side facing the direction): a hit
// more than `bias_m` above that plane (along the direction) is an occluder, anything else is the
// receiver itself or lies below it. All four lines occluded: blocked; none: free. Mixed (a shadow edge
// passes between the lines): the bilinear blend of the four verdicts at p decides where it is clearly
// below or above 1/2 (edge_margin), else unknown; so edges move by a fraction of a texel at most
// where the occluder's outline is straight over a texel (4 mm by default: about half the sun's
// penumbra at 1 m). A receiver nearly parallel to the direction (m . d < min_receiver_cos), or a ray
// that ends before it leaves the map's box: unknown. Lines outside the map's rectangle miss the
// bounding box, so they count as free. Occluders narrower than a texel can slip between the lines.
// Over the default field (4 mm texels, default sun, edge_margin 0.5: never unknown but for oblique
// receivers) the answers agree with the camera's shadow rays on ~98.4 % (~95 % of the others lie within
// 6 mm of a shadow edge); with edge_margin 0.25 ~6 % come back unknown and the rest agree on ~99.6 %.
// triangle() answers a whole triangle at once where it can, triangle_points() a lattice of its points (what
// EmbreeScene keeps per raster triangle for the camera's pixels: RasterCaster::resolve() with the sun).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "cornfusion/sim/raster.hpp"
#include "cornfusion/sim/ray_caster.hpp"

namespace cornfusion::sim {

/// Resolution and tolerances of a SunShadowMap.
struct ShadowMapParams {
  float texel_m = 0.004f;          ///< spacing of the map's lines [m] (memory: 4 bytes per texel)
  float bias_m = 0.0005f;          ///< an occluder must be this far above the receiver's plane [m]
  float min_receiver_cos = 0.05f;  ///< below: the receiver is too oblique for the map (unknown)
  /// Mixed neighbourhoods: the bilinear blend of the four verdicts below this is free, above
  /// 1 - this blocked, in between unknown. 0 = every mixed neighbourhood is unknown (exact but for
  /// sub-texel occluders); 0.5 = never unknown (a plain, interpolated shadow map; the default since
  /// 2026-12-17: an edge then lies within half a texel of the rays' one, less than the sun's penumbra,
  /// which the simulator does not model, and the camera needs no fallback rays: -10 % camera time).
  float edge_margin = 0.5f;
  /// triangle(): a triangle is lit everywhere where no line around it sees more than this * (1 + 1 /
  /// cos(incidence)) above its plane (plus bias_m) [m] (about what a camera lifts its shadow rays by:
  /// 2 mm * (1 + 1 / cos) and more with distance).
  float triangle_free_m = 0.003f;
  /// triangle(): shadowed everywhere where every line around it sees an occluder more than this * (1 +
  /// 1 / cos(incidence)) above its plane (plus bias_m) [m].
  float triangle_blocked_m = 0.004f;
  /// triangle(): the lines within this many texels (Chebyshev) of the triangle decide (an occluder a
  /// shadow ray from a point of the triangle meets lies on the lines within half a texel of the ray, and
  /// the ray starts lifted off the surface by up to ~0.6 texel sideways). With these three defaults
  /// over the default field (test_sim_raster, 3 views): half of the camera's shadow receivers lie on a
  /// triangle the map answers whole, and those answers agree with shadow rays on 99.93 % (query(): 99.6).
  float triangle_reach_texels = 1.2f;
};

/// Thread safety: the queries are const and may run concurrently; update() must run alone.
class SunShadowMap {
 public:
  enum class Answer : uint8_t { kFree = 0, kBlocked = 1, kUnknown = 2 };

  /// Casts the map's rays through `scene` (one per texel, in 4 x 4 texel packets).
  /// @throws std::invalid_argument if direction_world is not finite and non-zero, bounds_world is
  ///         empty, texel_m is not > 0 or the map would exceed 2^28 texels.
  SunShadowMap(const RayCaster& scene, const Eigen::Vector3f& direction_world, const Eigen::AlignedBox3f& bounds_world,
               const ShadowMapParams& params = {});

  /// The same map from the triangles of `raster` (TriangleRaster::render_parallel(): no rays; 0.57 G
  /// instead of 1.93 G instructions over the default field; the first hits agree with the rays' up to
  /// float rounding and ties at triangle edges: test_sim_raster).
  /// `raster` must hold what the scene the rays would be cast through holds.
  /// @throws std::invalid_argument as above, or if `raster` has uncommitted changes.
  SunShadowMap(const TriangleRaster& raster, const Eigen::Vector3f& direction_world,
               const Eigen::AlignedBox3f& bounds_world, const ShadowMapParams& params = {});

  /// The (unit) direction the map was built for.
  const Eigen::Vector3f& direction() const { return d_; }
  const Eigen::AlignedBox3f& bounds() const { return bounds_; }
  int width() const { return nx_; }
  int height() const { return ny_; }

  /// Whether `box` lies inside the map's bounds (so update() can keep the map exact).
  bool covers(const Eigen::AlignedBox3f& box) const { return bounds_.contains(box); }

  /// Re-casts the texels whose lines pass through `box_world` (after the scene changed inside it).
  void update(const RayCaster& scene, const Eigen::AlignedBox3f& box_world);
  /// The same from `raster`'s triangles (see the constructor). @throws std::invalid_argument if
  /// `raster` has uncommitted changes.
  void update(const TriangleRaster& raster, const Eigen::AlignedBox3f& box_world);

  /// Texel (i, j)'s first hit along the direction (d . p), -infinity where its line meets nothing.
  /// @pre 0 <= i < width(), 0 <= j < height().
  float first_hit(int i, int j) const { return at(index(i, j)); }

  /// See the file comment. `origin` is the shadow ray's origin (already lifted off the surface),
  /// `receiver_normal` the unit surface normal on the side facing the direction; a ray longer than
  /// max_range_m is assumed (unknown if the map reaches farther along the direction than that).
  Answer query(const Eigen::Vector3f& origin_world, const Eigen::Vector3f& receiver_normal_world,
               float max_range_m) const;

  /// The answer for every point of triangle (a, b, c) at once, where the map can give one: kFree where
  /// none of the lines within triangle_reach_texels of the triangle sees anything more than bias_m +
  /// triangle_free_m (1 + 1 / cos) above the triangle's plane; kBlocked where all of them see something more than bias_m +
  /// triangle_blocked_m (1 + 1 / cos) above it (cos = |n . d|, n the triangle's unit normal); kUnknown
  /// otherwise (a shadow edge or the surface's own relief nearby), for a degenerate triangle and where
  /// cos < min_receiver_cos: then ask query() per point. Shadow rays are assumed long enough to leave
  /// the map's box. Cost: ~25 lines for a 1 cm triangle at 4 mm texels.
  Answer triangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c) const;

  /// query() at the (n + 1)(n + 2) / 2 lattice points a + (i / n)(b - a) + (j / n)(c - a), i + j <= n, in
  /// the order j = 0 .. n, then i = 0 .. n - j, each for a shadow ray from the point lifted lift_m along the
  /// triangle's normal on the side facing the direction and lift_m along the direction (as RgbdCamera
  /// lifts its shadow rays), that normal as the receiver's and rays long enough to leave the box. All
  /// kUnknown for a degenerate triangle or n < 1. @pre answers points to (n + 1)(n + 2) / 2 elements.
  void triangle_points(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c, int n,
                       float lift_m, Answer* answers) const;

  /// query() for n origins at once (faster; the same answers). @pre the arrays point to n elements.
  void query(const Eigen::Vector3f* origins_world, const Eigen::Vector3f* receiver_normals_world, std::size_t n,
             float max_range_m, Answer* answers) const;

 private:
  /// The grid over bounds_world along direction_world (every texel: no hit). @throws as the constructors.
  void init(const Eigen::Vector3f& direction_world, const Eigen::AlignedBox3f& bounds_world);
  /// The texel rectangle [i0, i1) x [j0, j1) whose lines may pass through `box_world`.
  void texel_rect(const Eigen::AlignedBox3f& box_world, int* i0, int* i1, int* j0, int* j1) const;
  void cast_rect(const RayCaster& scene, int i0, int i1, int j0, int j1);
  void raster_rect(const TriangleRaster& raster, int i0, int i1, int j0, int j1);
  /// Texel (i, j): 4 x 4 texel blocks of one cache line each (a query's 2 x 2 texels mostly fall in
  /// one), row-major within and between blocks.
  std::size_t column_offset(int i) const {
    return (static_cast<std::size_t>(i >> 2) << 4) + static_cast<std::size_t>(i & 3);
  }
  std::size_t row_offset(int j) const {
    return ((static_cast<std::size_t>(j >> 2) * static_cast<std::size_t>(bx_)) << 4) + static_cast<std::size_t>((j & 3) * 4);
  }
  std::size_t index(int i, int j) const { return column_offset(i) + row_offset(j); }
  float& at(std::size_t index) { return blocks_[index >> 4].s[index & 15]; }
  float at(std::size_t index) const { return blocks_[index >> 4].s[index & 15]; }

  ShadowMapParams params_;
  Eigen::Vector3f d_ = Eigen::Vector3f::UnitZ();
  Eigen::Vector3f e1_ = Eigen::Vector3f::UnitX();  ///< map axes, perpendicular to d_
  Eigen::Vector3f e2_ = Eigen::Vector3f::UnitY();
  Eigen::AlignedBox3f bounds_;
  float a0_ = 0.0f, b0_ = 0.0f;  ///< map-plane coordinates of the grid's corner
  float s_top_ = 0.0f;           ///< along d_: the rays start here (above the box)
  float s_span_ = 0.0f;          ///< and run this far
  float inv_texel_ = 1.0f;
  int nx_ = 0, ny_ = 0;
  int bx_ = 0;  ///< blocks per row
  struct alignas(64) Block {
    float s[16];
  };
  static_assert(sizeof(Block) == 16 * sizeof(float), "the texels of consecutive blocks are one array (query())");
  std::vector<Block> blocks_;  ///< per texel (index()): d_ . (its line's first hit), -inf = none
};

}  // namespace cornfusion::sim
