// Software z-buffer rasteriser (raster.hpp): chunked triangles, frustum and coarse-depth culling,
// exact per-pixel-centre coverage from homogeneous edge functions.
#include "cornfusion/sim/raster.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
#include <emmintrin.h>
#endif

namespace cornfusion::sim {
namespace {

constexpr std::size_t kChunkTriangles = 64;
constexpr float kNearZ = 1e-4f;          // the near plane in the optical frame [m]
constexpr double kOriginClearance = 1e-3;  // a crossing triangle closer than this to the centre: give up
constexpr int kTileShift = 2;            // coarse depth tiles of 4 x 4 pixels
constexpr int kTile = 1 << kTileShift;
constexpr float kBoxTolerancePx = 0.01f;  // pixel boxes grow by this (the edge functions decide)
// Per-tile flags of 1 .. 4 tiles as one word (tile rows are padded by 3): any byte order.
alignas(4) constexpr uint8_t kTileFlags[4][4] = {{1, 0, 0, 0}, {1, 1, 0, 0}, {1, 1, 1, 0}, {1, 1, 1, 1}};

/// Squared distance from the origin to triangle (a, b, c) (Ericson, Real-Time Collision Detection 5.1.5).
double origin_distance_sq(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d p = Eigen::Vector3d::Zero();
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a.squaredNorm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return (a + ab * (d1 / (d1 - d3))).squaredNorm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return (a + ac * (d2 / (d2 - d6))).squaredNorm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    return (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))).squaredNorm();
  const double denom = 1.0 / (va + vb + vc);
  return (a + ab * (vb * denom) + ac * (vc * denom)).squaredNorm();
}

/// floor(x) for |x| < 2^30.
inline int32_t floor_small(float x) {
  const auto i = static_cast<int32_t>(x);
  return static_cast<float>(i) > x ? i - 1 : i;
}

/// A chunk's vertices in the optical frame (structure of arrays, padded to a multiple of 4): x, y, z
/// and, in front of the near plane, 1 / z, pixel coordinates u, v and the pixel-centre bounds a
/// triangle's box takes from the vertex (see render()).
struct CamVertices {
  std::vector<float> x, y, z, iz, u, v;
  std::vector<int32_t> u_lo, u_hi, v_lo, v_hi;
  // With SSE2 also the bounds packed per vertex as int16 (u_lo, v_lo, -u_hi, -v_hi), saturated: a
  // triangle's box is the lane-wise least of its corners' (valid for views below kBox16Max pixels).
  std::vector<int16_t> box;
  void resize(std::size_t n) {
    for (auto* a : {&x, &y, &z, &iz, &u, &v}) a->resize(n);
    for (auto* a : {&u_lo, &u_hi, &v_lo, &v_hi}) a->resize(n);
    box.resize(4 * n);
  }
};
constexpr int kBox16Max = 30000;  // the int16 bounds hold [-2, W + 2] below this width and height

/// Per-thread scratch buffers of render().
struct Scratch {
  // Per pixel 1 / z (0 = nothing yet) and key, rows padded to a multiple of 4 and by at least 3
  // pixels (4 pixels from any u load at once).
  std::vector<float> zbuf;
  std::vector<uint32_t> kbuf;
  // Per tile a lower bound of its pixels' 1 / z, exact where !tile_dirty (a triangle wrote there since
  // it was computed). Rows padded by 3 tiles so that 4 tiles load at once from any tile.
  std::vector<float> tile_far;
  std::vector<uint8_t> tile_dirty;
  CamVertices cam;
  std::vector<float> xn, yn;
  std::vector<std::array<float, 4>> chunk_px;  // per chunk: its box's pixel bounds (u_min, u_max, v_min, v_max)
  std::vector<std::pair<float, uint32_t>> order;
  std::vector<uint8_t> far;  // per lods_ entry: the view draws the stand-in
};

Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

/// ceil(x) for 0 <= x < 2^31.
inline int ceil_non_negative(float x) {
  const int i = static_cast<int>(x);
  return static_cast<float>(i) < x ? i + 1 : i;
}

/// A triangle's edge functions f_k = e[k] . (x, y, 1) (inside: all >= 0) and its depth 1 / z =
/// pz . (x, y, 1) over the normalised pixel coordinates (x, y) (see setup_triangle()).
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
struct TrianglePlanes {
  __m128 e[3];  // lanes x, y, z (the 4th unused)
  __m128 pz;
};
#else
struct TrianglePlanes {
  float e[3][3];
  float pz[3];
};
#endif

/// The planes of triangle (a, b, d) of the optical-frame vertices (X, Y, Z).
/// Edge functions e_k(r) = (v_i x v_j) . r, signed so that inside is >= 0 for both windings. The
/// cross products in double (then rounded): in float they cancel for far, small triangles (their
/// edges would move by a few hundredths of a pixel); v_j x v_i is still exactly -(v_i x v_j).
/// det(va, vb, vd) = n . va with n = (vb - va) x (vd - va): from the edges, not va . (vb x vd), which
/// cancels badly for triangles seen nearly edge-on (silhouettes). 1 / z = n . r / det.
/// @return false where det is 0 or not finite (nothing to draw).
inline bool setup_triangle(const float* X, const float* Y, const float* Z, uint32_t a, uint32_t b, uint32_t d,
                           TrianglePlanes& t) {
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  // The SSE2 lanes do the same operations as the Eigen code below, in the same order (same bits).
  struct Vertex {
    __m128 f;                 // (x, y, z, 0) in float
    __m128d xy, yz, zx, yx;  // in double, the pairs the cross products take
  };
  auto load = [&](uint32_t k) {
    Vertex v;
    const __m128 xy = _mm_unpacklo_ps(_mm_load_ss(X + k), _mm_load_ss(Y + k));  // (x, y, 0, 0)
    const __m128 z = _mm_load_ss(Z + k);                                        // (z, 0, 0, 0)
    v.f = _mm_movelh_ps(xy, z);
    v.xy = _mm_cvtps_pd(xy);
    const __m128d zd = _mm_cvtps_pd(z);  // (z, 0)
    v.yz = _mm_shuffle_pd(v.xy, zd, 1);
    v.zx = _mm_shuffle_pd(zd, v.xy, 0);
    v.yx = _mm_shuffle_pd(v.xy, v.xy, 1);
    return v;
  };
  // l x r = (l.y r.z - l.z r.y, l.z r.x - l.x r.z, l.x r.y - l.y r.x), in double, rounded to float.
  auto cross = [](const Vertex& l, const Vertex& r) {
    const __m128d xy = _mm_sub_pd(_mm_mul_pd(l.yz, r.zx), _mm_mul_pd(l.zx, r.yz));
    const __m128d m = _mm_mul_pd(l.xy, r.yx);  // (l.x r.y, l.y r.x)
    const __m128d z = _mm_sub_sd(m, _mm_unpackhi_pd(m, m));
    return _mm_movelh_ps(_mm_cvtpd_ps(xy), _mm_cvtpd_ps(z));
  };
  // The same in float: lanes (y, z, x) and (z, x, y).
  auto cross_f = [](__m128 l, __m128 r) {
    const __m128 l_yzx = _mm_shuffle_ps(l, l, _MM_SHUFFLE(3, 0, 2, 1)), l_zxy = _mm_shuffle_ps(l, l, _MM_SHUFFLE(3, 1, 0, 2));
    const __m128 r_yzx = _mm_shuffle_ps(r, r, _MM_SHUFFLE(3, 0, 2, 1)), r_zxy = _mm_shuffle_ps(r, r, _MM_SHUFFLE(3, 1, 0, 2));
    return _mm_sub_ps(_mm_mul_ps(l_yzx, r_zxy), _mm_mul_ps(l_zxy, r_yzx));
  };
  const Vertex va = load(a), vb = load(b), vd = load(d);
  const __m128 nrm = cross_f(_mm_sub_ps(vb.f, va.f), _mm_sub_ps(vd.f, va.f));
  const __m128 prod = _mm_mul_ps(nrm, va.f);
  // Eigen's order for a 3-vector dot product: x + (y + z).
  const __m128 det4 = _mm_add_ss(prod, _mm_add_ss(_mm_shuffle_ps(prod, prod, 1), _mm_movehl_ps(prod, prod)));
  const float det = _mm_cvtss_f32(det4);
  if (!(det != 0.0f) || !std::isfinite(det)) return false;
  // sign * c: the sign bit flipped where det < 0 (exact, as the product with -1 is).
  const __m128 flip = _mm_and_ps(_mm_cmplt_ps(_mm_shuffle_ps(det4, det4, 0), _mm_setzero_ps()), _mm_set1_ps(-0.0f));
  t.e[0] = _mm_xor_ps(cross(vb, vd), flip);  // opposite a
  t.e[1] = _mm_xor_ps(cross(vd, va), flip);  // opposite b
  t.e[2] = _mm_xor_ps(cross(va, vb), flip);  // opposite d
  t.pz = _mm_div_ps(nrm, _mm_set1_ps(det));
  return true;
#else
  const Eigen::Vector3f va(X[a], Y[a], Z[a]), vb(X[b], Y[b], Z[b]), vd(X[d], Y[d], Z[d]);
  const Eigen::Vector3d da = va.cast<double>(), db = vb.cast<double>(), dd = vd.cast<double>();
  const Eigen::Vector3f c0 = db.cross(dd).cast<float>();  // opposite a
  const Eigen::Vector3f c1 = dd.cross(da).cast<float>();  // opposite b
  const Eigen::Vector3f c2 = da.cross(db).cast<float>();  // opposite d
  const Eigen::Vector3f nrm = (vb - va).cross(vd - va);
  const float det = nrm.dot(va);
  if (!(det != 0.0f) || !std::isfinite(det)) return false;
  const float sign = det < 0.0f ? -1.0f : 1.0f;
  for (int k = 0; k < 3; ++k) {
    t.e[0][k] = sign * c0[k];
    t.e[1][k] = sign * c1[k];
    t.e[2][k] = sign * c2[k];
  }
  const Eigen::Vector3f p = nrm / det;  // 1 / z = p . r
  for (int k = 0; k < 3; ++k) t.pz[k] = p[k];
  return true;
#endif
}

