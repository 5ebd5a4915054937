// Shadow map along a fixed direction (shadow_map.hpp).
#include "cornfusion/sim/shadow_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
#include <emmintrin.h>
#endif

namespace cornfusion::sim {

#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
namespace {
/// The low 32 bits of each lane's product a * b (SSE2 has only the 32 x 32 -> 64 bit product of lanes
/// 0 and 2).
__m128i mullo_epi32(__m128i a, uint32_t b) {
  const __m128i bb = _mm_set1_epi32(static_cast<int>(b));
  const __m128i even = _mm_mul_epu32(a, bb);
  const __m128i odd = _mm_mul_epu32(_mm_srli_epi64(a, 32), bb);
  return _mm_unpacklo_epi32(_mm_shuffle_epi32(even, _MM_SHUFFLE(0, 0, 2, 0)), _mm_shuffle_epi32(odd, _MM_SHUFFLE(0, 0, 2, 0)));
}
}  // namespace
#endif

SunShadowMap::SunShadowMap(const RayCaster& scene, const Eigen::Vector3f& direction_world,
                           const Eigen::AlignedBox3f& bounds_world, const ShadowMapParams& params)
    : params_(params), bounds_(bounds_world) {
  init(direction_world, bounds_world);
  cast_rect(scene, 0, nx_, 0, ny_);
}

SunShadowMap::SunShadowMap(const TriangleRaster& raster, const Eigen::Vector3f& direction_world,
                           const Eigen::AlignedBox3f& bounds_world, const ShadowMapParams& params)
    : params_(params), bounds_(bounds_world) {
  init(direction_world, bounds_world);
  raster_rect(raster, 0, nx_, 0, ny_);
}

void SunShadowMap::init(const Eigen::Vector3f& direction_world, const Eigen::AlignedBox3f& bounds_world) {
  const float n = direction_world.norm();
  if (!(std::isfinite(n) && n > 0.0f)) throw std::invalid_argument("SunShadowMap: direction_world must be finite and non-zero");
  if (bounds_world.isEmpty()) throw std::invalid_argument("SunShadowMap: bounds_world is empty");
  if (!(params_.texel_m > 0.0f)) throw std::invalid_argument("SunShadowMap: ShadowMapParams.texel_m must be > 0");
  d_ = direction_world / n;
  inv_texel_ = 1.0f / params_.texel_m;
  // Map axes: e1 horizontal (perpendicular to d and z) unless d is vertical.
  const Eigen::Vector3f helper = std::fabs(d_.z()) < 0.9f ? Eigen::Vector3f::UnitZ() : Eigen::Vector3f::UnitX();
  e1_ = helper.cross(d_).normalized();
  e2_ = d_.cross(e1_);
  float a_lo = std::numeric_limits<float>::infinity(), a_hi = -a_lo, b_lo = a_lo, b_hi = -a_lo, s_lo = a_lo, s_hi = -a_lo;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3f c = bounds_.corner(static_cast<Eigen::AlignedBox3f::CornerType>(k));
    a_lo = std::min(a_lo, c.dot(e1_));
    a_hi = std::max(a_hi, c.dot(e1_));
    b_lo = std::min(b_lo, c.dot(e2_));
    b_hi = std::max(b_hi, c.dot(e2_));
    s_lo = std::min(s_lo, c.dot(d_));
    s_hi = std::max(s_hi, c.dot(d_));
  }
  const float t = params_.texel_m;
  const double nx = std::ceil(static_cast<double>(a_hi - a_lo) / static_cast<double>(t)) + 2.0;
  const double ny = std::ceil(static_cast<double>(b_hi - b_lo) / static_cast<double>(t)) + 2.0;
  if (!(nx * ny <= static_cast<double>(1u << 28)))
    throw std::invalid_argument("SunShadowMap: " + std::to_string(nx * ny) + " texels (> 2^28); use a larger texel_m");
  nx_ = static_cast<int>(nx);
  ny_ = static_cast<int>(ny);
  a0_ = a_lo - t;
  b0_ = b_lo - t;
  s_top_ = s_hi + 0.01f;
  s_span_ = (s_hi - s_lo) + 0.02f;
  // 4 x 4 texel blocks of one cache line each (a query's 2 x 2 texels mostly fall in one).
  bx_ = (nx_ + 3) / 4;
  const std::size_t blocks = static_cast<std::size_t>(bx_) * static_cast<std::size_t>((ny_ + 3) / 4);
  Block none;
  std::fill(std::begin(none.s), std::end(none.s), -std::numeric_limits<float>::infinity());
  blocks_.assign(blocks, none);
}

