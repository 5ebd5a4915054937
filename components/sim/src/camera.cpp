#include "cornfusion/sim/camera.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "sensor_detail.hpp"

namespace cornfusion::sim {

namespace {

constexpr const char* kCam = "CameraParams";
constexpr const char* kDepth = "CameraParams.depth";
constexpr const char* kLight = "Illumination";

// Linear albedos (before the sRGB encoding) of the three surface classes.
constexpr std::array<float, 3> kLeafAlbedo{0.08f, 0.25f, 0.04f};
constexpr std::array<float, 3> kStalkAlbedo{0.30f, 0.38f, 0.10f};
constexpr std::array<float, 3> kSoilAlbedo{0.16f, 0.10f, 0.06f};
constexpr std::array<float, 3> kSkyRadiance{0.55f, 0.70f, 0.95f};

constexpr uint8_t kClassLeaf = 1;
constexpr uint8_t kClassStalk = 2;

// Rays are cast in bands of this many rows (small buffers that stay in cache), each band in 4 x 4
// pixel tiles.
constexpr int kBandRows = 16;
constexpr int kTile = 4;

/// floor() for the texture lattice (|x| well below 2^31): a truncation and a compare, no libm call.
inline int32_t floor_to_int(float x) {
  const auto i = static_cast<int32_t>(x);
  return static_cast<float>(i) > x ? i - 1 : i;
}

// Value noise in [-1, 1] on a lattice of `cell_m`, bilinearly interpolated with a smoothstep: a
// texture fixed to the world, so the same patch of soil looks the same from frame to frame. The
// lattice values come from a 256 x 256 table (period 256 cells; the two octaves' periods differ).
const std::array<int8_t, 256 * 256>& lattice_table() {
  static const std::array<int8_t, 256 * 256> table = [] {
    std::array<int8_t, 256 * 256> t{};
    for (uint32_t i = 0; i < t.size(); ++i) t[i] = static_cast<int8_t>(static_cast<int>(detail::hash_u32(i * 0x9E3779B1u + 7u) % 255u) - 127);
    return t;
  }();
  return table;
}

/// @param inv_cell 1 / cell size in 1/m.
inline float value_noise(const std::array<int8_t, 256 * 256>& t, float x_m, float y_m, float inv_cell, uint32_t salt) {
  const float gx = x_m * inv_cell;
  const float gy = y_m * inv_cell;
  const int32_t fxi = floor_to_int(gx);
  const int32_t fyi = floor_to_int(gy);
  const auto ix = static_cast<uint32_t>(fxi) + salt;
  const auto iy = static_cast<uint32_t>(fyi) + 3u * salt;
  const float tx = gx - static_cast<float>(fxi);
  const float ty = gy - static_cast<float>(fyi);
  const uint32_t a0 = ix & 255u, a1 = (ix + 1u) & 255u;
  const uint32_t b0 = (iy & 255u) << 8, b1 = ((iy + 1u) & 255u) << 8;
  const auto v00 = static_cast<float>(t[b0 | a0]);
  const auto v10 = static_cast<float>(t[b0 | a1]);
  const auto v01 = static_cast<float>(t[b1 | a0]);
  const auto v11 = static_cast<float>(t[b1 | a1]);
  const float sx = tx * tx * (3.0f - 2.0f * tx);
  const float sy = ty * ty * (3.0f - 2.0f * ty);
  constexpr float kScale = 1.0f / 127.0f;
  return kScale * ((v00 * (1.0f - sx) + v10 * sx) * (1.0f - sy) + (v01 * (1.0f - sx) + v11 * sx) * sy);
}

// Linear [0, 1] -> sRGB 8 bit, as a table of 4096 steps.
const std::array<uint8_t, 4096>& srgb_table() {
  static const std::array<uint8_t, 4096> table = [] {
    std::array<uint8_t, 4096> t{};
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double c = static_cast<double>(i) / 4095.0;
      const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
      t[i] = static_cast<uint8_t>(std::lround(std::clamp(s, 0.0, 1.0) * 255.0));
    }
    return t;
  }();
  return table;
}

inline uint8_t srgb_index(const std::array<uint8_t, 4096>& table, float linear) {
  const float c = std::clamp(linear, 0.0f, 1.0f);
  return table[static_cast<std::size_t>(static_cast<int>(c * 4095.0f + 0.5f))];
}

/// 8-bit value + fixed-point noise (1/256 DN), rounded half up and clamped to [0, 255].
inline uint8_t add_noise(uint32_t value, int32_t noise_fp) {
  const int32_t v = ((static_cast<int32_t>(value) << 8) + noise_fp + 128) >> 8;  // arithmetic shift: floor
  return static_cast<uint8_t>(std::min(std::max(v, 0), 255));
}

void validate_light(const Illumination& l) {
  const double n = l.sun_direction_world.norm();
  if (!(std::isfinite(n) && n > 1e-9)) detail::throw_bad_param(kLight, "sun_direction_world", "must be a finite non-zero vector", n);
  detail::require_non_negative(kLight, "sun_irradiance", l.sun_irradiance);
  detail::require_non_negative(kLight, "ambient", l.ambient);
  detail::require_non_negative(kLight, "exposure", l.exposure);
  detail::require_probability(kLight, "leaf_translucency", l.leaf_translucency);
}

}  // namespace