/// Tests the pixel centres of the box [u0, u1] x [v0, v1] against a triangle's edge functions
/// f_k = e[k][0] * xn[u] + (e[k][1] * yn[v] + e[k][2]) (inside: all >= 0) and its depth
/// 1/z = pz[0] * xn[u] + (pz[1] * yn[v] + pz[2]) (nearer: larger), both from `t`, and writes 1/z and
/// `key` where it covers the centre and is nearer (rows of zbuf and kbuf `row_stride` apart).
/// @return whether it wrote anything.
inline bool scan_triangle(const float* xn, const float* yn, float* zbuf, uint32_t* kbuf, std::size_t row_stride,
                          int u0, int u1, int v0, int v1, const TrianglePlanes& t, uint32_t key) {
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  const __m128 e0x = _mm_shuffle_ps(t.e[0], t.e[0], 0x00), e1x = _mm_shuffle_ps(t.e[1], t.e[1], 0x00);
  const __m128 e0y = _mm_shuffle_ps(t.e[0], t.e[0], 0x55), e1y = _mm_shuffle_ps(t.e[1], t.e[1], 0x55);
  const __m128 e0z = _mm_shuffle_ps(t.e[0], t.e[0], 0xaa), e1z = _mm_shuffle_ps(t.e[1], t.e[1], 0xaa);
  const __m128 e2x = _mm_shuffle_ps(t.e[2], t.e[2], 0x00), e2y = _mm_shuffle_ps(t.e[2], t.e[2], 0x55);
  const __m128 e2z = _mm_shuffle_ps(t.e[2], t.e[2], 0xaa);
  const __m128 zx = _mm_shuffle_ps(t.pz, t.pz, 0x00), zy = _mm_shuffle_ps(t.pz, t.pz, 0x55);
  const __m128 zz = _mm_shuffle_ps(t.pz, t.pz, 0xaa);
  const __m128 zero = _mm_setzero_ps();
  const __m128i kv = _mm_set1_epi32(static_cast<int>(key));
  // Groups of 4 pixels from u0 on (unaligned: a box up to 4 wide is one group); lanes of the last
  // inside [u0, u1].
  alignas(16) static constexpr int32_t kTo[4][4] = {{-1, 0, 0, 0}, {-1, -1, 0, 0}, {-1, -1, -1, 0}, {-1, -1, -1, -1}};
  // Branch-free per group (which groups a thin triangle covers is unpredictable: skipping the loads
  // and stores of uncovered groups saved ~3 M instructions per 640 x 480 frame, but cost time). The
  // same arithmetic as the scalar code below.
  __m128 any = _mm_setzero_ps();
  // Store: the new 1 / z and key where `in`, the old elsewhere.
  auto write = [&](std::size_t q, __m128 in, __m128 iz, __m128 zold) {
    _mm_storeu_ps(zbuf + q, _mm_or_ps(_mm_and_ps(in, iz), _mm_andnot_ps(in, zold)));
    const __m128i m = _mm_castps_si128(in);
    __m128i* kp = reinterpret_cast<__m128i*>(kbuf + q);
    _mm_storeu_si128(kp, _mm_or_si128(_mm_and_si128(m, kv), _mm_andnot_si128(m, _mm_loadu_si128(kp))));
  };
  if (u1 - u0 < 4) {
    // One group wide (most triangles): x and the lanes are the same on every row, so e * x is too.
    const __m128 lanes = _mm_load_ps(reinterpret_cast<const float*>(kTo[u1 - u0]));
    const __m128 x = _mm_loadu_ps(xn + u0);
    const __m128 a0 = _mm_mul_ps(e0x, x), a1 = _mm_mul_ps(e1x, x), a2 = _mm_mul_ps(e2x, x), az = _mm_mul_ps(zx, x);
    std::size_t q = static_cast<std::size_t>(v0) * row_stride + static_cast<std::size_t>(u0);
    for (int v = v0; v <= v1; ++v, q += row_stride) {
      const __m128 y = _mm_set1_ps(yn[v]);
      const __m128 f0 = _mm_add_ps(a0, _mm_add_ps(_mm_mul_ps(e0y, y), e0z));
      const __m128 f1 = _mm_add_ps(a1, _mm_add_ps(_mm_mul_ps(e1y, y), e1z));
      const __m128 f2 = _mm_add_ps(a2, _mm_add_ps(_mm_mul_ps(e2y, y), e2z));
      const __m128 cover = _mm_and_ps(_mm_and_ps(_mm_cmpge_ps(f0, zero), _mm_cmpge_ps(f1, zero)),
                                      _mm_and_ps(_mm_cmpge_ps(f2, zero), lanes));
      const __m128 iz = _mm_add_ps(az, _mm_add_ps(_mm_mul_ps(zy, y), zz));
      const __m128 zold = _mm_loadu_ps(zbuf + q);
      const __m128 in = _mm_and_ps(cover, _mm_cmpgt_ps(iz, zold));
      any = _mm_or_ps(any, in);
      write(q, in, iz, zold);
    }
    return _mm_movemask_ps(any) != 0;
  }
  const __m128 all = _mm_castsi128_ps(_mm_set1_epi32(-1));
  const __m128 last = _mm_load_ps(reinterpret_cast<const float*>(kTo[(u1 - u0) & 3]));
  for (int v = v0; v <= v1; ++v) {
    const __m128 y = _mm_set1_ps(yn[v]);
    const __m128 r0 = _mm_add_ps(_mm_mul_ps(e0y, y), e0z);
    const __m128 r1 = _mm_add_ps(_mm_mul_ps(e1y, y), e1z);
    const __m128 r2 = _mm_add_ps(_mm_mul_ps(e2y, y), e2z);
    const __m128 rz = _mm_add_ps(_mm_mul_ps(zy, y), zz);
    const std::size_t row = static_cast<std::size_t>(v) * row_stride;
    for (int u = u0; u <= u1; u += 4) {
      const __m128 x = _mm_loadu_ps(xn + u);
      const __m128 lanes = u1 - u < 4 ? last : all;
      const __m128 f0 = _mm_add_ps(_mm_mul_ps(e0x, x), r0);
      const __m128 f1 = _mm_add_ps(_mm_mul_ps(e1x, x), r1);
      const __m128 f2 = _mm_add_ps(_mm_mul_ps(e2x, x), r2);
      const __m128 cover = _mm_and_ps(_mm_and_ps(_mm_cmpge_ps(f0, zero), _mm_cmpge_ps(f1, zero)),
                                      _mm_and_ps(_mm_cmpge_ps(f2, zero), lanes));
      const std::size_t q = row + static_cast<std::size_t>(u);
      const __m128 iz = _mm_add_ps(_mm_mul_ps(zx, x), rz);
      const __m128 zold = _mm_loadu_ps(zbuf + q);
      const __m128 in = _mm_and_ps(cover, _mm_cmpgt_ps(iz, zold));
      any = _mm_or_ps(any, in);
      write(q, in, iz, zold);
    }
  }
  return _mm_movemask_ps(any) != 0;
#else
  bool any = false;
  for (int v = v0; v <= v1; ++v) {
    const float y = yn[v];
    const float r0 = t.e[0][1] * y + t.e[0][2], r1 = t.e[1][1] * y + t.e[1][2], r2 = t.e[2][1] * y + t.e[2][2];
    const float rz = t.pz[1] * y + t.pz[2];
    float* zrow = zbuf + static_cast<std::size_t>(v) * row_stride;
    uint32_t* krow = kbuf + static_cast<std::size_t>(v) * row_stride;
    for (int u = u0; u <= u1; ++u) {
      const float x = xn[u];
      const float f0 = t.e[0][0] * x + r0, f1 = t.e[1][0] * x + r1, f2 = t.e[2][0] * x + r2;
      const float iz = t.pz[0] * x + rz;
      if ((f0 >= 0.0f) & (f1 >= 0.0f) & (f2 >= 0.0f) & (iz > zrow[u])) {
        zrow[u] = iz;
        krow[u] = key;
        any = true;
      }
    }
  }
  return any;
#endif
}