void SunShadowMap::raster_rect(const TriangleRaster& raster, int i0, int i1, int j0, int j1) {
  if (i0 >= i1 || j0 >= j1) return;
  TriangleRaster::ParallelGrid grid;
  grid.e1 = e1_;
  grid.e2 = e2_;
  grid.d = d_;
  grid.a0 = a0_;
  grid.b0 = b0_;
  grid.texel_m = params_.texel_m;
  // In strips of rows (a small buffer that stays in cache and is not faulted in afresh).
  constexpr int kStrip = 64;
  const auto w = static_cast<std::size_t>(i1 - i0);
  thread_local std::vector<float> heights;
  heights.resize(w * kStrip);
  // What a ray from s_top_ reaching s_span_ sees (the raster has no such limit).
  const float s_end = s_top_ - s_span_;
  for (int jb = j0; jb < j1; jb += kStrip) {
    const int je = std::min(j1, jb + kStrip);
    if (!raster.render_parallel(grid, i0, i1, jb, je, heights.data()))
      throw std::invalid_argument("SunShadowMap: the raster has uncommitted changes");
    const float none = -std::numeric_limits<float>::infinity();
    for (int j = jb; j < je; ++j) {
      const float* src = heights.data() + static_cast<std::size_t>(j - jb) * w - i0;  // src[i]: line (i, j)
      float* texels = reinterpret_cast<float*>(blocks_.data()) + row_offset(j);  // + column_offset(i) (as query())
      for (int i = i0; i < i1; ++i) {
        const float s = src[i];
        texels[column_offset(i)] = s > s_end && s < s_top_ ? s : none;
      }
    }
  }
}

void SunShadowMap::cast_rect(const RayCaster& scene, int i0, int i1, int j0, int j1) {
  if (i0 >= i1 || j0 >= j1) return;
  const float t = params_.texel_m;
  const auto w = static_cast<std::size_t>(i1 - i0);
  // One batch per 4 rows, in 4 x 4 texel tiles (coherent 16-ray packets).
  constexpr int kRows = 4;
  std::vector<Eigen::Vector3f> o(w * kRows), dir(w * kRows, -d_);
  std::vector<std::size_t> texel(w * kRows);
  std::vector<RayHit> hits(w * kRows);
  for (int jb = j0; jb < j1; jb += kRows) {
    const int je = std::min(j1, jb + kRows);
    std::size_t m = 0;
    for (int ib = i0; ib < i1; ib += 4) {
      for (int j = jb; j < je; ++j) {
        for (int i = ib; i < std::min(i1, ib + 4); ++i) {
          const float a = a0_ + (static_cast<float>(i) + 0.5f) * t;
          const float b = b0_ + (static_cast<float>(j) + 0.5f) * t;
          o[m] = a * e1_ + b * e2_ + s_top_ * d_;
          texel[m] = index(i, j);
          ++m;
        }
      }
    }
    scene.cast(o.data(), dir.data(), m, s_span_, hits.data());
    for (std::size_t k = 0; k < m; ++k) {
      at(texel[k]) = hits[k].hit ? s_top_ - hits[k].distance_m : -std::numeric_limits<float>::infinity();
    }
  }
}

void SunShadowMap::texel_rect(const Eigen::AlignedBox3f& box_world, int* i0, int* i1, int* j0, int* j1) const {
  float a_lo = std::numeric_limits<float>::infinity(), a_hi = -a_lo, b_lo = a_lo, b_hi = -a_lo;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3f c = box_world.corner(static_cast<Eigen::AlignedBox3f::CornerType>(k));
    a_lo = std::min(a_lo, c.dot(e1_));
    a_hi = std::max(a_hi, c.dot(e1_));
    b_lo = std::min(b_lo, c.dot(e2_));
    b_hi = std::max(b_hi, c.dot(e2_));
  }
  const float t = params_.texel_m;
  *i0 = std::clamp(static_cast<int>(std::floor((a_lo - a0_) / t)) - 1, 0, nx_);
  *i1 = std::clamp(static_cast<int>(std::ceil((a_hi - a0_) / t)) + 1, 0, nx_);
  *j0 = std::clamp(static_cast<int>(std::floor((b_lo - b0_) / t)) - 1, 0, ny_);
  *j1 = std::clamp(static_cast<int>(std::ceil((b_hi - b0_) / t)) + 1, 0, ny_);
}