PinholeIntrinsics pinhole_from_fov(int width, int height, double hfov_deg, double vfov_deg) {
  if (width < 1) detail::throw_bad_param(kCam, "width", "must be >= 1", width);
  if (height < 1) detail::throw_bad_param(kCam, "height", "must be >= 1", height);
  detail::require_open_range(kCam, "hfov_deg", hfov_deg, 0.0, 180.0);
  detail::require_open_range(kCam, "vfov_deg", vfov_deg, 0.0, 180.0);
  PinholeIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx_px = 0.5 * width / std::tan(0.5 * detail::deg_to_rad(hfov_deg));
  k.fy_px = 0.5 * height / std::tan(0.5 * detail::deg_to_rad(vfov_deg));
  k.cx_px = 0.5 * (width - 1);
  k.cy_px = 0.5 * (height - 1);
  return k;
}

void validate(const CameraParams& p) {
  (void)pinhole_from_fov(p.width, p.height, p.hfov_deg, p.vfov_deg);
  const DepthNoiseParams& d = p.depth;
  detail::require_non_negative(kDepth, "rms_k_per_m", d.rms_k_per_m);
  detail::require_non_negative(kDepth, "min_z_m", d.min_z_m);
  detail::require_positive(kDepth, "max_z_m", d.max_z_m);
  if (!(d.max_z_m > d.min_z_m)) detail::throw_bad_param(kDepth, "max_z_m", "must be > min_z_m", d.max_z_m);
  if (d.max_z_m > 65.535) detail::throw_bad_param(kDepth, "max_z_m", "must be <= 65.535 (16-bit millimetres)", d.max_z_m);
  detail::require_positive(kDepth, "near_band_m", d.near_band_m);
  detail::require_non_negative(kDepth, "near_gain", d.near_gain);
  detail::require_probability(kDepth, "dropout_base", d.dropout_base);
  detail::require_non_negative(kDepth, "dropout_per_m2", d.dropout_per_m2);
  detail::require_open_range(kDepth, "grazing_start_deg", d.grazing_start_deg, 0.0, 90.0);
  detail::require_non_negative(kDepth, "edge_jump_abs_m", d.edge_jump_abs_m);
  detail::require_non_negative(kDepth, "edge_jump_rel", d.edge_jump_rel);
  detail::require_probability(kDepth, "flying_pixel_probability", d.flying_pixel_probability);
  detail::require_probability(kDepth, "edge_dropout_probability", d.edge_dropout_probability);
  detail::require_probability(kDepth, "correlated_fraction", d.correlated_fraction);
  if (d.correlation_px < 1) throw std::invalid_argument("DepthNoiseParams.correlation_px must be >= 1");
  if (d.quantization_m != 0.001) detail::throw_bad_param(kDepth, "quantization_m", "must be 0.001 (16UC1 millimetres)", d.quantization_m);
  detail::require_non_negative(kCam, "color_noise_std", p.color_noise_std);
  detail::require_non_negative(kCam, "soil_texture_contrast", p.soil_texture_contrast);
  detail::require_non_negative(kCam, "instance_tint", p.instance_tint);
  detail::require_positive(kCam, "max_ray_range_m", p.max_ray_range_m);
}

