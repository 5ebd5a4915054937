// An RGB-D camera like the RealSense D435, as its driver publishes it with depth aligned to colour:
// rgb8 colour, 16UC1 depth in millimetres (0 = invalid) and, as ground truth, instance / class images
// of the same size. One ray per pixel through its centre, cast from the colour imager's optical centre.
//
// Depth error model (all of it on the optical-axis depth z, as the D435 reports z, not range):
//   sigma_z(z) = k * z^2 * (1 + g * ((z_min + b - z) / b)^2 for z < z_min + b)   (RMS, Gaussian;
//   drawn from 4096 unit-variance normal quantiles, so the tails stop at 3.7 sigma)
//   invalid (0) when the true z < z_min or > z_max;
//   holes: per pixel dropout with p = p0 + p2 * z^2, combined (independently) with a grazing-angle
//   dropout p_g = clamp(1 - cos(incidence) / cos(grazing_start_deg), 0, 1): 0 up to the start angle,
//   1 at 90 deg;
//   flying pixels: at a depth discontinuity (a 4-neighbour farther or nearer by more than
//   edge_jump_abs_m + edge_jump_rel * z) the pixel, with probability `flying_pixel_probability`, takes
//   a depth uniformly between its own and that neighbour's; next to a pixel without any return it drops
//   out with `edge_dropout_probability`;
//   quantised to 1 mm (adds 1/12 mm^2 of variance).
// The instance, class and true-depth images come from the noise-free hits.
//
// Visibility and shadows: by default (CameraParams::visibility = kRaster, shadow_method = kShadowMap)
// a scene that is also a RasterCaster (raster_caster.hpp; EmbreeScene is) rasterises the view and
// answers the sun's shadows from a shadow map (per triangle where the map knows the whole triangle lit
// or shadowed, else from the map's answers at a lattice of the triangle's points: RasterCaster::resolve()
// with the sun; per point where neither is known); the hits are those of the rays up to float
// rounding and ties at triangle edges, the shadows those of the rays but for edges moved by up to half a
// texel (2 mm; ShadowMapParams::edge_margin) and occluders thinner than a texel. Other scenes, or
// kRays, get one ray per pixel (and per lit pixel).
// Per-pixel draws (colour and depth noise) come from four xoshiro128** engines side by side (the
// l-th pixel of each group of four takes engine l), seeded from one draw of the caller's rng.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "cornfusion/sim/raster_caster.hpp"
#include "cornfusion/sim/ray_caster.hpp"