/// The chunk vertices [0, n) (n a multiple of 4; SoA x, y, z) in the optical frame, with 1 / z, pixel
/// coordinates and pixel-centre bounds in front of the near plane (see render()). The same arithmetic
/// for every vertex, so a vertex shared by two chunks lands on the same values in both. Not inlined:
/// render()'s triangle loop keeps more registers (~0.7 M fewer instructions per 640 x 480 frame).
__attribute__((noinline)) void transform_vertices(const float* wx, const float* wy, const float* wz, std::size_t n, const float R[9],
                               const float o[3], float fx, float fy, float cx, float cy, float u_max, float v_max,
                               CamVertices& out) {
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  const __m128 r00 = _mm_set1_ps(R[0]), r01 = _mm_set1_ps(R[1]), r02 = _mm_set1_ps(R[2]);
  const __m128 r10 = _mm_set1_ps(R[3]), r11 = _mm_set1_ps(R[4]), r12 = _mm_set1_ps(R[5]);
  const __m128 r20 = _mm_set1_ps(R[6]), r21 = _mm_set1_ps(R[7]), r22 = _mm_set1_ps(R[8]);
  const __m128 ox = _mm_set1_ps(o[0]), oy = _mm_set1_ps(o[1]), oz = _mm_set1_ps(o[2]);
  const __m128 near = _mm_set1_ps(kNearZ), one = _mm_set1_ps(1.0f);
  const __m128 fxv = _mm_set1_ps(fx), fyv = _mm_set1_ps(fy), cxv = _mm_set1_ps(cx), cyv = _mm_set1_ps(cy);
  const __m128 lo = _mm_set1_ps(-2.0f), uhi = _mm_set1_ps(u_max + 2.0f), vhi = _mm_set1_ps(v_max + 2.0f);
  const __m128 tol = _mm_set1_ps(kBoxTolerancePx);
  auto floor4 = [](__m128 x) {  // floor for |x| < 2^30
    const __m128i t = _mm_cvttps_epi32(x);
    return _mm_add_epi32(t, _mm_castps_si128(_mm_cmpgt_ps(_mm_cvtepi32_ps(t), x)));  // -1 where truncation rounded up
  };
  for (std::size_t k = 0; k < n; k += 4) {
    const __m128 X = _mm_sub_ps(_mm_load_ps(wx + k), ox);
    const __m128 Y = _mm_sub_ps(_mm_load_ps(wy + k), oy);
    const __m128 Z = _mm_sub_ps(_mm_load_ps(wz + k), oz);
    const __m128 px = _mm_add_ps(_mm_add_ps(_mm_mul_ps(r00, X), _mm_mul_ps(r01, Y)), _mm_mul_ps(r02, Z));
    const __m128 py = _mm_add_ps(_mm_add_ps(_mm_mul_ps(r10, X), _mm_mul_ps(r11, Y)), _mm_mul_ps(r12, Z));
    const __m128 pz = _mm_add_ps(_mm_add_ps(_mm_mul_ps(r20, X), _mm_mul_ps(r21, Y)), _mm_mul_ps(r22, Z));
    const __m128 front = _mm_cmpgt_ps(pz, near);
    const __m128 iz = _mm_and_ps(front, _mm_div_ps(one, _mm_or_ps(_mm_and_ps(front, pz), _mm_andnot_ps(front, one))));
    const __m128 u = _mm_and_ps(front, _mm_add_ps(_mm_mul_ps(_mm_mul_ps(fxv, px), iz), cxv));
    const __m128 v = _mm_and_ps(front, _mm_add_ps(_mm_mul_ps(_mm_mul_ps(fyv, py), iz), cyv));
    const __m128 uc = _mm_min_ps(_mm_max_ps(u, lo), uhi), vc = _mm_min_ps(_mm_max_ps(v, lo), vhi);
    _mm_store_ps(out.x.data() + k, px);
    _mm_store_ps(out.y.data() + k, py);
    _mm_store_ps(out.z.data() + k, pz);
    _mm_store_ps(out.iz.data() + k, iz);
    _mm_store_ps(out.u.data() + k, u);
    _mm_store_ps(out.v.data() + k, v);
    const __m128i ione = _mm_set1_epi32(1);
    const __m128i ulo = _mm_add_epi32(floor4(_mm_sub_ps(uc, tol)), ione), uhi4 = floor4(_mm_add_ps(uc, tol));
    const __m128i vlo = _mm_add_epi32(floor4(_mm_sub_ps(vc, tol)), ione), vhi4 = floor4(_mm_add_ps(vc, tol));
    _mm_store_si128(reinterpret_cast<__m128i*>(out.u_lo.data() + k), ulo);
    _mm_store_si128(reinterpret_cast<__m128i*>(out.u_hi.data() + k), uhi4);
    _mm_store_si128(reinterpret_cast<__m128i*>(out.v_lo.data() + k), vlo);
    _mm_store_si128(reinterpret_cast<__m128i*>(out.v_hi.data() + k), vhi4);
    // Packed: (u_lo 0..3, -u_hi 0..3) and (v_lo 0..3, -v_hi 0..3), interleaved to 4 per vertex.
    const __m128i zero = _mm_setzero_si128();
    const __m128i U = _mm_packs_epi32(ulo, _mm_sub_epi32(zero, uhi4)), V = _mm_packs_epi32(vlo, _mm_sub_epi32(zero, vhi4));
    const __m128i L = _mm_unpacklo_epi16(U, V), Hh = _mm_unpackhi_epi16(U, V);  // (u_lo, v_lo) and (-u_hi, -v_hi) pairs
    _mm_store_si128(reinterpret_cast<__m128i*>(out.box.data() + 4 * k), _mm_unpacklo_epi32(L, Hh));
    _mm_store_si128(reinterpret_cast<__m128i*>(out.box.data() + 4 * k + 8), _mm_unpackhi_epi32(L, Hh));
  }
#else
  for (std::size_t k = 0; k < n; ++k) {
    const float X = wx[k] - o[0], Y = wy[k] - o[1], Z = wz[k] - o[2];
    const float px = (R[0] * X + R[1] * Y) + R[2] * Z;
    const float py = (R[3] * X + R[4] * Y) + R[5] * Z;
    const float pz = (R[6] * X + R[7] * Y) + R[8] * Z;
    const bool front = pz > kNearZ;
    const float iz = front ? 1.0f / pz : 0.0f;
    const float u = front ? fx * px * iz + cx : 0.0f, v = front ? fy * py * iz + cy : 0.0f;
    const float uc = std::min(std::max(u, -2.0f), u_max + 2.0f), vc = std::min(std::max(v, -2.0f), v_max + 2.0f);
    out.x[k] = px;
    out.y[k] = py;
    out.z[k] = pz;
    out.iz[k] = iz;
    out.u[k] = u;
    out.v[k] = v;
    out.u_lo[k] = floor_small(uc - kBoxTolerancePx) + 1;
    out.u_hi[k] = floor_small(uc + kBoxTolerancePx);
    out.v_lo[k] = floor_small(vc - kBoxTolerancePx) + 1;
    out.v_hi[k] = floor_small(vc + kBoxTolerancePx);
  }
#endif
}

}  // namespace

