#include "cornfusion/sim/camera.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include "sensor_detail.hpp"

#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
#include <emmintrin.h>
#endif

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
// lattice values come from a 256 x 256 table of int8 (period 256 cells; the two octaves' periods
// differ), stored as one 32-bit word per cell (x, y) that holds the cell's four corners' values
// (x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1) in bytes 0 .. 3: one load per point and octave.
using Lattice = std::array<uint32_t, 256 * 256>;
const Lattice& lattice_table() {
  static const Lattice table = [] {
    std::array<int8_t, 256 * 256> t{};
    for (uint32_t i = 0; i < t.size(); ++i) t[i] = static_cast<int8_t>(static_cast<int>(detail::hash_u32(i * 0x9E3779B1u + 7u) % 255u) - 127);
    Lattice quad{};
    for (uint32_t y = 0; y < 256; ++y) {
      for (uint32_t x = 0; x < 256; ++x) {
        const uint32_t x1 = (x + 1u) & 255u, y1 = (y + 1u) & 255u;
        auto byte = [&](uint32_t xx, uint32_t yy) { return static_cast<uint32_t>(static_cast<uint8_t>(t[(yy << 8) | xx])); };
        quad[(y << 8) | x] = byte(x, y) | byte(x1, y) << 8 | byte(x, y1) << 16 | byte(x1, y1) << 24;
      }
    }
    return quad;
  }();
  return table;
}

/// @param inv_cell 1 / cell size in 1/m.
inline float value_noise(const Lattice& t, float x_m, float y_m, float inv_cell, uint32_t salt) {
  const float gx = x_m * inv_cell;
  const float gy = y_m * inv_cell;
  const int32_t fxi = floor_to_int(gx);
  const int32_t fyi = floor_to_int(gy);
  const auto ix = static_cast<uint32_t>(fxi) + salt;
  const auto iy = static_cast<uint32_t>(fyi) + 3u * salt;
  const float tx = gx - static_cast<float>(fxi);
  const float ty = gy - static_cast<float>(fyi);
  const uint32_t q = t[((iy & 255u) << 8) | (ix & 255u)];
  auto corner = [&](int k) { return static_cast<float>(static_cast<int8_t>(static_cast<uint8_t>(q >> (8 * k)))); };
  const float v00 = corner(0), v10 = corner(1), v01 = corner(2), v11 = corner(3);
  const float sx = tx * tx * (3.0f - 2.0f * tx);
  const float sy = ty * ty * (3.0f - 2.0f * ty);
  constexpr float kScale = 1.0f / 127.0f;
  return kScale * ((v00 * (1.0f - sx) + v10 * sx) * (1.0f - sy) + (v01 * (1.0f - sx) + v11 * sx) * sy);
}

constexpr float kFineCell = 1.0f / 0.015f, kCoarseCell = 1.0f / 0.08f;  // the soil texture's octaves [1/m]

#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
/// value_noise() at four points (lanes of x_m, y_m): the same float operations lane by lane.
inline __m128 value_noise4(const Lattice& t, __m128 x_m, __m128 y_m, float inv_cell, uint32_t salt) {
  auto floor4 = [](__m128 x) {  // floor_to_int()
    const __m128i i = _mm_cvttps_epi32(x);
    return _mm_add_epi32(i, _mm_castps_si128(_mm_cmpgt_ps(_mm_cvtepi32_ps(i), x)));
  };
  const __m128 gx = _mm_mul_ps(x_m, _mm_set1_ps(inv_cell));
  const __m128 gy = _mm_mul_ps(y_m, _mm_set1_ps(inv_cell));
  const __m128i fxi = floor4(gx), fyi = floor4(gy);
  const __m128i ix = _mm_add_epi32(fxi, _mm_set1_epi32(static_cast<int>(salt)));
  const __m128i iy = _mm_add_epi32(fyi, _mm_set1_epi32(static_cast<int>(3u * salt)));
  const __m128 tx = _mm_sub_ps(gx, _mm_cvtepi32_ps(fxi)), ty = _mm_sub_ps(gy, _mm_cvtepi32_ps(fyi));
  const __m128i mask = _mm_set1_epi32(255);
  alignas(16) int32_t k[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(k), _mm_or_si128(_mm_slli_epi32(_mm_and_si128(iy, mask), 8), _mm_and_si128(ix, mask)));
  auto at = [&](int l) { return static_cast<int>(t[static_cast<std::size_t>(k[l])]); };
  const __m128i q = _mm_setr_epi32(at(0), at(1), at(2), at(3));
  // Byte j of each lane, sign-extended, as float: shift it to the top, then arithmetically back down.
  const __m128 v00 = _mm_cvtepi32_ps(_mm_srai_epi32(_mm_slli_epi32(q, 24), 24));
  const __m128 v10 = _mm_cvtepi32_ps(_mm_srai_epi32(_mm_slli_epi32(q, 16), 24));
  const __m128 v01 = _mm_cvtepi32_ps(_mm_srai_epi32(_mm_slli_epi32(q, 8), 24));
  const __m128 v11 = _mm_cvtepi32_ps(_mm_srai_epi32(q, 24));
  const __m128 three = _mm_set1_ps(3.0f), two = _mm_set1_ps(2.0f), onef = _mm_set1_ps(1.0f);
  const __m128 sx = _mm_mul_ps(_mm_mul_ps(tx, tx), _mm_sub_ps(three, _mm_mul_ps(two, tx)));
  const __m128 sy = _mm_mul_ps(_mm_mul_ps(ty, ty), _mm_sub_ps(three, _mm_mul_ps(two, ty)));
  const __m128 osx = _mm_sub_ps(onef, sx), osy = _mm_sub_ps(onef, sy);
  const __m128 row0 = _mm_add_ps(_mm_mul_ps(v00, osx), _mm_mul_ps(v10, sx));
  const __m128 row1 = _mm_add_ps(_mm_mul_ps(v01, osx), _mm_mul_ps(v11, sx));
  return _mm_mul_ps(_mm_set1_ps(1.0f / 127.0f), _mm_add_ps(_mm_mul_ps(row0, osy), _mm_mul_ps(row1, sy)));
}
#endif