namespace {
inline double sigma_of(const DepthNoiseParams& d, double z_m) {
  if (!(z_m >= d.min_z_m && z_m <= d.max_z_m)) return 0.0;
  double sigma = d.rms_k_per_m * z_m * z_m;
  const double near_end = d.min_z_m + d.near_band_m;
  if (z_m < near_end) {
    const double x = (near_end - z_m) / d.near_band_m;
    sigma *= 1.0 + d.near_gain * x * x;
  }
  return sigma;
}

inline double dropout_from_cos(const DepthNoiseParams& d, double z_m, double cos_incidence, double cos_start) {
  const double p_range = std::clamp(d.dropout_base + d.dropout_per_m2 * z_m * z_m, 0.0, 1.0);
  const double p_graze = std::clamp(1.0 - cos_incidence / cos_start, 0.0, 1.0);
  return 1.0 - (1.0 - p_range) * (1.0 - p_graze);
}
}  // namespace

double depth_noise_sigma_m(const DepthNoiseParams& d, double z_m) { return sigma_of(d, z_m); }

double depth_dropout_probability(const DepthNoiseParams& d, double z_m, double incidence_rad) {
  return dropout_from_cos(d, z_m, std::fabs(std::cos(incidence_rad)), std::cos(detail::deg_to_rad(d.grazing_start_deg)));
}

RgbdCamera::RgbdCamera(const CameraParams& params) : params_(params) {
  validate(params_);
  intrinsics_ = pinhole_from_fov(params_.width, params_.height, params_.hfov_deg, params_.vfov_deg);
  rays_optical_.resize(static_cast<std::size_t>(params_.width) * static_cast<std::size_t>(params_.height));
  std::size_t i = 0;
  for (int v = 0; v < params_.height; ++v) {
    for (int u = 0; u < params_.width; ++u) {
      const Eigen::Vector3d r((u - intrinsics_.cx_px) / intrinsics_.fx_px, (v - intrinsics_.cy_px) / intrinsics_.fy_px, 1.0);
      rays_optical_[i++] = r.normalized().cast<float>();
    }
  }
  // Cast order: band by band; within a band, 4 x 4 tiles left to right (partial at the edges).
  const auto Wz = static_cast<uint32_t>(params_.width);
  cast_pixel_.reserve(rays_optical_.size());
  for (int v0 = 0; v0 < params_.height; v0 += kBandRows) {
    const int v1 = std::min(params_.height, v0 + kBandRows);
    for (int ty = v0; ty < v1; ty += kTile) {
      for (int tx = 0; tx < params_.width; tx += kTile) {
        for (int v = ty; v < std::min(v1, ty + kTile); ++v) {
          for (int u = tx; u < std::min(params_.width, tx + kTile); ++u)
            cast_pixel_.push_back(static_cast<uint32_t>(v) * Wz + static_cast<uint32_t>(u));
        }
      }
    }
  }
  pixel_cast_.resize(cast_pixel_.size());
  for (std::size_t k = 0; k < cast_pixel_.size(); ++k) pixel_cast_[cast_pixel_[k]] = static_cast<uint32_t>(k);
  const float* normal_table = detail::normal_quantile_table();
  color_noise_fp_.resize(4096);
  for (std::size_t k = 0; k < color_noise_fp_.size(); ++k)
    color_noise_fp_[k] = static_cast<int32_t>(std::lround(256.0 * params_.color_noise_std * static_cast<double>(normal_table[k])));
}

namespace {

/// Per-thread buffers of render(), kept from frame to frame (no allocation or page faults per frame).
struct CameraScratch {
  std::vector<uint32_t> keys;
  std::vector<Eigen::Vector3f> origins, dirs, so, sd, receiver;
  std::vector<RayHit> hits;
  std::vector<uint32_t> shadow_index;
  std::vector<uint8_t> blocked;
  std::vector<float> visibility, cos_incidence;
  std::vector<float> z_measurable;  ///< true depth where measurable (in [min_z, max_z]), else -1
  std::vector<float> depth_field;   ///< the correlated depth error's grid of unit normals
  std::vector<int32_t> field_col;   ///< per column: its cell of the grid
  std::vector<float> field_wx;      ///< per column: its bilinear weight towards the next cell
  std::vector<float> field_norm;    ///< per column: 1 / sqrt of its share of the interpolation's variance
  std::vector<float> field_row;     ///< per grid column: the two grid rows of this image row blended
  std::vector<float> field_px;      ///< per column of this row: the correlated error, unit variance x gain
};

CameraScratch& camera_scratch() {
  thread_local CameraScratch s;
  return s;
}

/// sigma_of() in float, for the per-pixel loop.
struct DepthSigma {
  float k, min_z, max_z, near_end, inv_band, gain;
  explicit DepthSigma(const DepthNoiseParams& d)
      : k(static_cast<float>(d.rms_k_per_m)), min_z(static_cast<float>(d.min_z_m)), max_z(static_cast<float>(d.max_z_m)),
        near_end(static_cast<float>(d.min_z_m + d.near_band_m)), inv_band(static_cast<float>(1.0 / d.near_band_m)),
        gain(static_cast<float>(d.near_gain)) {}
  float operator()(float z) const {
    if (!(z >= min_z && z <= max_z)) return 0.0f;
    float sigma = k * z * z;
    if (z < near_end) {
      const float x = (near_end - z) * inv_band;
      sigma *= 1.0f + gain * x * x;
    }
    return sigma;
  }
};

constexpr float kInv2To24 = 1.0f / 16777216.0f;

}  // namespace