void TriangleRaster::set_object(uint32_t object, const std::vector<Eigen::Vector3f>& vertices,
                                const std::vector<std::array<uint32_t, 3>>& triangles, bool closed,
                                const std::vector<StandIn>& stand_ins) {
  if (object >= 0x80000000u) throw std::invalid_argument("TriangleRaster::set_object: object id must be < 2^31");
  auto check_indices = [](const std::vector<Eigen::Vector3f>& v, const std::vector<std::array<uint32_t, 3>>& t) {
    for (const auto& tri : t) {
      if (tri[0] >= v.size() || tri[1] >= v.size() || tri[2] >= v.size())
        throw std::invalid_argument("TriangleRaster::set_object: a vertex index is out of range");
    }
  };
  check_indices(vertices, triangles);
  // Which stand-in replaces each triangle (0: none).
  std::vector<uint32_t> owner(triangles.size(), 0);
  for (std::size_t k = 0; k < stand_ins.size(); ++k) {
    const StandIn& st = stand_ins[k];
    check_indices(st.vertices, st.triangles);
    if (!std::isfinite(st.error_m) || st.error_m < 0.0f)
      throw std::invalid_argument("TriangleRaster::set_object: a stand-in's error_m must be finite and >= 0, got " +
                                  std::to_string(st.error_m));
    auto claim = [&](uint32_t t) {
      if (t >= triangles.size())
        throw std::invalid_argument("TriangleRaster::set_object: a stand-in replaces triangle " + std::to_string(t) +
                                    " of an object of " + std::to_string(triangles.size()));
      if (owner[t] != 0) throw std::invalid_argument("TriangleRaster::set_object: two stand-ins replace triangle " + std::to_string(t));
      owner[t] = static_cast<uint32_t>(k + 1);
    };
    if (st.replaces.empty()) {
      for (uint32_t t = 0; t < triangles.size(); ++t) claim(t);
    } else {
      for (uint32_t t : st.replaces) claim(t);
    }
  }
  Object o;
  // parts[0]: the triangles no stand-in replaces; parts[k]: stand-in k - 1's (in the object's order).
  std::vector<std::vector<uint32_t>> parts(stand_ins.size() + 1);
  for (uint32_t t = 0; t < triangles.size(); ++t) parts[owner[t]].push_back(t);
  if (!parts[0].empty()) {
    Object::Group g;
    g.own = chunked(vertices, triangles, parts[0], closed);
    o.groups.push_back(std::move(g));
  }
  for (std::size_t k = 0; k < stand_ins.size(); ++k) {
    const StandIn& st = stand_ins[k];
    const std::vector<uint32_t>& part = parts[k + 1];
    Object::Group g;
    g.own = chunked(vertices, triangles, part, closed);
    if (!part.empty()) {
      std::vector<uint32_t> every(st.triangles.size());
      std::iota(every.begin(), every.end(), 0u);
      g.stand_in = chunked(st.vertices, st.triangles, every, st.closed);
    }
    g.error_m = st.error_m;
    g.index = static_cast<uint32_t>(k + 1);
    o.groups.push_back(std::move(g));
  }
  if (objects_.size() <= object) objects_.resize(static_cast<std::size_t>(object) + 1);
  committed_ = false;
  objects_[object] = std::move(o);
}

TriangleRaster::Chunked TriangleRaster::chunked(const std::vector<Eigen::Vector3f>& vertices,
                                                const std::vector<std::array<uint32_t, 3>>& all,
                                                const std::vector<uint32_t>& subset, bool closed) {
  Chunked o;
  auto triangle = [&](std::size_t k) -> const std::array<uint32_t, 3>& { return all[subset[k]]; };
  const std::size_t n = subset.size();
  if (n > 0) {
    std::vector<Eigen::Vector3f> centroid(n);
    for (std::size_t k = 0; k < n; ++k) {
      const auto& t = triangle(k);
      centroid[k] = (vertices[t[0]] + vertices[t[1]] + vertices[t[2]]) / 3.0f;
    }
    std::vector<uint32_t> index(n);
    std::iota(index.begin(), index.end(), 0u);
    std::vector<int32_t> local(vertices.size(), -1);
    // Median splits along the widest axis of the centroids until a range fits one chunk.
    struct Range {
      std::size_t begin, end;
    };
    std::vector<Range> stack{{0, n}};
    while (!stack.empty()) {
      const Range r = stack.back();
      stack.pop_back();
      if (r.end - r.begin > kChunkTriangles) {
        Eigen::Vector3f lo = centroid[index[r.begin]], hi = lo;
        for (std::size_t k = r.begin; k < r.end; ++k) {
          lo = lo.cwiseMin(centroid[index[k]]);
          hi = hi.cwiseMax(centroid[index[k]]);
        }
        Eigen::Index axis = 0;
        (hi - lo).maxCoeff(&axis);
        const std::size_t mid = r.begin + (r.end - r.begin) / 2;
        std::nth_element(index.begin() + static_cast<std::ptrdiff_t>(r.begin), index.begin() + static_cast<std::ptrdiff_t>(mid),
                         index.begin() + static_cast<std::ptrdiff_t>(r.end), [&](uint32_t a, uint32_t b) {
                           const float ca = centroid[a][axis], cb = centroid[b][axis];
                           return ca < cb || (ca == cb && a < b);
                         });
        stack.push_back({mid, r.end});
        stack.push_back({r.begin, mid});
        continue;
      }
      Chunk c;
      c.cull_back_faces = closed;
      c.vertex_begin = static_cast<uint32_t>(o.vertices.size());
      c.key_begin = static_cast<uint32_t>(o.triangles.size());
      std::sort(index.begin() + static_cast<std::ptrdiff_t>(r.begin), index.begin() + static_cast<std::ptrdiff_t>(r.end));
      for (std::size_t k = r.begin; k < r.end; ++k) {
        const auto& t = triangle(index[k]);
        std::array<uint16_t, 3> corner{};
        for (std::size_t j = 0; j < 3; ++j) {
          int32_t& l = local[t[j]];
          if (l < 0) {
            l = static_cast<int32_t>(o.vertices.size() - c.vertex_begin);
            o.vertices.push_back(vertices[t[j]]);
          }
          corner[j] = static_cast<uint16_t>(l);
        }
        o.corners.push_back(corner);
        o.triangles.push_back(subset[index[k]]);
      }
      c.vertex_count = static_cast<uint32_t>(o.vertices.size()) - c.vertex_begin;
      c.key_count = static_cast<uint32_t>(o.triangles.size()) - c.key_begin;
      c.lo = c.hi = o.vertices[c.vertex_begin];
      for (uint32_t k = c.vertex_begin; k < c.vertex_begin + c.vertex_count; ++k) {
        c.lo = c.lo.cwiseMin(o.vertices[k]);
        c.hi = c.hi.cwiseMax(o.vertices[k]);
      }
      for (std::size_t k = r.begin; k < r.end; ++k) {
        for (uint32_t vi : triangle(index[k])) local[vi] = -1;
      }
      o.chunks.push_back(c);
    }
  }
  return o;
}