void SunShadowMap::update(const RayCaster& scene, const Eigen::AlignedBox3f& box_world) {
  if (box_world.isEmpty()) return;
  int i0 = 0, i1 = 0, j0 = 0, j1 = 0;
  texel_rect(box_world, &i0, &i1, &j0, &j1);
  cast_rect(scene, i0, i1, j0, j1);
}

void SunShadowMap::update(const TriangleRaster& raster, const Eigen::AlignedBox3f& box_world) {
  if (box_world.isEmpty()) return;
  int i0 = 0, i1 = 0, j0 = 0, j1 = 0;
  texel_rect(box_world, &i0, &i1, &j0, &j1);
  raster_rect(raster, i0, i1, j0, j1);
}

SunShadowMap::Answer SunShadowMap::query(const Eigen::Vector3f& origin, const Eigen::Vector3f& m,
                                         float max_range_m) const {
  const float ox = origin.x(), oy = origin.y(), oz = origin.z();
  const float so = ox * d_.x() + oy * d_.y() + oz * d_.z();
  if (so >= s_top_) return Answer::kFree;  // above everything
  if (max_range_m < s_top_ - so) return Answer::kUnknown;
  const float cm = m.x() * d_.x() + m.y() * d_.y() + m.z() * d_.z();
  if (!(cm >= params_.min_receiver_cos)) return Answer::kUnknown;
  // Texel coordinates (texel (i, j)'s line at (i, j)).
  const float fi = (ox * e1_.x() + oy * e1_.y() + oz * e1_.z() - a0_) * inv_texel_ - 0.5f;
  const float fj = (ox * e2_.x() + oy * e2_.y() + oz * e2_.z() - b0_) * inv_texel_ - 0.5f;
  if (!(fi > -2.0f && fj > -2.0f && fi < static_cast<float>(nx_) + 1.0f && fj < static_cast<float>(ny_) + 1.0f))
    return Answer::kFree;  // the line misses the box
  const int i0 = static_cast<int>(fi + 2.0f) - 2, j0 = static_cast<int>(fj + 2.0f) - 2;  // floor (> -2)
  // The receiver plane's height along d at the four lines: base + ga * di + gb * dj (di, dj in {0, 1}),
  // with the bias added: the occluder threshold.
  const float inv_cm = params_.texel_m / cm;
  const float ga = -(m.x() * e1_.x() + m.y() * e1_.y() + m.z() * e1_.z()) * inv_cm;
  const float gb = -(m.x() * e2_.x() + m.y() * e2_.y() + m.z() * e2_.z()) * inv_cm;
  const float base = so + params_.bias_m + ga * (static_cast<float>(i0) - fi) + gb * (static_cast<float>(j0) - fj);
  float h00, h10, h01, h11;
  if (i0 >= 0 && j0 >= 0 && i0 + 1 < nx_ && j0 + 1 < ny_) {
    const std::size_t c0 = column_offset(i0), c1 = column_offset(i0 + 1);
    const std::size_t r0 = row_offset(j0), r1 = row_offset(j0 + 1);
    h00 = at(c0 + r0);
    h10 = at(c1 + r0);
    h01 = at(c0 + r1);
    h11 = at(c1 + r1);
  } else {
    // At the rim: texels outside the grid miss the box (free).
    auto get = [&](int i, int j) {
      return i < 0 || j < 0 || i >= nx_ || j >= ny_ ? -std::numeric_limits<float>::infinity() : at(index(i, j));
    };
    h00 = get(i0, j0);
    h10 = get(i0 + 1, j0);
    h01 = get(i0, j0 + 1);
    h11 = get(i0 + 1, j0 + 1);
  }
  const bool b00 = h00 > base, b10 = h10 > base + ga, b01 = h01 > base + gb, b11 = h11 > base + ga + gb;
  const int blocked = b00 + b10 + b01 + b11;
  if (blocked == 0) return Answer::kFree;
  if (blocked == 4) return Answer::kBlocked;
  // Mixed: a shadow edge passes between the lines. Bilinear in the four verdicts, it lies where the
  // blend is 1/2 (for a straight edge); far enough from there the map still decides.
  const float wi = fi - static_cast<float>(i0), wj = fj - static_cast<float>(j0);
  const float f = (1.0f - wj) * ((1.0f - wi) * static_cast<float>(b00) + wi * static_cast<float>(b10)) +
                  wj * ((1.0f - wi) * static_cast<float>(b01) + wi * static_cast<float>(b11));
  if (f < params_.edge_margin) return Answer::kFree;
  if (f > 1.0f - params_.edge_margin) return Answer::kBlocked;
  return Answer::kUnknown;
}