namespace cornfusion::sim {

/// Pinhole intrinsics in pixels, OpenCV convention: pixel (u, v) has its centre at integer coordinates,
/// so the image spans [-0.5, width - 0.5] and a centred principal point is (width - 1) / 2.
struct PinholeIntrinsics {
  int width = 0;
  int height = 0;
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
};

/// The view of a camera with intrinsics `k` at pose T_world_optical, for RasterCaster::rasterize().
inline PinholeView pinhole_view(const PinholeIntrinsics& k, const Eigen::Isometry3d& T_world_optical) {
  PinholeView v;
  v.width = k.width;
  v.height = k.height;
  v.fx_px = k.fx_px;
  v.fy_px = k.fy_px;
  v.cx_px = k.cx_px;
  v.cy_px = k.cy_px;
  v.R_world_optical = T_world_optical.linear();
  v.origin_world = T_world_optical.translation();
  return v;
}

/// Intrinsics whose image edges span the given full fields of view (fx = width / 2 / tan(hfov / 2),
/// fy likewise from vfov), principal point centred. Note: with independent FOVs fx != fy unless
/// width / height == tan(hfov/2) / tan(vfov/2) (69.4 x 42.5 deg at 640 x 480 gives fx/fy ~ 0.75).
/// @throws std::invalid_argument naming the parameter: width/height < 1, FOV not in (0, 180) deg.
PinholeIntrinsics pinhole_from_fov(int width, int height, double hfov_deg, double vfov_deg);

/// Depth error model of an active stereo camera (D435-like defaults; see the file comment).
struct DepthNoiseParams {
  double rms_k_per_m = 0.01;        ///< sigma_z = k z^2: 0.01 /m -> 4 cm (2 %) at 2 m, 1 cm at 1 m (D435 spec)
  double min_z_m = 0.3;             ///< below: invalid (0)
  double max_z_m = 10.0;            ///< above: invalid (0)
  double near_band_m = 0.1;         ///< sigma grows inside [min_z, min_z + near_band]
  double near_gain = 9.0;           ///< sigma multiplier at min_z is 1 + near_gain
  double dropout_base = 0.001;      ///< holes: p0
  double dropout_per_m2 = 0.004;    ///< holes: p2 (p = p0 + p2 z^2; 4 % at 3 m)
  double grazing_start_deg = 70.0;  ///< incidence angle where the grazing dropout starts
  double edge_jump_abs_m = 0.03;    ///< discontinuity threshold, absolute part
  double edge_jump_rel = 0.03;      ///< discontinuity threshold, part relative to z
  double flying_pixel_probability = 0.5;
  double edge_dropout_probability = 0.5;
  double quantization_m = 0.001;    ///< 16UC1 millimetres; informative (the encoding is fixed to mm)
  /// Share of the error variance that is spatially correlated (stereo matching errors come in patches:
  /// the "waviness" of a D435 on a flat wall), drawn per frame as a smooth field of unit variance
  /// (bilinear interpolation of independent normals on a grid of correlation_px cells, normalised
  /// per pixel). The per-pixel RMS stays sigma(z); the mean over a patch no longer averages out.
  double correlated_fraction = 0.5;
  int correlation_px = 32;          ///< cell size of the correlated field [px]
};

/// Lighting of one frame (can change from frame to frame: exposure, clouds over the sun).
struct Illumination {
  Eigen::Vector3d sun_direction_world{0.3, -0.4, 0.866};  ///< towards the sun; normalised on use
  double sun_irradiance = 1.0;   ///< direct light, relative
  double ambient = 0.35;         ///< sky light, relative (shadows get only this)
  double exposure = 1.0;         ///< multiplies the linear radiance before sRGB encoding
  bool cast_shadows = true;      ///< one shadow ray per lit pixel (doubles the ray count)
  double leaf_translucency = 0.4;  ///< fraction of sun light through a leaf lit from behind
};

/// How RgbdCamera finds what each pixel sees.
enum class CameraVisibility {
  kRays,    ///< one ray per pixel through its centre (RayCaster::cast())
  kRaster,  ///< RasterCaster::rasterize() + resolve() where the scene implements it, else rays
};

/// How RgbdCamera finds whether a lit surface sees the sun.
enum class ShadowMethod {
  kRays,       ///< one shadow ray per lit pixel (RayCaster::occluded())
  kShadowMap,  ///< RasterCaster::occluded_parallel() where the scene implements it, else rays
};

/// Fixed properties of the camera.
struct CameraParams {
  int width = 640;
  int height = 480;
  double hfov_deg = 69.4;  ///< D435 colour imager
  double vfov_deg = 42.5;
  DepthNoiseParams depth;
  double color_noise_std = 2.0;  ///< per channel, in 8-bit digital numbers (approximately Gaussian)
  double soil_texture_contrast = 0.35;  ///< relative albedo variation of the soil texture
  double instance_tint = 0.12;          ///< relative albedo variation between leaf / stalk instances
  double max_ray_range_m = 50.0;        ///< rays are cast this far (colour beyond max_z is still drawn)
  /// kRaster is ~4x faster than kRays over the default field (rasterize + resolve vs Embree rays);
  /// kRays is the reference.
  CameraVisibility visibility = CameraVisibility::kRaster;
  /// kShadowMap answers the shadows ~5x faster than kRays over the default field, agreeing on ~98 % of the lit
  /// pixels, the others at shadow edges (shadow_map.hpp; ~99 % of them answered from what the scene keeps per
  /// triangle, RasterCaster::resolve() with the sun); kRays is the reference.
  ShadowMethod shadow_method = ShadowMethod::kShadowMap;
};

/// @throws std::invalid_argument naming the first bad field (FOVs outside (0, 180) deg, sizes < 1,
///         negative noise, probabilities outside [0, 1], min_z >= max_z, ...).
void validate(const CameraParams& params);

/// RMS depth error of the model at true depth `z_m` (includes the near-limit growth; not the
/// quantisation). Returns 0 outside [min_z, max_z] (where the pixel is invalid anyway).
double depth_noise_sigma_m(const DepthNoiseParams& params, double z_m);

/// Probability that a pixel at true depth `z_m` whose ray meets the surface at `incidence_rad`
/// (0 = head-on) is a hole (before edge effects).
double depth_dropout_probability(const DepthNoiseParams& params, double z_m, double incidence_rad);

/// One rendered frame; every image has the camera's size. All images are continuous (isContinuous()).
struct RgbdFrame {
  cv::Mat rgb8;         ///< CV_8UC3, channel order R, G, B (ROS "rgb8", not OpenCV's BGR)
  cv::Mat depth_mm;     ///< CV_16UC1 millimetres along the optical axis, 0 = invalid
  cv::Mat instance_id;  ///< CV_32SC1, RayHit::instance_id (0 = nothing); ids must be < 2^31
  cv::Mat object_class; ///< CV_8UC1, RayHit::object_class (0 soil / unknown, 1 leaf, 2 stalk)
  cv::Mat true_depth_m; ///< CV_32FC1, noise-free optical-axis depth of the hit, 0 = no hit
};

/// The camera. Construction validates and precomputes the per-pixel rays; render() is const and
/// thread-safe given distinct rngs.
class RgbdCamera {
 public:
  /// @throws std::invalid_argument as validate().
  explicit RgbdCamera(const CameraParams& params);