void TriangleRaster::commit() {
  committed_ = true;
  chunks_.clear();
  vx_.clear();
  vy_.clear();
  vz_.clear();
  corners_.clear();
  slots_.clear();
  max_chunk_vertices_ = 0;
  lods_.assign(1, Lod{});
  // A group's chunks and keys appended, tagged with its lods_ entry and whether they are a stand-in's.
  auto append = [&](const Chunked& o, uint32_t id, uint32_t lod, uint32_t stand_in) {
    const auto kbase = static_cast<uint32_t>(slots_.size());
    for (Chunk c : o.chunks) {
      const auto padded = (c.vertex_count + 3u) & ~3u;
      const auto vbase = static_cast<uint32_t>(vx_.size());
      for (uint32_t k = 0; k < padded; ++k) {
        const Eigen::Vector3f& p = o.vertices[c.vertex_begin + std::min(k, c.vertex_count - 1)];
        vx_.push_back(p.x());
        vy_.push_back(p.y());
        vz_.push_back(p.z());
      }
      c.vertex_begin = vbase;
      c.key_begin += kbase;
      c.lod = lod;
      c.stand_in = stand_in != 0;
      max_chunk_vertices_ = std::max(max_chunk_vertices_, padded);
      chunks_.push_back(c);
    }
    corners_.insert(corners_.end(), o.corners.begin(), o.corners.end());
    for (uint32_t t : o.triangles) slots_.push_back(Slot{id, t, stand_in});
  };
  for (std::size_t id = 0; id < objects_.size(); ++id) {
    const auto oid = static_cast<uint32_t>(id);
    for (const Object::Group& g : objects_[id].groups) {
      if (g.stand_in.chunks.empty() || g.own.chunks.empty()) {  // nothing to stand in for, or no stand-in
        append(g.own, oid, 0, 0);
        continue;
      }
      Lod l;
      l.lo = g.own.chunks.front().lo;
      l.hi = g.own.chunks.front().hi;
      for (const Chunk& c : g.own.chunks) {
        l.lo = l.lo.cwiseMin(c.lo);
        l.hi = l.hi.cwiseMax(c.hi);
      }
      l.error_m = g.error_m;
      const auto lod = static_cast<uint32_t>(lods_.size());
      lods_.push_back(l);
      append(g.own, oid, lod, 0);
      append(g.stand_in, oid, lod, g.index);
    }
  }
}

bool TriangleRaster::render(const PinholeView& view, float max_range_m, uint32_t* keys) const {
  const int W = view.width, H = view.height;
  if (W < 1 || H < 1 || !committed_) return false;
  const int S = (W + 6) & ~3;  // padded row stride: a multiple of 4, at least W + 3
  const auto Sz = static_cast<std::size_t>(S);
  const int TW = (W + kTile - 1) / kTile, TH = (H + kTile - 1) / kTile;
  const int TS = TW + 3;  // tile row stride (padded: a 4-tile load from any tile stays inside)
  const auto TSz = static_cast<std::size_t>(TS);
  Scratch& s = scratch();
  // 1 / z = 0 (nothing yet) and kNoKey (4 at a time: the size is a multiple of 4).
  s.zbuf.resize(Sz * static_cast<std::size_t>(H));
  s.kbuf.resize(s.zbuf.size());
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  {
    const __m128i none = _mm_set1_epi32(static_cast<int>(kNoKey));
    for (std::size_t q = 0; q < s.zbuf.size(); q += 4) {
      _mm_storeu_ps(s.zbuf.data() + q, _mm_setzero_ps());
      _mm_storeu_si128(reinterpret_cast<__m128i*>(s.kbuf.data() + q), none);
    }
  }
#else
  std::fill(s.zbuf.begin(), s.zbuf.end(), 0.0f);
  std::fill(s.kbuf.begin(), s.kbuf.end(), kNoKey);
#endif
  s.tile_far.assign(TSz * static_cast<std::size_t>(TH), 0.0f);
  s.tile_dirty.assign(s.tile_far.size(), 0);
  s.cam.resize(max_chunk_vertices_);
  float Rf[9], of[3];
  for (int r = 0; r < 3; ++r) {
    of[r] = static_cast<float>(view.origin_world[r]);
    for (int c = 0; c < 3; ++c) Rf[3 * r + c] = static_cast<float>(view.R_world_optical(c, r));  // world -> optical
  }
  s.xn.resize(Sz);
  s.yn.resize(static_cast<std::size_t>(H));
  for (int u = 0; u < S; ++u) s.xn[static_cast<std::size_t>(u)] = static_cast<float>((u - view.cx_px) / view.fx_px);
  for (int v = 0; v < H; ++v) s.yn[static_cast<std::size_t>(v)] = static_cast<float>((v - view.cy_px) / view.fy_px);
  const float fx = static_cast<float>(view.fx_px), fy = static_cast<float>(view.fy_px);
  const float cx = static_cast<float>(view.cx_px), cy = static_cast<float>(view.cy_px);
  const float u_last = static_cast<float>(W - 1), v_last = static_cast<float>(H - 1);
  // The frustum of the pixel centres, one pixel wider.
  const float x_lo = static_cast<float>((-1.0 - view.cx_px) / view.fx_px);
  const float x_hi = static_cast<float>((W - view.cx_px) / view.fx_px);
  const float y_lo = static_cast<float>((-1.0 - view.cy_px) / view.fy_px);
  const float y_hi = static_cast<float>((H - view.cy_px) / view.fy_px);
  const Eigen::Matrix3f R = view.R_world_optical.transpose().cast<float>();  // world -> optical
  const Eigen::Vector3f o = view.origin_world.cast<float>();
  const float* xn = s.xn.data();
  const float* yn = s.yn.data();
  float* zbuf = s.zbuf.data();
  uint32_t* kbuf = s.kbuf.data();
  const std::size_t row_stride = Sz;
  float* tile_far = s.tile_far.data();
  uint8_t* tile_dirty = s.tile_dirty.data();

#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  const bool box16 = W < kBox16Max && H < kBox16Max;
  const __m128i box_clamp = _mm_setr_epi16(0, 0, static_cast<int16_t>(1 - W), static_cast<int16_t>(1 - H), 0, 0, 0, 0);
#endif

  // ---- where this view sees the triangles a stand-in replaces from far enough to draw the stand-in
  s.far.assign(lods_.size(), 0);
  {
    const double f = std::max(view.fx_px, view.fy_px);
    for (std::size_t g = 1; g < lods_.size(); ++g) {
      const Lod& l = lods_[g];
      const Eigen::Vector3d gap = (l.lo.cast<double>() - view.origin_world).cwiseMax(view.origin_world - l.hi.cast<double>()).cwiseMax(0.0);
      s.far[g] = static_cast<double>(l.error_m) * f <= static_cast<double>(kStandInTolerancePx) * gap.norm() ? 1 : 0;
    }
  }
  const uint8_t* lod_far = s.far.data();
  // A chunk of an object with a stand-in is drawn where the view is near, a stand-in's where it is far.
  auto drawn = [lod_far](const Chunk& c) { return c.lod == 0 || (lod_far[c.lod] != 0) == c.stand_in; };

  // ---- frustum culling; visible chunks near to far (by their box's nearest optical z)
  s.order.clear();
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  // 4 corners per lane set (x from lo, hi, lo, hi; y from lo, lo, hi, hi; z from lo, then hi), with
  // the scalar code's arithmetic: p = R (w - o) row by row as ((R_i0 X + R_i1 Y) + R_i2 Z). The box's
  // pixel bounds as well (for the coarse occlusion test below; used only where it is in front).
  s.chunk_px.resize(chunks_.size());
  {
    const __m128 r00 = _mm_set1_ps(R(0, 0)), r01 = _mm_set1_ps(R(0, 1)), r02 = _mm_set1_ps(R(0, 2));
    const __m128 r10 = _mm_set1_ps(R(1, 0)), r11 = _mm_set1_ps(R(1, 1)), r12 = _mm_set1_ps(R(1, 2));
    const __m128 r20 = _mm_set1_ps(R(2, 0)), r21 = _mm_set1_ps(R(2, 1)), r22 = _mm_set1_ps(R(2, 2));
    const __m128 xlo = _mm_set1_ps(x_lo), xhi = _mm_set1_ps(x_hi), ylo = _mm_set1_ps(y_lo), yhi = _mm_set1_ps(y_hi);
    const __m128 near = _mm_set1_ps(kNearZ), one = _mm_set1_ps(1.0f);
    const __m128 fxv = _mm_set1_ps(fx), fyv = _mm_set1_ps(fy), cxv = _mm_set1_ps(cx), cyv = _mm_set1_ps(cy);
    auto hmin = [](__m128 m) {
      m = _mm_min_ps(m, _mm_shuffle_ps(m, m, _MM_SHUFFLE(1, 0, 3, 2)));
      return _mm_cvtss_f32(_mm_min_ps(m, _mm_shuffle_ps(m, m, _MM_SHUFFLE(2, 3, 0, 1))));
    };
    auto hmax = [](__m128 m) {
      m = _mm_max_ps(m, _mm_shuffle_ps(m, m, _MM_SHUFFLE(1, 0, 3, 2)));
      return _mm_cvtss_f32(_mm_max_ps(m, _mm_shuffle_ps(m, m, _MM_SHUFFLE(2, 3, 0, 1))));
    };
    for (std::size_t ci = 0; ci < chunks_.size(); ++ci) {
      const Chunk& c = chunks_[ci];
      if (!drawn(c)) continue;
      const __m128 X = _mm_sub_ps(_mm_setr_ps(c.lo.x(), c.hi.x(), c.lo.x(), c.hi.x()), _mm_set1_ps(o.x()));
      const __m128 Y = _mm_sub_ps(_mm_setr_ps(c.lo.y(), c.lo.y(), c.hi.y(), c.hi.y()), _mm_set1_ps(o.y()));
      const __m128 Z0 = _mm_set1_ps(c.lo.z() - o.z()), Z1 = _mm_set1_ps(c.hi.z() - o.z());
      const __m128 px_xy = _mm_add_ps(_mm_mul_ps(r00, X), _mm_mul_ps(r01, Y));
      const __m128 py_xy = _mm_add_ps(_mm_mul_ps(r10, X), _mm_mul_ps(r11, Y));
      const __m128 pz_xy = _mm_add_ps(_mm_mul_ps(r20, X), _mm_mul_ps(r21, Y));
      const __m128 px0 = _mm_add_ps(px_xy, _mm_mul_ps(r02, Z0)), px1 = _mm_add_ps(px_xy, _mm_mul_ps(r02, Z1));
      const __m128 py0 = _mm_add_ps(py_xy, _mm_mul_ps(r12, Z0)), py1 = _mm_add_ps(py_xy, _mm_mul_ps(r12, Z1));
      const __m128 pz0 = _mm_add_ps(pz_xy, _mm_mul_ps(r22, Z0)), pz1 = _mm_add_ps(pz_xy, _mm_mul_ps(r22, Z1));
      // Outside a plane: all 8 corners beyond it (both halves' 4 bits set).
      auto all8 = [](__m128 m0, __m128 m1) { return (_mm_movemask_ps(m0) & _mm_movemask_ps(m1)) == 15; };
      if (all8(_mm_cmple_ps(pz0, near), _mm_cmple_ps(pz1, near)) ||
          all8(_mm_cmplt_ps(px0, _mm_mul_ps(xlo, pz0)), _mm_cmplt_ps(px1, _mm_mul_ps(xlo, pz1))) ||
          all8(_mm_cmpgt_ps(px0, _mm_mul_ps(xhi, pz0)), _mm_cmpgt_ps(px1, _mm_mul_ps(xhi, pz1))) ||
          all8(_mm_cmplt_ps(py0, _mm_mul_ps(ylo, pz0)), _mm_cmplt_ps(py1, _mm_mul_ps(ylo, pz1))) ||
          all8(_mm_cmpgt_ps(py0, _mm_mul_ps(yhi, pz0)), _mm_cmpgt_ps(py1, _mm_mul_ps(yhi, pz1))))
        continue;
      const float z_min = hmin(_mm_min_ps(pz0, pz1));
      if (z_min > max_range_m) continue;
      s.order.emplace_back(z_min, static_cast<uint32_t>(ci));
      if (z_min > kNearZ) {
        const __m128 iz0 = _mm_div_ps(one, pz0), iz1 = _mm_div_ps(one, pz1);
        const __m128 u0 = _mm_add_ps(_mm_mul_ps(_mm_mul_ps(fxv, px0), iz0), cxv);
        const __m128 u1 = _mm_add_ps(_mm_mul_ps(_mm_mul_ps(fxv, px1), iz1), cxv);
        const __m128 v0 = _mm_add_ps(_mm_mul_ps(_mm_mul_ps(fyv, py0), iz0), cyv);
        const __m128 v1 = _mm_add_ps(_mm_mul_ps(_mm_mul_ps(fyv, py1), iz1), cyv);
        s.chunk_px[ci] = {hmin(_mm_min_ps(u0, u1)), hmax(_mm_max_ps(u0, u1)), hmin(_mm_min_ps(v0, v1)),
                          hmax(_mm_max_ps(v0, v1))};
      }
    }
  }
#else
  for (std::size_t ci = 0; ci < chunks_.size(); ++ci) {
    const Chunk& c = chunks_[ci];
    if (!drawn(c)) continue;
    int out_near = 0, out_l = 0, out_r = 0, out_t = 0, out_b = 0;
    float z_min = std::numeric_limits<float>::infinity();
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3f w((k & 1) != 0 ? c.hi.x() : c.lo.x(), (k & 2) != 0 ? c.hi.y() : c.lo.y(),
                              (k & 4) != 0 ? c.hi.z() : c.lo.z());
      const Eigen::Vector3f p = R * (w - o);
      z_min = std::min(z_min, p.z());
      out_near += p.z() <= kNearZ;
      out_l += p.x() < x_lo * p.z();
      out_r += p.x() > x_hi * p.z();
      out_t += p.y() < y_lo * p.z();
      out_b += p.y() > y_hi * p.z();
    }
    if (out_near == 8 || out_l == 8 || out_r == 8 || out_t == 8 || out_b == 8) continue;
    if (z_min > max_range_m) continue;
    s.order.emplace_back(z_min, static_cast<uint32_t>(ci));
  }