SunShadowMap::Answer SunShadowMap::triangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                                            const Eigen::Vector3f& c) const {
  const Eigen::Vector3f n = (b - a).cross(c - a);
  const float len = n.norm();
  if (!(len > 0.0f) || !std::isfinite(len)) return Answer::kUnknown;
  Eigen::Vector3f m = n / len;  // the receiving side: facing the direction
  float cm = m.dot(d_);
  if (cm < 0.0f) {
    m = -m;
    cm = -cm;
  }
  if (!(cm >= params_.min_receiver_cos)) return Answer::kUnknown;
  // The corners in texel coordinates (line (i, j) at (i, j), as in query()) and along d.
  const Eigen::Vector3f* p[3] = {&a, &b, &c};
  float x[3], y[3];
  for (int k = 0; k < 3; ++k) {
    x[k] = (p[k]->dot(e1_) - a0_) * inv_texel_ - 0.5f;
    y[k] = (p[k]->dot(e2_) - b0_) * inv_texel_ - 0.5f;
  }
  // The triangle's plane along d at line (i, j): s_a + ga (i - x_a) + gb (j - y_a).
  const float inv_cm = params_.texel_m / cm;
  const float ga = -m.dot(e1_) * inv_cm, gb = -m.dot(e2_) * inv_cm;
  const float s_a = a.dot(d_);
  const float lift = 1.0f + 1.0f / cm;  // a shadow ray lifted by eps (along the normal and d) is eps * this higher
  const float free_above = params_.bias_m + params_.triangle_free_m * lift;
  const float blocked_above = params_.bias_m + params_.triangle_blocked_m * lift;
  // Every line within kReach texels (Chebyshev) of the triangle (ShadowMapParams): the triangle grown by
  // a square of half-width kReach, i.e. each edge pushed out by kReach (|dx| + |dy|) and its box grown by
  // kReach.
  const float kReach = params_.triangle_reach_texels;
  const float area2 = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
  const float orient = area2 < 0.0f ? -1.0f : 1.0f;
  float ex[3], ey[3], e0[3];  // inside: ex * i + ey * j + e0 >= 0
  for (int k = 0; k < 3; ++k) {
    const int l = (k + 1) % 3;
    const float dx = x[l] - x[k], dy = y[l] - y[k];
    ex[k] = -orient * dy;
    ey[k] = orient * dx;
    e0[k] = -(ex[k] * x[k] + ey[k] * y[k]) + kReach * (std::fabs(dx) + std::fabs(dy));
  }
  const float lo_x = std::min({x[0], x[1], x[2]}) - kReach, hi_x = std::max({x[0], x[1], x[2]}) + kReach;
  const float lo_y = std::min({y[0], y[1], y[2]}) - kReach, hi_y = std::max({y[0], y[1], y[2]}) + kReach;
  if (!(lo_x > -4.0f && lo_y > -4.0f && hi_x < static_cast<float>(nx_) + 4.0f && hi_y < static_cast<float>(ny_) + 4.0f))
    return Answer::kUnknown;  // not finite, or beyond the rim
  const int i_lo = static_cast<int>(std::ceil(lo_x)), i_hi = static_cast<int>(std::floor(hi_x));
  const int j_lo = static_cast<int>(std::ceil(lo_y)), j_hi = static_cast<int>(std::floor(hi_y));
  bool all_free = true, all_blocked = true;
  for (int j = j_lo; j <= j_hi; ++j) {
    const auto fj = static_cast<float>(j);
    for (int i = i_lo; i <= i_hi; ++i) {
      const auto fi = static_cast<float>(i);
      if (ex[0] * fi + ey[0] * fj + e0[0] < 0.0f || ex[1] * fi + ey[1] * fj + e0[1] < 0.0f ||
          ex[2] * fi + ey[2] * fj + e0[2] < 0.0f)
        continue;
      // Outside the grid a line misses the box: nothing on it.
      const float h = i < 0 || j < 0 || i >= nx_ || j >= ny_ ? -std::numeric_limits<float>::infinity() : at(index(i, j));
      const float plane = s_a + ga * (fi - x[0]) + gb * (fj - y[0]);
      all_free = all_free && !(h > plane + free_above);
      all_blocked = all_blocked && h > plane + blocked_above;
      if (!all_free && !all_blocked) return Answer::kUnknown;
    }
  }
  if (all_free) return Answer::kFree;  // (also where no line is near: a triangle smaller than the texels)
  return Answer::kBlocked;
}