RgbdFrame RgbdCamera::render(const RayCaster& scene, const Eigen::Isometry3d& T_world_camera_optical,
                             const Illumination& light, std::mt19937_64& rng) const {
  validate_light(light);
  const int W = params_.width;
  const int H = params_.height;
  const auto Wz = static_cast<std::size_t>(W);
  const std::size_t n = rays_optical_.size();
  const DepthNoiseParams& dp = params_.depth;
  // Per-pixel draws come from a fast engine seeded by one draw of the caller's rng.
  detail::FastRng fast(rng());

  RgbdFrame f;
  f.rgb8.create(H, W, CV_8UC3);
  f.depth_mm.create(H, W, CV_16UC1);
  f.instance_id.create(H, W, CV_32SC1);
  f.object_class.create(H, W, CV_8UC1);
  f.true_depth_m.create(H, W, CV_32FC1);
  CameraScratch& buf = camera_scratch();
  buf.cos_incidence.resize(n);  // written for every hit; read only where there is one
  buf.z_measurable.resize(n);
  float* z_measurable = buf.z_measurable.data();
  const auto min_z = static_cast<float>(dp.min_z_m);
  const auto max_z = static_cast<float>(dp.max_z_m);

  const Eigen::Matrix3f R = T_world_camera_optical.linear().cast<float>();
  const Eigen::Vector3f origin = T_world_camera_optical.translation().cast<float>();
  const Eigen::Vector3f sun = light.sun_direction_world.normalized().cast<float>();
  const bool shadows = light.cast_shadows && light.sun_irradiance > 0.0;
  const auto exposure = static_cast<float>(light.exposure);
  const auto sun_e = static_cast<float>(light.sun_irradiance);
  const auto ambient = static_cast<float>(light.ambient);
  const auto transl = static_cast<float>(light.leaf_translucency);
  const auto tex = static_cast<float>(params_.soil_texture_contrast);
  const auto tint = static_cast<float>(params_.instance_tint);
  const auto cnoise = static_cast<float>(params_.color_noise_std);
  const float sky = exposure * (ambient + 0.5f * sun_e);
  const std::array<int8_t, 256 * 256>& lattice = lattice_table();
  const std::array<uint8_t, 4096>& srgb = srgb_table();
  const float* normal_table = detail::normal_quantile_table();
  const auto max_range = static_cast<float>(params_.max_ray_range_m);
  std::array<uint8_t, 3> sky_dn{};
  for (std::size_t c = 0; c < 3; ++c) sky_dn[c] = srgb_index(srgb, kSkyRadiance[c] * sky);
  const int32_t* noise_fp = color_noise_fp_.data();

  // ---- the fast path: the whole view rasterised, shadows from the scene's shadow map
  const RasterCaster* raster_scene = params_.visibility == CameraVisibility::kRaster ||
                                             params_.shadow_method == ShadowMethod::kShadowMap
                                         ? dynamic_cast<const RasterCaster*>(&scene)
                                         : nullptr;
  const bool use_map = raster_scene != nullptr && params_.shadow_method == ShadowMethod::kShadowMap;
  bool raster = false;
  if (raster_scene != nullptr && params_.visibility == CameraVisibility::kRaster) {
    const PinholeView view = pinhole_view(intrinsics_, T_world_camera_optical);
    buf.keys.resize(n);
    raster = raster_scene->rasterize(view, max_range, buf.keys.data());
  }

  // ---- pass 1, in bands of rows (small buffers that stay in cache): primary hits, shadows,
  // ground-truth images, colour. With rays the band's buffers (dirs, hits, visibility) are in cast
  // order (4 x 4 tiles), with the raster in pixel order; the images are filled in pixel order (which
  // fixes the order of the per-pixel draws).
  const std::size_t band = static_cast<std::size_t>(kBandRows) * Wz;
  buf.origins.assign(band, origin);
  buf.dirs.resize(band);
  buf.so.resize(band);
  buf.sd.assign(band, sun);
  buf.receiver.resize(band);
  buf.hits.resize(band);
  buf.shadow_index.resize(band);
  buf.blocked.resize(band);
  buf.visibility.resize(band);
  Eigen::Vector3f* dirs = buf.dirs.data();
  RayHit* hits = buf.hits.data();
  float* visibility = buf.visibility.data();
  float* cos_incidence = buf.cos_incidence.data();
  uint32_t last_id = 0;
  float last_id_var = static_cast<float>(detail::hash_u32(0)) * (2.0f / 4294967295.0f) - 1.0f;
  for (int v0 = 0; v0 < H; v0 += kBandRows) {
    const std::size_t i0 = static_cast<std::size_t>(v0) * Wz;
    const std::size_t m = static_cast<std::size_t>(std::min(kBandRows, H - v0)) * Wz;
    const uint32_t* order = cast_pixel_.data() + i0;
    const uint32_t* inverse = pixel_cast_.data() + i0;
    const auto i0u = static_cast<uint32_t>(i0);
    if (raster) {
      for (std::size_t k = 0; k < m; ++k) dirs[k] = R * rays_optical_[i0 + k];
      raster_scene->resolve(buf.origins.data(), dirs, buf.keys.data() + i0, m, max_range, hits);
    } else {
      for (std::size_t k = 0; k < m; ++k) dirs[k] = R * rays_optical_[order[k]];
      scene.cast(buf.origins.data(), dirs, m, max_range, hits);
    }

    std::fill(visibility, visibility + m, 1.0f);
    if (shadows) {
      std::size_t ns = 0;
      for (std::size_t j = 0; j < m; ++j) {
        const RayHit& h = hits[j];
        if (!h.hit) continue;
        const float c = h.normal_world.dot(sun);
        if (!(c > 0.0f || (c < 0.0f && h.object_class == kClassLeaf && transl > 0.0f))) continue;
        const float side = c > 0.0f ? 1.0f : -1.0f;
        const float eps = 2e-3f + 1e-4f * h.distance_m;
        buf.so[ns] = origin + dirs[j] * h.distance_m + h.normal_world * (side * eps) + sun * eps;
        if (use_map) buf.receiver[ns] = h.normal_world * side;
        buf.shadow_index[ns++] = static_cast<uint32_t>(j);
      }
      if (ns > 0 && use_map) {
        raster_scene->occluded_parallel(sun, buf.so.data(), buf.receiver.data(), ns, 1000.0f, buf.blocked.data());
      } else if (ns > 0) {
        scene.occluded(buf.so.data(), buf.sd.data(), ns, 1000.0f, buf.blocked.data());
      }
      for (std::size_t k = 0; k < ns; ++k) visibility[buf.shadow_index[k]] = buf.blocked[k] != 0 ? 0.0f : 1.0f;
    }

    auto* id_row = f.instance_id.ptr<int32_t>(v0);
    auto* cls_row = f.object_class.ptr<uint8_t>(v0);
    auto* z_row = f.true_depth_m.ptr<float>(v0);
    auto* rgb_row = f.rgb8.ptr<uint8_t>(v0);
    for (std::size_t j = 0; j < m; ++j) {
      const std::size_t k = raster ? j : inverse[j] - i0u;
      const RayHit& h = hits[k];
      // The three encoded channels in registers (a byte array here would be stored and reloaded as
      // one word: a store-forwarding stall per pixel).
      uint32_t d0, d1, d2;
      if (!h.hit) {
        z_row[j] = 0.0f;
        z_measurable[i0 + j] = -1.0f;
        id_row[j] = 0;
        cls_row[j] = 0;
        d0 = sky_dn[0];
        d1 = sky_dn[1];
        d2 = sky_dn[2];
      } else {
        const Eigen::Vector3f& dir = dirs[k];
        const float z = h.distance_m * rays_optical_[i0 + j].z();
        z_row[j] = z;
        z_measurable[i0 + j] = z > 0.0f && z >= min_z && z <= max_z ? z : -1.0f;
        id_row[j] = static_cast<int32_t>(h.instance_id);
        cls_row[j] = h.object_class;
        cos_incidence[i0 + j] = std::fabs(h.normal_world.dot(dir));
        const bool plant = h.object_class == kClassLeaf || h.object_class == kClassStalk;
        const std::array<float, 3>& albedo = h.object_class == kClassLeaf    ? kLeafAlbedo
                                             : h.object_class == kClassStalk ? kStalkAlbedo
                                                                             : kSoilAlbedo;
        if (h.instance_id != last_id) {
          last_id = h.instance_id;
          last_id_var = static_cast<float>(detail::hash_u32(h.instance_id)) * (2.0f / 4294967295.0f) - 1.0f;
        }
        float scale = 1.0f + (plant ? tint : 0.5f * tint) * last_id_var;
        if (!plant && tex > 0.0f) {
          const Eigen::Vector3f p = origin + dir * h.distance_m;
          const float t = 0.6f * value_noise(lattice, p.x(), p.y(), 1.0f / 0.015f, 17u) +
                          0.4f * value_noise(lattice, p.x(), p.y(), 1.0f / 0.08f, 91u);
          scale *= 1.0f + tex * t;
        }
        const float cs = h.normal_world.dot(sun);
        float direct = 0.0f;
        if (cs > 0.0f) {
          direct = sun_e * visibility[k] * cs;
        } else if (h.object_class == kClassLeaf) {
          direct = sun_e * visibility[k] * transl * (-cs);
        }
        const float sky_light = ambient * (0.6f + 0.4f * std::max(0.0f, h.normal_world.z()));
        const float e = exposure * scale * (sky_light + direct);
        d0 = srgb_index(srgb, albedo[0] * e);
        d1 = srgb_index(srgb, albedo[1] * e);
        d2 = srgb_index(srgb, albedo[2] * e);
      }
      uint8_t* px = rgb_row + 3 * j;
      if (cnoise > 0.0f) {
        // Three table normals (12 bits each) from one draw, in 1/256 DN.
        const uint64_t r = fast();
        px[0] = add_noise(d0, noise_fp[r >> 52]);
        px[1] = add_noise(d1, noise_fp[(r >> 40) & 4095u]);
        px[2] = add_noise(d2, noise_fp[(r >> 28) & 4095u]);
      } else {
        px[0] = static_cast<uint8_t>(d0);
        px[1] = static_cast<uint8_t>(d1);
        px[2] = static_cast<uint8_t>(d2);
      }
    }
  }

  // ---- pass 2: depth (needs the neighbours' true depths for the edge effects). One draw per
  // measurable pixel: bits 40..63 decide the dropout, 16..39 the edge effect, 0..11 the noise; a
  // flying pixel takes a second draw for its depth.
  const float* z_true = z_measurable;  // the true depth, -1 where not measurable
  const auto inv_cos_start = static_cast<float>(1.0 / std::cos(detail::deg_to_rad(dp.grazing_start_deg)));
  const auto p0 = static_cast<float>(dp.dropout_base);
  const auto p2 = static_cast<float>(dp.dropout_per_m2);
  const auto jump_abs = static_cast<float>(dp.edge_jump_abs_m);
  const auto jump_rel = static_cast<float>(dp.edge_jump_rel);
  const auto p_flying = static_cast<float>(dp.flying_pixel_probability);
  const auto p_edge_dropout = static_cast<float>(dp.edge_dropout_probability);
  const DepthSigma sigma_of_z(dp);
  // The correlated part of the error: unit normals on a grid of cells, interpolated bilinearly and divided by
  // the interpolation's standard deviation, so that every pixel's field value has unit variance.
  const auto white_gain = static_cast<float>(std::sqrt(1.0 - dp.correlated_fraction));
  const auto field_gain = static_cast<float>(std::sqrt(dp.correlated_fraction));
  const int cell = dp.correlation_px;
  const int gw = W / cell + 2, gh = H / cell + 2;
  buf.depth_field.resize(static_cast<std::size_t>(gw) * static_cast<std::size_t>(gh));
  if (field_gain > 0.0f) {
    for (float& g : buf.depth_field) g = normal_table[fast() & 4095u];
  }
  const float* field = buf.depth_field.data();
  // The field's bilinear weights are separable: per column its cell, weight and 1 / sqrt of its share
  // of the interpolation's variance, per row the same; per row the two grid rows are blended once.
  const float inv_cell = 1.0f / static_cast<float>(cell);
  buf.field_col.resize(Wz);
  buf.field_wx.resize(Wz);
  buf.field_row.resize(static_cast<std::size_t>(gw));
  buf.field_px.resize(Wz);
  int32_t* col_cell = buf.field_col.data();
  float* col_w = buf.field_wx.data();
  buf.field_norm.resize(Wz);
  float* col_norm = buf.field_norm.data();
  for (int u = 0; u < W; ++u) {
    const int gx = u / cell;
    const float fx = (static_cast<float>(u - gx * cell) + 0.5f) * inv_cell;
    col_cell[u] = gx;
    col_w[u] = fx;
    col_norm[u] = 1.0f / std::sqrt((1.0f - fx) * (1.0f - fx) + fx * fx);
  }
  float* blend = buf.field_row.data();
  float* field_px = buf.field_px.data();
  auto* out = f.depth_mm.ptr<uint16_t>(0);
  std::fill(out, out + n, uint16_t{0});
  for (int v = 0; v < H; ++v) {
    const std::size_t row = static_cast<std::size_t>(v) * Wz;
    if (field_gain > 0.0f) {
      const int gy = v / cell;
      const float fy = (static_cast<float>(v - gy * cell) + 0.5f) * inv_cell;
      const float* row0 = field + static_cast<std::ptrdiff_t>(gy) * gw;
      const float* row1 = row0 + gw;
      const float gain = field_gain / std::sqrt((1.0f - fy) * (1.0f - fy) + fy * fy);
      for (int g = 0; g < gw; ++g) blend[g] = gain * ((1.0f - fy) * row0[g] + fy * row1[g]);
      for (int u = 0; u < W; ++u) {
        const int gx = col_cell[u];
        const float fx = col_w[u];
        field_px[u] = col_norm[u] * ((1.0f - fx) * blend[gx] + fx * blend[gx + 1]);
      }
    }
    for (int u = 0; u < W; ++u) {
      const std::size_t i = row + static_cast<std::size_t>(u);
      const float z = z_true[i];
      if (z < 0.0f) continue;
      const uint64_t r = fast();
      const float p_range = std::min(p0 + p2 * z * z, 1.0f);
      const float p_graze = std::clamp(1.0f - cos_incidence[i] * inv_cos_start, 0.0f, 1.0f);
      const float p_hole = 1.0f - (1.0f - p_range) * (1.0f - p_graze);
      bool valid = static_cast<float>(r >> 40) * kInv2To24 >= p_hole;
      // Edges: the neighbour with the largest depth jump, and whether any neighbour has no return.
      float jump = 0.0f;
      bool next_to_nothing = false;
      const float threshold = jump_abs + jump_rel * z;
      auto look = [&](std::size_t j) {
        const float zj = z_true[j];
        if (zj < 0.0f) {
          next_to_nothing = true;
          return;
        }
        const float d = zj - z;
        if (std::fabs(d) > threshold && std::fabs(d) > std::fabs(jump)) jump = d;
      };
      if (u > 0) look(i - 1);
      if (u + 1 < W) look(i + 1);
      if (v > 0) look(i - Wz);
      if (v + 1 < H) look(i + Wz);
      float z_meas = z;
      const float u_edge = static_cast<float>((r >> 16) & 0xFFFFFFu) * kInv2To24;
      if (jump != 0.0f) {
        if (u_edge < p_flying) z_meas += static_cast<float>(fast() >> 40) * kInv2To24 * jump;
      } else if (next_to_nothing) {
        if (u_edge < p_edge_dropout) valid = false;
      }
      if (!valid) continue;
      float e = white_gain * normal_table[r & 4095u];
      if (field_gain > 0.0f) e += field_px[u];
      z_meas += sigma_of_z(z_meas) * e;
      const float mm = z_meas * 1000.0f + 0.5f;
      if (mm >= 1.0f && mm < 65536.0f) out[i] = static_cast<uint16_t>(mm);
    }
  }
  return f;
}

RgbdFrame render_rgbd(const RayCaster& scene, const Eigen::Isometry3d& T_world_camera_optical,
                      const CameraParams& params, const Illumination& light, std::mt19937_64& rng) {
  return RgbdCamera(params).render(scene, T_world_camera_optical, light, rng);
}

}  // namespace cornfusion::sim