#endif
  std::sort(s.order.begin(), s.order.end());

  // Tile (tx, ty)'s far bound, recomputed (it was written since). A tile is one group of 4 pixels
  // wide: the least of its rows' groups, then of the 4 lanes.
  auto refresh = [&](std::size_t t, int tx, int ty) {
    const int u0 = tx * kTile, u1 = std::min(W, u0 + kTile);
    const int v0 = ty * kTile, v1 = std::min(H, v0 + kTile);
    tile_dirty[t] = 0;
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
    if (u1 - u0 == kTile) {
      const float* q = zbuf + static_cast<std::size_t>(v0) * row_stride + static_cast<std::size_t>(u0);
      __m128 m = _mm_loadu_ps(q);
      for (int v = v0 + 1; v < v1; ++v) {
        q += row_stride;
        m = _mm_min_ps(m, _mm_loadu_ps(q));
      }
      m = _mm_min_ps(m, _mm_shuffle_ps(m, m, _MM_SHUFFLE(1, 0, 3, 2)));
      m = _mm_min_ps(m, _mm_shuffle_ps(m, m, _MM_SHUFFLE(2, 3, 0, 1)));
      tile_far[t] = _mm_cvtss_f32(m);
      return;
    }
#endif
    float m = std::numeric_limits<float>::infinity();
    for (int v = v0; v < v1; ++v) {
      const float* row = zbuf + static_cast<std::size_t>(v) * row_stride;
      for (int u = u0; u < u1; ++u) m = std::min(m, row[u]);
    }
    tile_far[t] = m;
  };
  // Whether every tile of [tx0, tx1] x [ty0, ty1] is nearer than 1 / z = iz (4 tiles per compare).
  // Not inlined: inlined, its loops take registers from the triangle loop (~7 M more instructions
  // per 640 x 480 frame: spills around every call).
  auto hidden = [&](int tx0, int tx1, int ty0, int ty1, float iz) __attribute__((noinline)) {
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
    const __m128 t = _mm_set1_ps(iz);
    for (int ty = ty0; ty <= ty1; ++ty) {
      const std::size_t row = static_cast<std::size_t>(ty) * TSz;
      for (int tx = tx0; tx <= tx1; tx += 4) {
        const int n = std::min(tx1 - tx + 1, 4);
        // The dirty flags of the (up to) 4 tiles in one word: refresh those first.
        uint32_t dirty, mask;
        std::memcpy(&dirty, tile_dirty + row + static_cast<std::size_t>(tx), sizeof dirty);
        std::memcpy(&mask, kTileFlags[n - 1], sizeof mask);
        if ((dirty & mask) != 0) {
          for (int k = 0; k < n; ++k) {
            const std::size_t ti = row + static_cast<std::size_t>(tx + k);
            if (tile_dirty[ti] != 0) refresh(ti, tx + k, ty);
          }
        }
        const int want = (1 << n) - 1;
        if ((_mm_movemask_ps(_mm_cmpgt_ps(_mm_loadu_ps(tile_far + row + static_cast<std::size_t>(tx)), t)) & want) != want)
          return false;
      }
    }
#else
    for (int ty = ty0; ty <= ty1; ++ty) {
      const std::size_t row = static_cast<std::size_t>(ty) * TSz;
      for (int tx = tx0; tx <= tx1; ++tx) {
        const std::size_t ti = row + static_cast<std::size_t>(tx);
        if (tile_dirty[ti] != 0) refresh(ti, tx, ty);
        if (!(tile_far[ti] > iz)) return false;
      }
    }
#endif
    return true;
  };

  for (const auto& [z_near, ci] : s.order) {
    const Chunk& c = chunks_[ci];
    // ---- coarse occlusion: skip the chunk where every tile under its box is nearer than the box
    if (z_near > kNearZ) {
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
      const auto [u_min, u_max, v_min, v_max] = s.chunk_px[ci];
#else
      float u_min = std::numeric_limits<float>::infinity(), u_max = -u_min, v_min = u_min, v_max = -u_min;
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3f w((k & 1) != 0 ? c.hi.x() : c.lo.x(), (k & 2) != 0 ? c.hi.y() : c.lo.y(),
                                (k & 4) != 0 ? c.hi.z() : c.lo.z());
        const Eigen::Vector3f p = R * (w - o);
        const float iz = 1.0f / p.z();
        u_min = std::min(u_min, fx * p.x() * iz + cx);
        u_max = std::max(u_max, fx * p.x() * iz + cx);
        v_min = std::min(v_min, fy * p.y() * iz + cy);
        v_max = std::max(v_max, fy * p.y() * iz + cy);
      }
#endif
      const int tx0 = static_cast<int>(std::clamp(u_min - 1.0f, 0.0f, u_last)) / kTile;
      const int tx1 = static_cast<int>(std::clamp(u_max + 1.0f, 0.0f, u_last)) / kTile;
      const int ty0 = static_cast<int>(std::clamp(v_min - 1.0f, 0.0f, v_last)) / kTile;
      const int ty1 = static_cast<int>(std::clamp(v_max + 1.0f, 0.0f, v_last)) / kTile;
      const float chunk_iz = 1.0f / z_near;  // the box's nearest point
      if (hidden(tx0, tx1, ty0, ty1, chunk_iz)) continue;
    }

    // ---- the chunk's vertices in the optical frame; where the whole box is in front of the near
    // plane also the pixel ranges each vertex's neighbourhood could need: the box of a triangle's
    // pixel centres is [max of ceil(u - tol), min of floor(u + tol)] over its corners, clamped.
    const bool all_front = z_near > kNearZ;
    CamVertices& cam = s.cam;
    transform_vertices(vx_.data() + c.vertex_begin, vy_.data() + c.vertex_begin, vz_.data() + c.vertex_begin,
                       (c.vertex_count + 3u) & ~3u, Rf, of, fx, fy, cx, cy, u_last, v_last, cam);
    const float* cx_ = cam.x.data();
    const float* cy_ = cam.y.data();
    const float* cz_ = cam.z.data();
    const float* ciz = cam.iz.data();
    const float* cu = cam.u.data();
    const float* cv = cam.v.data();
    const int32_t* ulo = cam.u_lo.data();
    const int32_t* uhi = cam.u_hi.data();
    const int32_t* vlo = cam.v_lo.data();
    const int32_t* vhi = cam.v_hi.data();
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
    const int16_t* box = cam.box.data();