void SunShadowMap::triangle_points(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c, int n,
                                   float lift_m, Answer* answers) const {
  if (n < 1) return;
  const std::size_t count = static_cast<std::size_t>(n + 1) * static_cast<std::size_t>(n + 2) / 2;
  const Eigen::Vector3f e1 = b - a, e2 = c - a;
  const Eigen::Vector3f normal = e1.cross(e2);
  const float len = normal.norm();
  if (!(len > 0.0f) || !std::isfinite(len)) {
    std::fill(answers, answers + count, Answer::kUnknown);
    return;
  }
  Eigen::Vector3f m = normal / len;
  if (m.dot(d_) < 0.0f) m = -m;
  const Eigen::Vector3f lifted = a + (m + d_) * lift_m;
  thread_local std::vector<Eigen::Vector3f> origins, normals;
  origins.resize(count);
  normals.assign(count, m);
  const float step = 1.0f / static_cast<float>(n);
  std::size_t k = 0;
  for (int j = 0; j <= n; ++j) {
    const Eigen::Vector3f row = lifted + e2 * (static_cast<float>(j) * step);
    for (int i = 0; i <= n - j; ++i) origins[k++] = row + e1 * (static_cast<float>(i) * step);
  }
  query(origins.data(), normals.data(), count, std::numeric_limits<float>::infinity(), answers);
}