  const CameraParams& params() const { return params_; }
  const PinholeIntrinsics& intrinsics() const { return intrinsics_; }

  /// Renders one frame from the colour optical frame's pose in the world. Takes exactly one draw
  /// from `rng` (seeding the per-pixel generator), so the same rng state (and scene state, including
  /// which sun direction its shadow map holds) gives bit-identical images and the rng advances by one
  /// per frame. With rays: height / 16 batches of
  /// rays (plus shadow batches), within a batch in 4 x 4 pixel tiles, so that consecutive rays are
  /// coherent; with a RasterCaster scene (see the file comment): one rasterize() and height / 16
  /// resolve() / occluded_parallel() batches.
  /// @throws std::invalid_argument for a bad `light` (zero or non-finite sun direction, negative
  ///         irradiance / ambient / exposure, translucency outside [0, 1]).
  RgbdFrame render(const RayCaster& scene, const Eigen::Isometry3d& T_world_camera_optical,
                   const Illumination& light, std::mt19937_64& rng) const;

 private:
  CameraParams params_;
  PinholeIntrinsics intrinsics_;
  std::vector<Eigen::Vector3f> rays_optical_;  ///< unit, row-major per pixel
  /// Cast order within each band of rows: 4 x 4 pixel tiles (a 16-ray packet is a square patch).
  /// cast_pixel_[k] is the pixel (row-major index) of the k-th ray cast; pixel_cast_ is the inverse.
  std::vector<uint32_t> cast_pixel_;
  std::vector<uint32_t> pixel_cast_;
  std::vector<int16_t> color_noise_dn_;  ///< color_noise_std x the 4096 normal quantiles, rounded to DN (half up), clamped to +-255
};

/// Convenience: RgbdCamera(params).render(...).
RgbdFrame render_rgbd(const RayCaster& scene, const Eigen::Isometry3d& T_world_camera_optical,
                      const CameraParams& params, const Illumination& light, std::mt19937_64& rng);

}  // namespace cornfusion::sim