/// Whether `h` is a hit on the soil (the class of neither a leaf nor a stalk).
inline bool soil_hit(const RayHit& h) { return h.hit && h.object_class != kClassLeaf && h.object_class != kClassStalk; }

/// The soil's albedo factor 1 + contrast * (0.6 n(1.5 cm cells) + 0.4 n(8 cm cells)) (value_noise()) at the hits
/// [0, n) of the rays from `origin` along `dirs` into factor[] (1 where a hit is not soil_hit()), four hits a step
/// with SSE2.
void soil_texture(const Lattice& lattice, const Eigen::Vector3f& origin, const Eigen::Vector3f* dirs, const RayHit* hits,
                  std::size_t n, float contrast, float* factor) {
  std::size_t k = 0;
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  const __m128 one = _mm_set1_ps(1.0f);
  for (; k + 4 <= n; k += 4) {
    const RayHit* h = hits + k;
    const bool s0 = soil_hit(h[0]), s1 = soil_hit(h[1]), s2 = soil_hit(h[2]), s3 = soil_hit(h[3]);
    if (!(s0 || s1 || s2 || s3)) {
      _mm_storeu_ps(factor + k, one);
      continue;
    }
    const Eigen::Vector3f* d = dirs + k;
    const __m128 t = _mm_setr_ps(h[0].distance_m, h[1].distance_m, h[2].distance_m, h[3].distance_m);
    const __m128 x = _mm_add_ps(_mm_set1_ps(origin.x()), _mm_mul_ps(_mm_setr_ps(d[0].x(), d[1].x(), d[2].x(), d[3].x()), t));
    const __m128 y = _mm_add_ps(_mm_set1_ps(origin.y()), _mm_mul_ps(_mm_setr_ps(d[0].y(), d[1].y(), d[2].y(), d[3].y()), t));
    const __m128 fine = value_noise4(lattice, x, y, kFineCell, 17u), coarse = value_noise4(lattice, x, y, kCoarseCell, 91u);
    const __m128 texture = _mm_add_ps(_mm_mul_ps(_mm_set1_ps(0.6f), fine), _mm_mul_ps(_mm_set1_ps(0.4f), coarse));
    const __m128 soil = _mm_castsi128_ps(_mm_setr_epi32(-static_cast<int>(s0), -static_cast<int>(s1), -static_cast<int>(s2),
                                                        -static_cast<int>(s3)));
    const __m128 f = _mm_add_ps(one, _mm_mul_ps(_mm_set1_ps(contrast), texture));
    _mm_storeu_ps(factor + k, _mm_or_ps(_mm_and_ps(soil, f), _mm_andnot_ps(soil, one)));
  }
#endif
  for (; k < n; ++k) {
    if (!soil_hit(hits[k])) {
      factor[k] = 1.0f;
      continue;
    }
    const Eigen::Vector3f p = origin + dirs[k] * hits[k].distance_m;
    const float texture =
        0.6f * value_noise(lattice, p.x(), p.y(), kFineCell, 17u) + 0.4f * value_noise(lattice, p.x(), p.y(), kCoarseCell, 91u);
    factor[k] = 1.0f + contrast * texture;
  }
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

/// 8-bit value + noise in whole DN (RgbdCamera::color_noise_dn_), clamped to [0, 255].
inline uint8_t add_noise(uint32_t value, int32_t noise_dn) {
  const int32_t v = static_cast<int32_t>(value) + noise_dn;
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
  // The noise in 1/256 DN, added to a value and rounded half up: value + floor((noise + 128) / 256).
  color_noise_dn_.resize(4096);
  for (std::size_t k = 0; k < color_noise_dn_.size(); ++k) {
    const auto fp = static_cast<int32_t>(std::lround(256.0 * params_.color_noise_std * static_cast<double>(normal_table[k])));
    // Arithmetic shift: floor. Clamped to +-255, which changes no clamped sum value + noise of an 8-bit value
    // and lets add_color_noise() add in 16-bit lanes.
    color_noise_dn_[k] = static_cast<int16_t>(std::clamp((fp + 128) >> 8, -255, 255));
  }
}

namespace {

/// Four xoshiro128** engines (Blackman & Vigna) side by side, one per lane of an SSE2 register: the
/// per-pixel draws of the colour and depth passes, four pixels a step (the l-th pixel of a group of four
/// takes lane l). Seeded from one 64-bit draw through splitmix64, so the caller's rng still fixes
/// everything. next() and (SSE2) Vec::next() do the same 32-bit operations, so both give the same numbers.
class LaneRng {
 public:
  explicit LaneRng(uint64_t seed) {
    for (std::size_t lane = 0; lane < 4; ++lane) {
      for (std::size_t w = 0; w < 4; w += 2) {
        const uint64_t z = detail::splitmix64(seed + 4u * lane + w);
        s_[w][lane] = static_cast<uint32_t>(z);
        s_[w + 1][lane] = static_cast<uint32_t>(z >> 32);
      }
      if ((s_[0][lane] | s_[1][lane] | s_[2][lane] | s_[3][lane]) == 0u) s_[0][lane] = 1u;  // never all zero
    }
  }

  /// One step of every lane: out[l] is lane l's next 32-bit draw.
  void next(uint32_t out[4]) {
    for (std::size_t l = 0; l < 4; ++l) {
      uint32_t& s0 = s_[0][l];
      uint32_t& s1 = s_[1][l];
      uint32_t& s2 = s_[2][l];
      uint32_t& s3 = s_[3][l];
      out[l] = rotl(s1 * 5u, 7) * 9u;
      const uint32_t t = s1 << 9;
      s2 ^= s0;
      s3 ^= s1;
      s1 ^= s2;
      s0 ^= s3;
      s2 ^= t;
      s3 = rotl(s3, 11);
    }
  }

#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  /// The state in registers, for a loop of steps (load(), then store() before next() is used again).
  struct Vec {
    __m128i s0, s1, s2, s3;
    __m128i next() {
      const __m128i x = _mm_add_epi32(s1, _mm_slli_epi32(s1, 2));                   // s1 * 5
      const __m128i r = _mm_or_si128(_mm_slli_epi32(x, 7), _mm_srli_epi32(x, 25));  // rotl 7
      const __m128i result = _mm_add_epi32(r, _mm_slli_epi32(r, 3));                // * 9
      const __m128i t = _mm_slli_epi32(s1, 9);
      s2 = _mm_xor_si128(s2, s0);
      s3 = _mm_xor_si128(s3, s1);
      s1 = _mm_xor_si128(s1, s2);
      s0 = _mm_xor_si128(s0, s3);
      s2 = _mm_xor_si128(s2, t);
      s3 = _mm_or_si128(_mm_slli_epi32(s3, 11), _mm_srli_epi32(s3, 21));
      return result;
    }
  };
  Vec load() const {
    auto word = [&](std::size_t w) { return _mm_load_si128(reinterpret_cast<const __m128i*>(s_[w])); };
    return Vec{word(0), word(1), word(2), word(3)};
  }
  void store(const Vec& v) {
    _mm_store_si128(reinterpret_cast<__m128i*>(s_[0]), v.s0);
    _mm_store_si128(reinterpret_cast<__m128i*>(s_[1]), v.s1);
    _mm_store_si128(reinterpret_cast<__m128i*>(s_[2]), v.s2);
    _mm_store_si128(reinterpret_cast<__m128i*>(s_[3]), v.s3);
  }
#endif

 private:
  static uint32_t rotl(uint32_t x, int k) { return (x << k) | (x >> (32 - k)); }
  alignas(16) uint32_t s_[4][4]{};  ///< s_[word][lane]
};

/// Per-thread buffers of render(), kept from frame to frame (no allocation or page faults per frame).
struct CameraScratch {
  std::vector<uint32_t> keys;
  std::vector<Eigen::Vector3f> origins, dirs, so, sd, receiver;
  std::vector<RayHit> hits;
  std::vector<uint32_t> shadow_index;
  std::vector<uint8_t> blocked;
  std::vector<uint8_t> sun_known;  ///< RasterCaster::resolve()'s sun answers of a band
  std::vector<float> visibility, cos_incidence;
  std::vector<float> soil_factor;   ///< per band pixel: soil_texture()'s albedo factor (1 off the soil)
  std::vector<float> z_padded;      ///< true depth where measurable (in [min_z, max_z]), else -1; a border of NaN
  std::vector<float> depth_field;   ///< the correlated depth error's grid of unit normals
  std::vector<int32_t> field_col;   ///< per column: its cell of the grid
  std::vector<float> field_a, field_b;  ///< per column: the weights of its cell's two grid columns (normalised)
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

/// The draws of one pixel: 24-bit uniforms for the hole, the edge effect and where a flying pixel lands,
/// 12 bits for the normal quantile. From the pixel's lane of two steps of the LaneRng (w1, w2: hole = w1's
/// top 24 bits, edge = w2's top 24 bits, noise = w1's low 8 and w2's low 4 bits) and of a third step (w3's
/// top 24 bits) taken only where a pixel of the group of four flies.
struct DepthDraws {
  uint32_t hole, edge, noise, fly;
};

/// The depth measurement of one image row, four pixels a step: per pixel the edge effects' inputs from the
/// four neighbours' true depths (the largest depth jump, whether one has no return), the draws of its lane
/// of the frame's LaneRng (DepthDraws; a group of four with no measurable pixel takes none), and the
/// measurement from the true depth, the draws and the correlated error. The vector and the scalar code do
/// the same float operations and take the same draws, so they give the same depths.
class DepthRow {
 public:
  explicit DepthRow(const DepthNoiseParams& d)
      : sigma_(d),
        p0_(static_cast<float>(d.dropout_base)),
        p2_(static_cast<float>(d.dropout_per_m2)),
        inv_cos_start_(static_cast<float>(1.0 / std::cos(detail::deg_to_rad(d.grazing_start_deg)))),
        jump_abs_(static_cast<float>(d.edge_jump_abs_m)),
        jump_rel_(static_cast<float>(d.edge_jump_rel)),
        p_flying_(static_cast<float>(d.flying_pixel_probability)),
        p_edge_dropout_(static_cast<float>(d.edge_dropout_probability)),
        white_gain_(static_cast<float>(std::sqrt(1.0 - d.correlated_fraction))),
        normal_(detail::normal_quantile_table()) {}

  /// The depths in mm (0: none) of the `width` pixels z[0 .. width): true depths, -1 where not
  /// measurable; their neighbours at z[-1], z[+1], z[-stride], z[+stride] (NaN: no pixel there).
  /// `field`: each pixel's correlated error (unit variance x gain, 0 without one).
  void run(const float* z, std::size_t stride, const float* cos_incidence, const float* field, int width, LaneRng& rng,
           uint16_t* out) const {
    const auto w = static_cast<std::size_t>(width);
    std::size_t u = 0;
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
    LaneRng::Vec lanes = rng.load();
    for (; u + 4 <= w; u += 4) measure4(z + u, stride, cos_incidence + u, field + u, lanes, out + u);
    rng.store(lanes);
#endif
    for (; u < w; u += 4) measure_group(z + u, stride, cos_incidence + u, field + u, std::min<std::size_t>(4, w - u), rng, out + u);
  }

 private:
  void edges1(const float* z, std::size_t stride, float& jump_out, bool& nothing_out) const {
    const float zc = *z;
    float jump = 0.0f;
    bool next_to_nothing = false;
    const float threshold = jump_abs_ + jump_rel_ * zc;
    for (const float zj : {z[-1], z[1], z[-static_cast<std::ptrdiff_t>(stride)], z[stride]}) {
      const bool nothing = zj < 0.0f;
      next_to_nothing = next_to_nothing || nothing;
      const float d = zj - zc;
      if (!nothing && std::fabs(d) > threshold && std::fabs(d) > std::fabs(jump)) jump = d;
    }
    jump_out = jump;
    nothing_out = next_to_nothing;
  }

  /// The scalar code: the group of the n <= 4 pixels z[0 .. n) (lanes n .. 3 count as not measurable).
  void measure_group(const float* z, std::size_t stride, const float* cos_incidence, const float* field, std::size_t n,
                     LaneRng& rng, uint16_t* out) const {
    float jump[4] = {};
    bool nothing[4] = {};
    bool any = false;
    for (std::size_t l = 0; l < n; ++l) {
      edges1(z + l, stride, jump[l], nothing[l]);
      any = any || z[l] >= 0.0f;
    }
    if (!any) {
      std::fill(out, out + n, uint16_t{0});
      return;
    }
    uint32_t w1[4], w2[4], w3[4] = {};
    rng.next(w1);
    rng.next(w2);
    bool flies = false;
    for (std::size_t l = 0; l < n; ++l) {
      const float u_edge = static_cast<float>(w2[l] >> 8) * kInv2To24;
      flies = flies || (z[l] >= 0.0f && jump[l] != 0.0f && u_edge < p_flying_);
    }
    if (flies) rng.next(w3);
    for (std::size_t l = 0; l < n; ++l) {
      const DepthDraws d{w1[l] >> 8, w2[l] >> 8, (w1[l] & 255u) | ((w2[l] & 15u) << 8), w3[l] >> 8};
      out[l] = measure1(z[l], cos_incidence[l], field[l], jump[l], nothing[l], d);
    }
  }

  uint16_t measure1(float z, float cos_incidence, float field, float jump, bool nothing, const DepthDraws& d) const {
    if (!(z >= 0.0f)) return 0;
    const float p_range = std::min(p0_ + p2_ * z * z, 1.0f);
    const float p_graze = std::min(std::max(1.0f - cos_incidence * inv_cos_start_, 0.0f), 1.0f);
    const float p_hole = 1.0f - (1.0f - p_range) * (1.0f - p_graze);
    bool valid = static_cast<float>(d.hole) * kInv2To24 >= p_hole;
    float z_meas = z;
    const float u_edge = static_cast<float>(d.edge) * kInv2To24;
    if (jump != 0.0f) {
      if (u_edge < p_flying_) z_meas += static_cast<float>(d.fly) * kInv2To24 * jump;
    } else if (nothing && u_edge < p_edge_dropout_) {
      valid = false;
    }
    if (!valid) return 0;
    const float e = white_gain_ * normal_[d.noise] + field;
    z_meas += sigma_(z_meas) * e;
    const float mm = z_meas * 1000.0f + 0.5f;
    return mm >= 1.0f && mm < 65536.0f ? static_cast<uint16_t>(mm) : uint16_t{0};
  }

#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  /// The constants of measure4() and sigma4() in all four lanes, set once per frame (broadcast in the loop,
  /// GCC reloads and shuffles each of them every step; from here they are memory operands).
  struct Wide {
    __m128 p0, p2, inv_cos_start, jump_abs, jump_rel, p_flying, p_edge_dropout, white_gain;
    __m128 k, min_z, max_z, near_end, inv_band, gain;
    __m128 one, inv24, thousand, half, max_mm, abs_mask;
  };
  static Wide make_wide(const DepthRow& d) {
    const DepthSigma& s = d.sigma_;
    return Wide{_mm_set1_ps(d.p0_), _mm_set1_ps(d.p2_), _mm_set1_ps(d.inv_cos_start_), _mm_set1_ps(d.jump_abs_),
                _mm_set1_ps(d.jump_rel_), _mm_set1_ps(d.p_flying_), _mm_set1_ps(d.p_edge_dropout_), _mm_set1_ps(d.white_gain_),
                _mm_set1_ps(s.k), _mm_set1_ps(s.min_z), _mm_set1_ps(s.max_z), _mm_set1_ps(s.near_end), _mm_set1_ps(s.inv_band),
                _mm_set1_ps(s.gain), _mm_set1_ps(1.0f), _mm_set1_ps(kInv2To24), _mm_set1_ps(1000.0f), _mm_set1_ps(0.5f),
                _mm_set1_ps(65536.0f), _mm_castsi128_ps(_mm_set1_epi32(0x7FFFFFFF))};
  }

  /// measure_group() of the four pixels z[0 .. 4), into out[0 .. 4).
  void measure4(const float* z_ptr, std::size_t stride, const float* cos_incidence, const float* field, LaneRng::Vec& lanes,
                uint16_t* out) const {
    const __m128 z = _mm_loadu_ps(z_ptr);
    const Wide& w = wide_;
    const __m128 zero = _mm_setzero_ps(), one = w.one, inv24 = w.inv24;
    const __m128 measurable = _mm_cmpge_ps(z, zero);
    if (_mm_movemask_ps(measurable) == 0) {
      _mm_storel_epi64(reinterpret_cast<__m128i*>(out), _mm_setzero_si128());
      return;
    }
    // The edges: edges1() lane by lane.
    const __m128 abs_mask = w.abs_mask;
    __m128 jump = zero, next_to_nothing = zero;
    const __m128 threshold = _mm_add_ps(w.jump_abs, _mm_mul_ps(w.jump_rel, z));
    const auto s = static_cast<std::ptrdiff_t>(stride);
    for (const float* q : {z_ptr - 1, z_ptr + 1, z_ptr - s, z_ptr + s}) {
      const __m128 zj = _mm_loadu_ps(q);
      const __m128 nothing = _mm_cmplt_ps(zj, zero);
      next_to_nothing = _mm_or_ps(next_to_nothing, nothing);
      const __m128 d = _mm_sub_ps(zj, z);
      const __m128 ad = _mm_and_ps(d, abs_mask);
      const __m128 take =
          _mm_andnot_ps(nothing, _mm_and_ps(_mm_cmpgt_ps(ad, threshold), _mm_cmpgt_ps(ad, _mm_and_ps(jump, abs_mask))));
      jump = _mm_or_ps(_mm_and_ps(take, d), _mm_andnot_ps(take, jump));
    }
    // The draws (DepthDraws).
    const __m128i w1 = lanes.next(), w2 = lanes.next();
    const __m128 p_range = _mm_min_ps(_mm_add_ps(w.p0, _mm_mul_ps(_mm_mul_ps(w.p2, z), z)), one);
    const __m128 graze = _mm_sub_ps(one, _mm_mul_ps(_mm_loadu_ps(cos_incidence), w.inv_cos_start));
    const __m128 p_graze = _mm_min_ps(_mm_max_ps(graze, zero), one);
    const __m128 p_hole = _mm_sub_ps(one, _mm_mul_ps(_mm_sub_ps(one, p_range), _mm_sub_ps(one, p_graze)));
    __m128 valid = _mm_cmpge_ps(_mm_mul_ps(_mm_cvtepi32_ps(_mm_srli_epi32(w1, 8)), inv24), p_hole);
    const __m128 u_edge = _mm_mul_ps(_mm_cvtepi32_ps(_mm_srli_epi32(w2, 8)), inv24);
    const __m128 edge = _mm_cmpneq_ps(jump, zero);
    const __m128 flying = _mm_and_ps(edge, _mm_cmplt_ps(u_edge, w.p_flying));
    const __m128 edge_hole =
        _mm_andnot_ps(edge, _mm_and_ps(next_to_nothing, _mm_cmplt_ps(u_edge, w.p_edge_dropout)));
    valid = _mm_and_ps(_mm_andnot_ps(edge_hole, valid), measurable);
    __m128 z_meas = z;
    if (_mm_movemask_ps(_mm_and_ps(flying, measurable)) != 0) {  // the third step, as in measure_group()
      const __m128 t = _mm_mul_ps(_mm_mul_ps(_mm_cvtepi32_ps(_mm_srli_epi32(lanes.next(), 8)), inv24), jump);
      z_meas = _mm_add_ps(z_meas, _mm_and_ps(flying, t));
    }
    const __m128i noise = _mm_or_si128(_mm_and_si128(w1, _mm_set1_epi32(255)), _mm_slli_epi32(_mm_and_si128(w2, _mm_set1_epi32(15)), 8));
    alignas(16) uint32_t k[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(k), noise);
    const __m128 normal = _mm_setr_ps(normal_[k[0]], normal_[k[1]], normal_[k[2]], normal_[k[3]]);
    const __m128 e = _mm_add_ps(_mm_mul_ps(w.white_gain, normal), _mm_loadu_ps(field));
    z_meas = _mm_add_ps(z_meas, _mm_mul_ps(sigma4(z_meas), e));
    const __m128 mm = _mm_add_ps(_mm_mul_ps(z_meas, w.thousand), w.half);
    const __m128 keep = _mm_and_ps(valid, _mm_and_ps(_mm_cmpge_ps(mm, one), _mm_cmplt_ps(mm, w.max_mm)));
    // 0 .. 65535 in 32-bit lanes to 16 bits (SSE2 packs signed: shift to -32768 .. 32767 and back).
    const __m128i mm_i = _mm_and_si128(_mm_castps_si128(keep), _mm_cvttps_epi32(mm));
    const __m128i bias = _mm_set1_epi32(32768);
    const __m128i packed = _mm_packs_epi32(_mm_sub_epi32(mm_i, bias), _mm_sub_epi32(mm_i, bias));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(out), _mm_add_epi16(packed, _mm_set1_epi16(-32768)));
  }

  /// DepthSigma of each lane, the same operations.
  __m128 sigma4(__m128 z) const {
    const Wide& w = wide_;
    const __m128 in = _mm_and_ps(_mm_cmpge_ps(z, w.min_z), _mm_cmple_ps(z, w.max_z));
    const __m128 base = _mm_mul_ps(_mm_mul_ps(w.k, z), z);
    const __m128 near = _mm_cmplt_ps(z, w.near_end);
    const __m128 x = _mm_mul_ps(_mm_sub_ps(w.near_end, z), w.inv_band);
    const __m128 grown = _mm_mul_ps(base, _mm_add_ps(w.one, _mm_mul_ps(_mm_mul_ps(w.gain, x), x)));
    return _mm_and_ps(in, _mm_or_ps(_mm_and_ps(near, grown), _mm_andnot_ps(near, base)));
  }
#endif

  DepthSigma sigma_;
  float p0_, p2_, inv_cos_start_, jump_abs_, jump_rel_, p_flying_, p_edge_dropout_, white_gain_;
  const float* normal_;
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  Wide wide_ = make_wide(*this);  // after the scalars it is made of (members are initialised in this order)
#endif
};

/// out[k] = R * in[k] for k in [0, m), in Eigen's order of operations R(i, 0) x + (R(i, 1) y + R(i, 2) z).
void rotate(const Eigen::Matrix3f& R, const Eigen::Vector3f* in, std::size_t m, Eigen::Vector3f* out) {
  std::size_t k = 0;
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  const __m128 c0 = _mm_setr_ps(R(0, 0), R(1, 0), R(2, 0), 0.0f);
  const __m128 c1 = _mm_setr_ps(R(0, 1), R(1, 1), R(2, 1), 0.0f);
  const __m128 c2 = _mm_setr_ps(R(0, 2), R(1, 2), R(2, 2), 0.0f);
  // Four floats in and out per vector: the fourth is the next vector's x, read and not used, written and
  // then overwritten by the next step, hence the last vector in the scalar loop.
  for (; k + 1 < m; ++k) {
    const __m128 v = _mm_loadu_ps(in[k].data());
    const __m128 x = _mm_shuffle_ps(v, v, 0x00), y = _mm_shuffle_ps(v, v, 0x55), z = _mm_shuffle_ps(v, v, 0xAA);
    _mm_storeu_ps(out[k].data(), _mm_add_ps(_mm_mul_ps(c0, x), _mm_add_ps(_mm_mul_ps(c1, y), _mm_mul_ps(c2, z))));
  }
#endif
  for (; k < m; ++k) out[k] = R * in[k];
}

/// out[u] = z[u] where it is measurable (z > 0, min_z <= z <= max_z; 0: no hit), else -1, for u in [0, n).
void measurable_row(const float* z, int n, float min_z, float max_z, float* out) {
  int u = 0;
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  const __m128 zero = _mm_setzero_ps(), lo = _mm_set1_ps(min_z), hi = _mm_set1_ps(max_z), none = _mm_set1_ps(-1.0f);
  for (; u + 4 <= n; u += 4) {
    const __m128 z4 = _mm_loadu_ps(z + u);
    const __m128 ok = _mm_and_ps(_mm_cmpgt_ps(z4, zero), _mm_and_ps(_mm_cmpge_ps(z4, lo), _mm_cmple_ps(z4, hi)));
    _mm_storeu_ps(out + u, _mm_or_ps(_mm_and_ps(ok, z4), _mm_andnot_ps(ok, none)));
  }
#endif
  for (; u < n; ++u) out[u] = z[u] > 0.0f && z[u] >= min_z && z[u] <= max_z ? z[u] : -1.0f;
}

/// out[u] = a[u] * left + b[u] * right for u in [0, n): one cell's pixels of a row of the correlated depth field.
void blend_cell(const float* a, const float* b, float left, float right, int n, float* out) {
  int u = 0;
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  const __m128 l4 = _mm_set1_ps(left), r4 = _mm_set1_ps(right);
  for (; u + 4 <= n; u += 4) {
    _mm_storeu_ps(out + u, _mm_add_ps(_mm_mul_ps(_mm_loadu_ps(a + u), l4), _mm_mul_ps(_mm_loadu_ps(b + u), r4)));
  }
#endif
  for (; u < n; ++u) out[u] = a[u] * left + b[u] * right;
}

/// Adds the colour noise to the n pixels rgb[0 .. 3n) (8-bit R, G, B; clamped to [0, 255]), in groups of four
/// pixels, one lane of `rng` each: two steps w1, w2 per group give the pixel's three 12-bit indices into
/// `noise_dn` (RgbdCamera::color_noise_dn_: R from w1's top 12 bits, G from w2's, B from w1's low 12 bits).
void add_color_noise(uint8_t* rgb, std::size_t n, const int16_t* noise_dn, LaneRng& rng) {
  std::size_t p = 0;
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  LaneRng::Vec lanes = rng.load();
  const __m128i mask12 = _mm_set1_epi32(4095), zero = _mm_setzero_si128();
  for (; p + 4 <= n; p += 4) {
    const __m128i w1 = lanes.next(), w2 = lanes.next();
    alignas(16) uint32_t r[4], g[4], b[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(r), _mm_srli_epi32(w1, 20));
    _mm_store_si128(reinterpret_cast<__m128i*>(g), _mm_srli_epi32(w2, 20));
    _mm_store_si128(reinterpret_cast<__m128i*>(b), _mm_and_si128(w1, mask12));
    // The twelve noise values in the order of the twelve bytes (R G B of pixel 0, then 1, 2, 3).
    const __m128i lo = _mm_setr_epi16(noise_dn[r[0]], noise_dn[g[0]], noise_dn[b[0]], noise_dn[r[1]], noise_dn[g[1]],
                                      noise_dn[b[1]], noise_dn[r[2]], noise_dn[g[2]]);
    const __m128i hi = _mm_setr_epi16(noise_dn[b[2]], noise_dn[r[3]], noise_dn[g[3]], noise_dn[b[3]], 0, 0, 0, 0);
    alignas(16) uint8_t px[16] = {};
    uint8_t* q = rgb + 3 * p;
    std::memcpy(px, q, 12);
    const __m128i v = _mm_load_si128(reinterpret_cast<const __m128i*>(px));
    // In 16-bit lanes: value + noise (|noise| <= 255: no overflow), then packed back with unsigned
    // saturation, which is the clamp to [0, 255].
    const __m128i sum_lo = _mm_add_epi16(_mm_unpacklo_epi8(v, zero), lo);
    const __m128i sum_hi = _mm_add_epi16(_mm_unpackhi_epi8(v, zero), hi);
    _mm_store_si128(reinterpret_cast<__m128i*>(px), _mm_packus_epi16(sum_lo, sum_hi));
    std::memcpy(q, px, 12);
  }
  rng.store(lanes);
#endif
  for (; p < n; p += 4) {
    uint32_t w1[4], w2[4];
    rng.next(w1);
    rng.next(w2);
    for (std::size_t l = 0; l < std::min<std::size_t>(4, n - p); ++l) {
      uint8_t* q = rgb + 3 * (p + l);
      q[0] = add_noise(q[0], noise_dn[w1[l] >> 20]);
      q[1] = add_noise(q[1], noise_dn[w2[l] >> 20]);
      q[2] = add_noise(q[2], noise_dn[w1[l] & 4095u]);
    }
  }
}

}  // namespace

RgbdFrame RgbdCamera::render(const RayCaster& scene, const Eigen::Isometry3d& T_world_camera_optical,
                             const Illumination& light, std::mt19937_64& rng) const {
  validate_light(light);
  const int W = params_.width;
  const int H = params_.height;
  const auto Wz = static_cast<std::size_t>(W);
  const std::size_t n = rays_optical_.size();
  const DepthNoiseParams& dp = params_.depth;
  // Per-pixel draws come from fast engines seeded by one draw of the caller's rng: the colour and depth
  // passes' from four engines side by side (LaneRng), the correlated depth field's grid from `fast`.
  detail::FastRng fast(rng());
  LaneRng lanes(fast());

  RgbdFrame f;
  f.rgb8.create(H, W, CV_8UC3);
  f.depth_mm.create(H, W, CV_16UC1);
  f.instance_id.create(H, W, CV_32SC1);
  f.object_class.create(H, W, CV_8UC1);
  f.true_depth_m.create(H, W, CV_32FC1);
  CameraScratch& buf = camera_scratch();
  buf.cos_incidence.resize(n);  // written for every hit; read only where there is one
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
  const Lattice& lattice = lattice_table();
  const std::array<uint8_t, 4096>& srgb = srgb_table();
  const float* normal_table = detail::normal_quantile_table();
  const auto max_range = static_cast<float>(params_.max_ray_range_m);
  std::array<uint8_t, 3> sky_dn{};
  for (std::size_t c = 0; c < 3; ++c) sky_dn[c] = srgb_index(srgb, kSkyRadiance[c] * sky);
  const int16_t* noise_dn = color_noise_dn_.data();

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
  // order (4 x 4 tiles), with the raster in pixel order; the images are filled in pixel order. Then
  // the colour noise over the whole image (add_color_noise(), the first draws of `lanes`).
  const std::size_t band = static_cast<std::size_t>(kBandRows) * Wz;
  buf.origins.assign(band, origin);
  buf.dirs.resize(band);
  buf.so.resize(band);
  buf.sd.assign(band, sun);
  buf.receiver.resize(band);
  buf.hits.resize(band);
  buf.shadow_index.resize(band);
  buf.blocked.resize(band);
  buf.sun_known.resize(band);
  buf.visibility.resize(band);
  buf.soil_factor.resize(band);
  Eigen::Vector3f* dirs = buf.dirs.data();
  RayHit* hits = buf.hits.data();
  float* visibility = buf.visibility.data();
  float* soil_factor = buf.soil_factor.data();
  float* cos_incidence = buf.cos_incidence.data();
  // Per class index (0 soil or unknown, 1 leaf, 2 stalk): albedo (a fourth lane of 0), tint, back-lit share.
  alignas(16) const std::array<float, 4> albedo_of[3] = {{kSoilAlbedo[0], kSoilAlbedo[1], kSoilAlbedo[2], 0.0f},
                                                         {kLeafAlbedo[0], kLeafAlbedo[1], kLeafAlbedo[2], 0.0f},
                                                         {kStalkAlbedo[0], kStalkAlbedo[1], kStalkAlbedo[2], 0.0f}};
  const float tint_of[3] = {0.5f * tint, tint, tint};
  const float back_of[3] = {0.0f, transl, 0.0f};
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  // srgb_index()'s constants in all lanes, kept in memory (as literals in the loop, GCC re-broadcasts them
  // from scalars every pixel).
  struct SrgbLanes {
    __m128 one, steps, half;
  };
  static const SrgbLanes srgb4{_mm_set1_ps(1.0f), _mm_set1_ps(4095.0f), _mm_set1_ps(0.5f)};
#endif
  uint32_t last_id = 0;
  float last_id_var = static_cast<float>(detail::hash_u32(0)) * (2.0f / 4294967295.0f) - 1.0f;
  for (int v0 = 0; v0 < H; v0 += kBandRows) {
    const std::size_t i0 = static_cast<std::size_t>(v0) * Wz;
    const std::size_t m = static_cast<std::size_t>(std::min(kBandRows, H - v0)) * Wz;
    const uint32_t* order = cast_pixel_.data() + i0;
    const uint32_t* inverse = pixel_cast_.data() + i0;
    const auto i0u = static_cast<uint32_t>(i0);
    if (raster) {
      rotate(R, rays_optical_.data() + i0, m, dirs);
      // With the map, also the shadows the scene knows from what it keeps per triangle.
      raster_scene->resolve(buf.origins.data(), dirs, buf.keys.data() + i0, m, max_range, hits,
                            use_map && shadows ? &sun : nullptr, buf.sun_known.data());
    } else {
      for (std::size_t k = 0; k < m; ++k) dirs[k] = R * rays_optical_[order[k]];
      scene.cast(buf.origins.data(), dirs, m, max_range, hits);
    }

    std::fill(visibility, visibility + m, 1.0f);
    if (shadows) {
      // With the raster and the map, resolve() answered most pixels from what the scene keeps per
      // triangle (wholly lit or in shadow, or the map's answers at a lattice of the triangle's points);
      // only the others get a shadow ray.
      const uint8_t* sun_known = raster && use_map ? buf.sun_known.data() : nullptr;
      std::size_t ns = 0;
      for (std::size_t j = 0; j < m; ++j) {
        const RayHit& h = hits[j];
        if (!h.hit) continue;
        const float c = h.normal_world.dot(sun);
        if (!(c > 0.0f || (c < 0.0f && h.object_class == kClassLeaf && transl > 0.0f))) continue;
        if (sun_known != nullptr && sun_known[j] != RasterCaster::kSunAsk) {
          visibility[j] = sun_known[j] == RasterCaster::kSunShadowed ? 0.0f : 1.0f;
          continue;
        }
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
    if (tex > 0.0f) {
      soil_texture(lattice, origin, dirs, hits, m, tex, soil_factor);
    } else {
      std::fill(soil_factor, soil_factor + m, 1.0f);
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
        id_row[j] = 0;
        cls_row[j] = 0;
        d0 = sky_dn[0];
        d1 = sky_dn[1];
        d2 = sky_dn[2];
      } else {
        const Eigen::Vector3f& dir = dirs[k];
        const float z = h.distance_m * rays_optical_[i0 + j].z();
        z_row[j] = z;
        id_row[j] = static_cast<int32_t>(h.instance_id);
        cls_row[j] = h.object_class;
        cos_incidence[i0 + j] = std::fabs(h.normal_world.dot(dir));
        // Per class (0: soil or unknown, 1 leaf, 2 stalk) from small tables instead of branches.
        static_assert(kClassLeaf == 1 && kClassStalk == 2, "the per-class tables' order");
        const std::size_t c = h.object_class <= kClassStalk ? h.object_class : 0u;
        if (h.instance_id != last_id) {
          last_id = h.instance_id;
          last_id_var = static_cast<float>(detail::hash_u32(h.instance_id)) * (2.0f / 4294967295.0f) - 1.0f;
        }
        const float scale = (1.0f + tint_of[c] * last_id_var) * soil_factor[k];
        // Direct light: sun_e * visibility * cos on the lit side, * translucency * (-cos) for a leaf lit from
        // behind (0 for other classes), as one product with |cos|.
        const float cs = h.normal_world.dot(sun);
        const float direct = sun_e * visibility[k] * (cs > 0.0f ? 1.0f : back_of[c]) * std::fabs(cs);
        const float sky_light = ambient * (0.6f + 0.4f * std::max(0.0f, h.normal_world.z()));
        const float e = exposure * scale * (sky_light + direct);
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
        // srgb_index() of the three channels in the lanes of one register.
        const __m128 lin = _mm_mul_ps(_mm_load_ps(albedo_of[c].data()), _mm_set1_ps(e));
        const __m128 clamped = _mm_min_ps(_mm_max_ps(lin, _mm_setzero_ps()), srgb4.one);
        alignas(16) int32_t q[4];
        _mm_store_si128(reinterpret_cast<__m128i*>(q), _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(clamped, srgb4.steps), srgb4.half)));
        d0 = srgb[static_cast<std::size_t>(q[0])];
        d1 = srgb[static_cast<std::size_t>(q[1])];
        d2 = srgb[static_cast<std::size_t>(q[2])];
#else
        d0 = srgb_index(srgb, albedo_of[c][0] * e);
        d1 = srgb_index(srgb, albedo_of[c][1] * e);
        d2 = srgb_index(srgb, albedo_of[c][2] * e);
#endif
      }
      uint8_t* px = rgb_row + 3 * j;
      px[0] = static_cast<uint8_t>(d0);
      px[1] = static_cast<uint8_t>(d1);
      px[2] = static_cast<uint8_t>(d2);
    }
  }
  if (cnoise > 0.0f) add_color_noise(f.rgb8.ptr<uint8_t>(0), n, noise_dn, lanes);

  // ---- pass 2: depth (needs the neighbours' true depths for the edge effects), row by row (DepthRow), its
  // draws continuing `lanes` after the colour noise.
  const DepthRow depth_row(dp);
  // The correlated part of the error: unit normals on a grid of cells, interpolated bilinearly and divided by
  // the interpolation's standard deviation, so that every pixel's field value has unit variance.
  const auto field_gain = static_cast<float>(std::sqrt(dp.correlated_fraction));
  const int cell = dp.correlation_px;
  const int gw = W / cell + 2, gh = H / cell + 2;
  buf.depth_field.resize(static_cast<std::size_t>(gw) * static_cast<std::size_t>(gh));
  if (field_gain > 0.0f) {
    for (float& g : buf.depth_field) g = normal_table[fast() & 4095u];
  }
  const float* field = buf.depth_field.data();
  // The field's bilinear weights are separable: per column the weights of its cell's two grid columns, each
  // divided by sqrt of the column's share of the interpolation's variance, per row the same; per row the two
  // grid rows are blended once, then each cell's pixels of the row come from its two blended values.
  const float inv_cell = 1.0f / static_cast<float>(cell);
  buf.field_a.resize(Wz);
  buf.field_b.resize(Wz);
  buf.field_row.resize(static_cast<std::size_t>(gw));
  buf.field_px.assign(Wz, 0.0f);
  float* col_a = buf.field_a.data();
  float* col_b = buf.field_b.data();
  for (int u = 0; u < W; ++u) {
    const int gx = u / cell;
    const float fx = (static_cast<float>(u - gx * cell) + 0.5f) * inv_cell;
    const float norm = 1.0f / std::sqrt((1.0f - fx) * (1.0f - fx) + fx * fx);
    col_a[u] = norm * (1.0f - fx);
    col_b[u] = norm * fx;
  }
  float* blend = buf.field_row.data();
  float* field_px = buf.field_px.data();
  // The true depths with a border of NaN (no neighbour: neither a return nor a jump), so that every
  // pixel looks at four neighbours.
  const std::size_t Wp = Wz + 2;
  buf.z_padded.resize(Wp * static_cast<std::size_t>(H + 2));
  float* z_pad = buf.z_padded.data();
  const float no_neighbour = std::numeric_limits<float>::quiet_NaN();
  std::fill(z_pad, z_pad + Wp, no_neighbour);
  std::fill(z_pad + Wp * static_cast<std::size_t>(H + 1), z_pad + Wp * static_cast<std::size_t>(H + 2), no_neighbour);
  for (int v = 0; v < H; ++v) {
    float* row = z_pad + Wp * static_cast<std::size_t>(v + 1);
    row[0] = row[Wz + 1] = no_neighbour;
    measurable_row(f.true_depth_m.ptr<float>(v), W, min_z, max_z, row + 1);
  }
  auto* out = f.depth_mm.ptr<uint16_t>(0);
  for (int v = 0; v < H; ++v) {
    if (field_gain > 0.0f) {
      const int gy = v / cell;
      const float fy = (static_cast<float>(v - gy * cell) + 0.5f) * inv_cell;
      const float* row0 = field + static_cast<std::ptrdiff_t>(gy) * gw;
      const float* row1 = row0 + gw;
      const float gain = field_gain / std::sqrt((1.0f - fy) * (1.0f - fy) + fy * fy);
      for (int g = 0; g < gw; ++g) blend[g] = gain * ((1.0f - fy) * row0[g] + fy * row1[g]);
      for (int u0 = 0, gx = 0; u0 < W; u0 += cell, ++gx) {
        blend_cell(col_a + u0, col_b + u0, blend[gx], blend[gx + 1], std::min(cell, W - u0), field_px + u0);
      }
    }
    const std::size_t row = static_cast<std::size_t>(v) * Wz;
    depth_row.run(z_pad + Wp * static_cast<std::size_t>(v + 1) + 1, Wp, cos_incidence + row, field_px, W, lanes, out + row);
  }
  return f;
}

RgbdFrame render_rgbd(const RayCaster& scene, const Eigen::Isometry3d& T_world_camera_optical,
                      const CameraParams& params, const Illumination& light, std::mt19937_64& rng) {
  return RgbdCamera(params).render(scene, T_world_camera_optical, light, rng);
}

}  // namespace cornfusion::sim