void SunShadowMap::query(const Eigen::Vector3f* origins_world, const Eigen::Vector3f* receiver_normals_world,
                         std::size_t n, float max_range_m, Answer* answers) const {
  std::size_t i = 0;
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  // Four at a time: the same float operations as query(), lane by lane (so the same answers); lanes
  // that leave early or sit at the rim go to query().
  const __m128 dx = _mm_set1_ps(d_.x()), dy = _mm_set1_ps(d_.y()), dz = _mm_set1_ps(d_.z());
  const __m128 e1x = _mm_set1_ps(e1_.x()), e1y = _mm_set1_ps(e1_.y()), e1z = _mm_set1_ps(e1_.z());
  const __m128 e2x = _mm_set1_ps(e2_.x()), e2y = _mm_set1_ps(e2_.y()), e2z = _mm_set1_ps(e2_.z());
  const __m128 a0 = _mm_set1_ps(a0_), b0 = _mm_set1_ps(b0_), inv_t = _mm_set1_ps(inv_texel_), half = _mm_set1_ps(0.5f);
  const __m128 two = _mm_set1_ps(2.0f), one = _mm_set1_ps(1.0f), texel = _mm_set1_ps(params_.texel_m);
  const __m128 bias = _mm_set1_ps(params_.bias_m), top = _mm_set1_ps(s_top_), range = _mm_set1_ps(max_range_m);
  const __m128 min_cos = _mm_set1_ps(params_.min_receiver_cos);
  const __m128 margin = _mm_set1_ps(params_.edge_margin), upper = _mm_set1_ps(1.0f - params_.edge_margin);
  const __m128 sign = _mm_set1_ps(-0.0f);
  // Interior: 0 <= i0 and i0 + 1 < nx (i.e. 0 <= fi < nx - 1 after the floor), the same for j.
  const __m128 i_hi = _mm_set1_ps(static_cast<float>(nx_ - 1)), j_hi = _mm_set1_ps(static_cast<float>(ny_ - 1));
  for (; i + 4 <= n; i += 4) {
    const Eigen::Vector3f* o = origins_world + i;
    const Eigen::Vector3f* m = receiver_normals_world + i;
    const __m128 ox = _mm_setr_ps(o[0].x(), o[1].x(), o[2].x(), o[3].x());
    const __m128 oy = _mm_setr_ps(o[0].y(), o[1].y(), o[2].y(), o[3].y());
    const __m128 oz = _mm_setr_ps(o[0].z(), o[1].z(), o[2].z(), o[3].z());
    const __m128 mx = _mm_setr_ps(m[0].x(), m[1].x(), m[2].x(), m[3].x());
    const __m128 my = _mm_setr_ps(m[0].y(), m[1].y(), m[2].y(), m[3].y());
    const __m128 mz = _mm_setr_ps(m[0].z(), m[1].z(), m[2].z(), m[3].z());
    auto dot = [](__m128 x, __m128 y, __m128 z, __m128 ax, __m128 ay, __m128 az) {
      return _mm_add_ps(_mm_add_ps(_mm_mul_ps(x, ax), _mm_mul_ps(y, ay)), _mm_mul_ps(z, az));
    };
    const __m128 so = dot(ox, oy, oz, dx, dy, dz);
    const __m128 cm = dot(mx, my, mz, dx, dy, dz);
    const __m128 fi = _mm_sub_ps(_mm_mul_ps(_mm_sub_ps(dot(ox, oy, oz, e1x, e1y, e1z), a0), inv_t), half);
    const __m128 fj = _mm_sub_ps(_mm_mul_ps(_mm_sub_ps(dot(ox, oy, oz, e2x, e2y, e2z), b0), inv_t), half);
    // The lanes query() would take through to the four texels of the interior.
    const __m128 plain = _mm_and_ps(
        _mm_and_ps(_mm_and_ps(_mm_cmplt_ps(so, top), _mm_cmpge_ps(range, _mm_sub_ps(top, so))), _mm_cmpge_ps(cm, min_cos)),
        _mm_and_ps(_mm_and_ps(_mm_cmpge_ps(fi, _mm_setzero_ps()), _mm_cmplt_ps(fi, i_hi)),
                   _mm_and_ps(_mm_cmpge_ps(fj, _mm_setzero_ps()), _mm_cmplt_ps(fj, j_hi))));
    const int plain_lanes = _mm_movemask_ps(plain);
    if (plain_lanes == 0) {
      for (int l = 0; l < 4; ++l) answers[i + static_cast<std::size_t>(l)] = query(o[l], m[l], max_range_m);
      continue;
    }
    const __m128i ii = _mm_sub_epi32(_mm_cvttps_epi32(_mm_add_ps(fi, two)), _mm_set1_epi32(2));
    const __m128i jj = _mm_sub_epi32(_mm_cvttps_epi32(_mm_add_ps(fj, two)), _mm_set1_epi32(2));
    const __m128 fi0 = _mm_cvtepi32_ps(ii), fj0 = _mm_cvtepi32_ps(jj);
    const __m128 inv_cm = _mm_div_ps(texel, _mm_or_ps(_mm_and_ps(plain, cm), _mm_andnot_ps(plain, one)));
    const __m128 ga = _mm_mul_ps(_mm_xor_ps(dot(mx, my, mz, e1x, e1y, e1z), sign), inv_cm);
    const __m128 gb = _mm_mul_ps(_mm_xor_ps(dot(mx, my, mz, e2x, e2y, e2z), sign), inv_cm);
    const __m128 base =
        _mm_add_ps(_mm_add_ps(_mm_add_ps(so, bias), _mm_mul_ps(ga, _mm_sub_ps(fi0, fi))), _mm_mul_ps(gb, _mm_sub_ps(fj0, fj)));
    // The four texels' indices (column_offset() + row_offset(), in 32-bit lanes: the map has < 2^28
    // texels), texel 0 in the lanes outside the interior.
    const __m128i in = _mm_castps_si128(plain);
    const __m128i i_in = _mm_and_si128(in, ii), j_in = _mm_and_si128(in, jj);
    const __m128i three = _mm_set1_epi32(3), one_i = _mm_set1_epi32(1);
    auto column = [&](__m128i c) { return _mm_add_epi32(_mm_slli_epi32(_mm_srli_epi32(c, 2), 4), _mm_and_si128(c, three)); };
    auto row = [&](__m128i r) {
      const __m128i blocks = mullo_epi32(_mm_srli_epi32(r, 2), static_cast<uint32_t>(bx_));
      return _mm_add_epi32(_mm_slli_epi32(blocks, 4), _mm_slli_epi32(_mm_and_si128(r, three), 2));
    };
    const __m128i c0 = column(i_in), c1 = column(_mm_add_epi32(i_in, one_i));
    const __m128i r0 = row(j_in), r1 = row(_mm_add_epi32(j_in, one_i));
    alignas(16) int32_t t[4][4];
    _mm_store_si128(reinterpret_cast<__m128i*>(t[0]), _mm_add_epi32(c0, r0));
    _mm_store_si128(reinterpret_cast<__m128i*>(t[1]), _mm_add_epi32(c1, r0));
    _mm_store_si128(reinterpret_cast<__m128i*>(t[2]), _mm_add_epi32(c0, r1));
    _mm_store_si128(reinterpret_cast<__m128i*>(t[3]), _mm_add_epi32(c1, r1));
    const auto* texels = reinterpret_cast<const float*>(blocks_.data());  // Blocks of 16 floats: texel index k
    auto fetch = [&](const int32_t* k) { return _mm_setr_ps(texels[k[0]], texels[k[1]], texels[k[2]], texels[k[3]]); };
    const __m128 b00 = _mm_cmpgt_ps(fetch(t[0]), base);
    const __m128 b10 = _mm_cmpgt_ps(fetch(t[1]), _mm_add_ps(base, ga));
    const __m128 b01 = _mm_cmpgt_ps(fetch(t[2]), _mm_add_ps(base, gb));
    const __m128 b11 = _mm_cmpgt_ps(fetch(t[3]), _mm_add_ps(_mm_add_ps(base, ga), gb));
    const __m128 all = _mm_and_ps(_mm_and_ps(b00, b10), _mm_and_ps(b01, b11));
    const __m128 none = _mm_andnot_ps(_mm_or_ps(_mm_or_ps(b00, b10), _mm_or_ps(b01, b11)), _mm_castsi128_ps(_mm_set1_epi32(-1)));
    const __m128 wi = _mm_sub_ps(fi, fi0), wj = _mm_sub_ps(fj, fj0);
    const __m128 owi = _mm_sub_ps(one, wi), owj = _mm_sub_ps(one, wj);
    const __m128 f = _mm_add_ps(
        _mm_mul_ps(owj, _mm_add_ps(_mm_mul_ps(owi, _mm_and_ps(b00, one)), _mm_mul_ps(wi, _mm_and_ps(b10, one)))),
        _mm_mul_ps(wj, _mm_add_ps(_mm_mul_ps(owi, _mm_and_ps(b01, one)), _mm_mul_ps(wi, _mm_and_ps(b11, one)))));
    const int free_lanes = _mm_movemask_ps(_mm_or_ps(none, _mm_andnot_ps(all, _mm_cmplt_ps(f, margin))));
    const int blocked_lanes = _mm_movemask_ps(_mm_or_ps(all, _mm_andnot_ps(none, _mm_cmpgt_ps(f, upper))));
    for (int l = 0; l < 4; ++l) {
      Answer& a = answers[i + static_cast<std::size_t>(l)];
      if ((plain_lanes >> l & 1) == 0) {
        a = query(o[l], m[l], max_range_m);
      } else {
        a = (free_lanes >> l & 1) != 0 ? Answer::kFree : (blocked_lanes >> l & 1) != 0 ? Answer::kBlocked : Answer::kUnknown;
      }
    }
  }
#endif
  for (; i < n; ++i) answers[i] = query(origins_world[i], receiver_normals_world[i], max_range_m);
}

}  // namespace cornfusion::sim