#endif

    for (uint32_t t = 0; t < c.key_count; ++t) {
      const uint32_t key = c.key_begin + t;
      const std::array<uint16_t, 3>& corner = corners_[key];
      const uint16_t a = corner[0], b = corner[1], d = corner[2];
      int u0, u1, v0, v1;
      bool check_hidden = true;
      if (all_front) {
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
        if (box16) {
          // (u0, v0, -u1, -v1) at once; empty where u0 + (-u1) or v0 + (-v1) > 0.
          auto corner_box = [&](uint16_t k) { return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(box + 4 * k)); };
          const __m128i m = _mm_max_epi16(_mm_min_epi16(_mm_min_epi16(corner_box(a), corner_box(b)), corner_box(d)), box_clamp);
          const __m128i span = _mm_add_epi16(m, _mm_shufflelo_epi16(m, _MM_SHUFFLE(1, 0, 3, 2)));
          if ((_mm_movemask_epi8(_mm_cmpgt_epi16(span, _mm_setzero_si128())) & 0xf) != 0) continue;
          u0 = _mm_extract_epi16(m, 0);
          v0 = _mm_extract_epi16(m, 1);
          u1 = -static_cast<int16_t>(_mm_extract_epi16(m, 2));
          v1 = -static_cast<int16_t>(_mm_extract_epi16(m, 3));
        } else
#endif
        {
          u0 = std::max(std::min(std::min(ulo[a], ulo[b]), ulo[d]), 0);
          u1 = std::min(std::max(std::max(uhi[a], uhi[b]), uhi[d]), W - 1);
          v0 = std::max(std::min(std::min(vlo[a], vlo[b]), vlo[d]), 0);
          v1 = std::min(std::max(std::max(vhi[a], vhi[b]), vhi[d]), H - 1);
          if ((u0 > u1) | (v0 > v1)) continue;
        }
        if (c.cull_back_faces) {
          // Facing away: det(va, vb, vd) > 0, i.e. a positive signed area in pixel coordinates (fx, fy >
          // 0, all corners in front). Only where the area clearly exceeds the rounding of u and v.
          const float ab_u = cu[b] - cu[a], ab_v = cv[b] - cv[a], ad_u = cu[d] - cu[a], ad_v = cv[d] - cv[a];
          const float area = ab_u * ad_v - ad_u * ab_v;
          if (area > 1e-3f * (std::fabs(ab_u) + std::fabs(ab_v)) * (std::fabs(ad_u) + std::fabs(ad_v)) + 1e-4f) continue;
        }
      } else {
        const int in_front = (cz_[a] > kNearZ) + (cz_[b] > kNearZ) + (cz_[d] > kNearZ);
        if (in_front == 0) continue;
        float bu0, bu1, bv0, bv1;
        if (in_front == 3) {
          bu0 = std::min(std::min(cu[a], cu[b]), cu[d]);
          bu1 = std::max(std::max(cu[a], cu[b]), cu[d]);
          bv0 = std::min(std::min(cv[a], cv[b]), cv[d]);
          bv1 = std::max(std::max(cv[a], cv[b]), cv[d]);
        } else {
          // Crossing the near plane: the box of the part in front (the polygon clipped at z = near).
          check_hidden = false;
          const Eigen::Vector3d pa(cx_[a], cy_[a], cz_[a]), pb(cx_[b], cy_[b], cz_[b]), pd(cx_[d], cy_[d], cz_[d]);
          if (origin_distance_sq(pa, pb, pd) < kOriginClearance * kOriginClearance) return false;
          const uint16_t poly[3] = {a, b, d};
          bu0 = bv0 = std::numeric_limits<float>::infinity();
          bu1 = bv1 = -bu0;
          auto add = [&](float x, float y, float z) {
            const float uu = fx * x / z + cx, vv = fy * y / z + cy;
            bu0 = std::min(bu0, uu);
            bu1 = std::max(bu1, uu);
            bv0 = std::min(bv0, vv);
            bv1 = std::max(bv1, vv);
          };
          for (int k = 0; k < 3; ++k) {
            const uint16_t p = poly[k], q = poly[(k + 1) % 3];
            if (cz_[p] > kNearZ) add(cx_[p], cy_[p], cz_[p]);
            if ((cz_[p] > kNearZ) != (cz_[q] > kNearZ)) {
              const float f = (kNearZ - cz_[p]) / (cz_[q] - cz_[p]);
              add(cx_[p] + f * (cx_[q] - cx_[p]), cy_[p] + f * (cy_[q] - cy_[p]), kNearZ);
            }
          }
        }
        // The pixel centres inside the box (the edge functions decide; the box only has to cover).
        bu0 = std::max(bu0 - kBoxTolerancePx, 0.0f);
        bu1 = std::min(bu1 + kBoxTolerancePx, u_last);
        bv0 = std::max(bv0 - kBoxTolerancePx, 0.0f);
        bv1 = std::min(bv1 + kBoxTolerancePx, v_last);
        if (!(bu0 <= bu1 && bv0 <= bv1)) continue;
        u0 = ceil_non_negative(bu0);
        u1 = static_cast<int>(bu1);
        v0 = ceil_non_negative(bv0);
        v1 = static_cast<int>(bv1);
        if (u0 > u1 || v0 > v1) continue;
      }
      const int tx0 = u0 >> kTileShift, tx1 = u1 >> kTileShift, ty0 = v0 >> kTileShift, ty1 = v1 >> kTileShift;
      if (check_hidden) {
        // Hidden where every tile under the box is nearer than the triangle's nearest vertex.
        const float tri_iz = std::max(std::max(ciz[a], ciz[b]), ciz[d]);
        if (hidden(tx0, tx1, ty0, ty1, tri_iz)) continue;
      }

      TrianglePlanes planes;
      if (!setup_triangle(cx_, cy_, cz_, a, b, d, planes)) continue;
      if (scan_triangle(xn, yn, zbuf, kbuf, row_stride, u0, u1, v0, v1, planes, key)) {
        if (tx1 - tx0 < 4) {
          // One word per row: the flags of tiles tx0 .. tx1, ORed in.
          uint32_t flags;
          std::memcpy(&flags, kTileFlags[tx1 - tx0], sizeof flags);
          for (int ty = ty0; ty <= ty1; ++ty) {
            uint8_t* row = tile_dirty + static_cast<std::size_t>(ty) * TSz + static_cast<std::size_t>(tx0);
            uint32_t w;
            std::memcpy(&w, row, sizeof w);
            w |= flags;
            std::memcpy(row, &w, sizeof w);
          }
        } else {
          for (int ty = ty0; ty <= ty1; ++ty)
            std::memset(tile_dirty + static_cast<std::size_t>(ty) * TSz + static_cast<std::size_t>(tx0), 1,
                        static_cast<std::size_t>(tx1 - tx0 + 1));
        }
      }
    }
  }
  // Out, without the padding; beyond max range along the optical axis is beyond it along the ray too.
  const float min_iz = 1.0f / max_range_m;
  for (int v = 0; v < H; ++v) {
    const float* zrow = zbuf + static_cast<std::size_t>(v) * row_stride;
    const uint32_t* krow = kbuf + static_cast<std::size_t>(v) * row_stride;
    uint32_t* out = keys + static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
    int u = 0;
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
    const __m128 lo = _mm_set1_ps(min_iz);
    const __m128i none = _mm_set1_epi32(static_cast<int>(kNoKey));
    for (; u + 4 <= W; u += 4) {
      const __m128i far = _mm_castps_si128(_mm_cmplt_ps(_mm_loadu_ps(zrow + u), lo));
      const __m128i key = _mm_loadu_si128(reinterpret_cast<const __m128i*>(krow + u));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + u), _mm_or_si128(_mm_and_si128(far, none), _mm_andnot_si128(far, key)));
    }
#endif
    for (; u < W; ++u) out[u] = zrow[u] < min_iz ? kNoKey : krow[u];
  }
  return true;
}

bool TriangleRaster::render_parallel(const ParallelGrid& grid, int i0, int i1, int j0, int j1, float* heights) const {
  if (!committed_) return false;
  const auto w = static_cast<std::size_t>(std::max(i1 - i0, 0));
  const auto h = static_cast<std::size_t>(std::max(j1 - j0, 0));
  std::fill(heights, heights + w * h, -std::numeric_limits<float>::infinity());
  if (w == 0 || h == 0) return true;
  // Grid coordinates: line (i, j) at x = i, y = j; s = d . p (larger: hit first).
  const Eigen::Vector3d e1 = grid.e1.cast<double>() / static_cast<double>(grid.texel_m);
  const Eigen::Vector3d e2 = grid.e2.cast<double>() / static_cast<double>(grid.texel_m);
  const Eigen::Vector3d d = grid.d.cast<double>();
  const double x0 = static_cast<double>(grid.a0) / static_cast<double>(grid.texel_m) + 0.5;
  const double y0 = static_cast<double>(grid.b0) / static_cast<double>(grid.texel_m) + 0.5;
  const double x_lo = i0, x_hi = i1 - 1, y_lo = j0, y_hi = j1 - 1;
  std::vector<double> gx(max_chunk_vertices_), gy(max_chunk_vertices_), gs(max_chunk_vertices_);
  for (const Chunk& c : chunks_) {
    if (c.stand_in) continue;  // the objects' own triangles only
    double bx0 = std::numeric_limits<double>::infinity(), bx1 = -bx0, by0 = bx0, by1 = -bx0;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d p((k & 1) != 0 ? c.hi.x() : c.lo.x(), (k & 2) != 0 ? c.hi.y() : c.lo.y(),
                              (k & 4) != 0 ? c.hi.z() : c.lo.z());
      const double x = p.dot(e1) - x0, y = p.dot(e2) - y0;
      bx0 = std::min(bx0, x);
      bx1 = std::max(bx1, x);
      by0 = std::min(by0, y);
      by1 = std::max(by1, y);
    }
    if (bx1 < x_lo - 1.0 || bx0 > x_hi + 1.0 || by1 < y_lo - 1.0 || by0 > y_hi + 1.0) continue;
    for (uint32_t k = 0; k < c.vertex_count; ++k) {
      const std::size_t q = c.vertex_begin + k;
      const Eigen::Vector3d p(vx_[q], vy_[q], vz_[q]);
      gx[k] = p.dot(e1) - x0;
      gy[k] = p.dot(e2) - y0;
      gs[k] = p.dot(d);
    }
    for (uint32_t t = 0; t < c.key_count; ++t) {
      const std::array<uint16_t, 3>& corner = corners_[c.key_begin + t];
      const uint16_t a = corner[0], b = corner[1], e = corner[2];
      const double xa = gx[a], ya = gy[a], xb = gx[b], yb = gy[b], xe = gx[e], ye = gy[e];
      const double det = (xb - xa) * (ye - ya) - (xe - xa) * (yb - ya);
      if (!(std::fabs(det) > 0.0) || !std::isfinite(det)) continue;  // edge-on along d, degenerate or not finite
      const int u0 = std::max(i0, static_cast<int>(std::ceil(std::min(std::min(xa, xb), xe))));
      const int u1 = std::min(i1 - 1, static_cast<int>(std::floor(std::max(std::max(xa, xb), xe))));
      const int v0 = std::max(j0, static_cast<int>(std::ceil(std::min(std::min(ya, yb), ye))));
      const int v1 = std::min(j1 - 1, static_cast<int>(std::floor(std::max(std::max(ya, yb), ye))));
      if (u0 > u1 || v0 > v1) continue;
      // Edge functions E_pq(x, y) = (y_p - y_q) x + (x_q - x_p) y + (x_p y_q - x_q y_p): E_qp is
      // exactly -E_pq, so a line on a shared edge meets both triangles. Inside: sign * E >= 0.
      const double sign = det < 0.0 ? -1.0 : 1.0;
      const double A[3] = {sign * (yb - ye), sign * (ye - ya), sign * (ya - yb)};
      const double B[3] = {sign * (xe - xb), sign * (xa - xe), sign * (xb - xa)};
      const double C[3] = {sign * (xb * ye - xe * yb), sign * (xe * ya - xa * ye), sign * (xa * yb - xb * ya)};
      // s on the triangle's plane, clamped to its corners' range (no overshoot at the edges).
      const double sa = gs[a], sb = gs[b], se = gs[e];
      const double ds_dx = ((sb - sa) * (ye - ya) - (se - sa) * (yb - ya)) / det;
      const double ds_dy = ((xb - xa) * (se - sa) - (xe - xa) * (sb - sa)) / det;
      const double s_lo = std::min(std::min(sa, sb), se), s_hi = std::max(std::max(sa, sb), se);
      for (int v = v0; v <= v1; ++v) {
        const double y = v;
        const double r0 = B[0] * y + C[0], r1 = B[1] * y + C[1], r2 = B[2] * y + C[2];
        const double sr = sa + ds_dy * (y - ya);
        const std::size_t row = static_cast<std::size_t>(v - j0) * w;
        for (int u = u0; u <= u1; ++u) {
          const double x = u;
          if (A[0] * x + r0 >= 0.0 && A[1] * x + r1 >= 0.0 && A[2] * x + r2 >= 0.0) {
            const auto sv = static_cast<float>(std::clamp(sr + ds_dx * (x - xa), s_lo, s_hi));
            float& out = heights[row + static_cast<std::size_t>(u - i0)];
            out = std::max(out, sv);
          }
        }
      }
    }
  }
  return true;
}

}  // namespace cornfusion::sim
