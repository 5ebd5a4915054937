// Software z-buffer rasteriser (raster.hpp): chunked triangles, frustum and coarse-depth culling,
// exact per-pixel-centre coverage from homogeneous edge functions.
#include "cornfusion/sim/raster.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>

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
  void resize(std::size_t n) {
    for (auto* a : {&x, &y, &z, &iz, &u, &v}) a->resize(n);
    for (auto* a : {&u_lo, &u_hi, &v_lo, &v_hi}) a->resize(n);
  }
};

/// Per-thread scratch buffers of render(). Rows of the pixel buffers are padded to a multiple of 4.
struct Scratch {
  // Per pixel 1 / z (0 = nothing yet; float bits) and key, interleaved by groups of 4 pixels:
  // [z z z z k k k k] (one cache line fetch for both).
  std::vector<uint32_t> zk;
  std::vector<float> tile_far;   // per tile: a lower bound of its pixels' 1 / z (exact where !tile_dirty)
  std::vector<uint8_t> tile_dirty;
  CamVertices cam;
  std::vector<float> xn, yn;
  std::vector<std::pair<float, uint32_t>> order;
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

inline float load_z(const uint32_t* row, int u) {
  float z;
  std::memcpy(&z, row + 2 * (u & ~3) + (u & 3), sizeof z);
  return z;
}

/// Tests the pixel centres of the box [u0, u1] x [v0, v1] against a triangle's edge functions
/// f_k = e[k][0] * xn[u] + (e[k][1] * yn[v] + e[k][2]) (inside: all >= 0) and its depth
/// 1/z = pz[0] * xn[u] + (pz[1] * yn[v] + pz[2]) (nearer: larger), and writes 1/z and `key` where it
/// covers the centre and is nearer. Rows of `zk` are interleaved (Scratch::zk), `row_stride` apart.
/// @return whether it wrote anything.
inline bool scan_triangle(const float* xn, const float* yn, uint32_t* zk, std::size_t row_stride, int u0, int u1,
                          int v0, int v1, const float e[3][3], const float pz[3], uint32_t key) {
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  const int g0 = u0 & ~3, g1 = u1 & ~3;
  const __m128 e0x = _mm_set1_ps(e[0][0]), e1x = _mm_set1_ps(e[1][0]), e2x = _mm_set1_ps(e[2][0]);
  const __m128 e0y = _mm_set1_ps(e[0][1]), e1y = _mm_set1_ps(e[1][1]), e2y = _mm_set1_ps(e[2][1]);
  const __m128 e0z = _mm_set1_ps(e[0][2]), e1z = _mm_set1_ps(e[1][2]), e2z = _mm_set1_ps(e[2][2]);
  const __m128 zx = _mm_set1_ps(pz[0]), zy = _mm_set1_ps(pz[1]), zz = _mm_set1_ps(pz[2]);
  const __m128 zero = _mm_setzero_ps();
  const __m128i kv = _mm_set1_epi32(static_cast<int>(key));
  // Lanes of the first and the last group inside [u0, u1].
  alignas(16) static constexpr int32_t kFrom[4][4] = {{-1, -1, -1, -1}, {0, -1, -1, -1}, {0, 0, -1, -1}, {0, 0, 0, -1}};
  alignas(16) static constexpr int32_t kTo[4][4] = {{-1, 0, 0, 0}, {-1, -1, 0, 0}, {-1, -1, -1, 0}, {-1, -1, -1, -1}};
  const __m128 from = _mm_load_ps(reinterpret_cast<const float*>(kFrom[u0 - g0]));
  const __m128 to = _mm_load_ps(reinterpret_cast<const float*>(kTo[u1 - g1]));
  const __m128 first = g0 == g1 ? _mm_and_ps(from, to) : from;
  __m128 any = _mm_setzero_ps();
  for (int v = v0; v <= v1; ++v) {
    const __m128 y = _mm_set1_ps(yn[v]);
    const __m128 r0 = _mm_add_ps(_mm_mul_ps(e0y, y), e0z);
    const __m128 r1 = _mm_add_ps(_mm_mul_ps(e1y, y), e1z);
    const __m128 r2 = _mm_add_ps(_mm_mul_ps(e2y, y), e2z);
    const __m128 rz = _mm_add_ps(_mm_mul_ps(zy, y), zz);
    uint32_t* row = zk + static_cast<std::size_t>(v) * row_stride;
    __m128 lanes = first;
    for (int g = g0; g <= g1; g += 4) {
      const __m128 x = _mm_load_ps(xn + g);
      __m128i* zp = reinterpret_cast<__m128i*>(row + 2 * g);
      const __m128 f0 = _mm_add_ps(_mm_mul_ps(e0x, x), r0);
      const __m128 f1 = _mm_add_ps(_mm_mul_ps(e1x, x), r1);
      const __m128 f2 = _mm_add_ps(_mm_mul_ps(e2x, x), r2);
      const __m128 iz = _mm_add_ps(_mm_mul_ps(zx, x), rz);
      const __m128 zold = _mm_castsi128_ps(_mm_load_si128(zp));
      if (g == g1) lanes = _mm_and_ps(lanes, to);
      const __m128 in = _mm_and_ps(_mm_and_ps(_mm_and_ps(_mm_cmpge_ps(f0, zero), _mm_cmpge_ps(f1, zero)),
                                              _mm_and_ps(_mm_cmpge_ps(f2, zero), _mm_cmpgt_ps(iz, zold))),
                                   lanes);
      lanes = _mm_castsi128_ps(_mm_set1_epi32(-1));
      any = _mm_or_ps(any, in);
      _mm_store_si128(zp, _mm_castps_si128(_mm_or_ps(_mm_and_ps(in, iz), _mm_andnot_ps(in, zold))));
      const __m128i m = _mm_castps_si128(in);
      const __m128i kold = _mm_load_si128(zp + 1);
      _mm_store_si128(zp + 1, _mm_or_si128(_mm_and_si128(m, kv), _mm_andnot_si128(m, kold)));
    }
  }
  return _mm_movemask_ps(any) != 0;
#else
  bool any = false;
  for (int v = v0; v <= v1; ++v) {
    const float y = yn[v];
    const float r0 = e[0][1] * y + e[0][2], r1 = e[1][1] * y + e[1][2], r2 = e[2][1] * y + e[2][2];
    const float rz = pz[1] * y + pz[2];
    uint32_t* row = zk + static_cast<std::size_t>(v) * row_stride;
    for (int u = u0; u <= u1; ++u) {
      const float x = xn[u];
      const float f0 = e[0][0] * x + r0, f1 = e[1][0] * x + r1, f2 = e[2][0] * x + r2;
      const float iz = pz[0] * x + rz;
      if ((f0 >= 0.0f) & (f1 >= 0.0f) & (f2 >= 0.0f) & (iz > load_z(row, u))) {
        uint32_t* p = row + 2 * (u & ~3) + (u & 3);
        std::memcpy(p, &iz, sizeof iz);
        p[4] = key;
        any = true;
      }
    }
  }
  return any;
#endif
}

/// The chunk vertices [0, n) (n a multiple of 4; SoA x, y, z) in the optical frame, with 1 / z, pixel
/// coordinates and pixel-centre bounds in front of the near plane (see render()). The same arithmetic
/// for every vertex, so a vertex shared by two chunks lands on the same values in both.
inline void transform_vertices(const float* wx, const float* wy, const float* wz, std::size_t n, const float R[9],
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
    _mm_store_si128(reinterpret_cast<__m128i*>(out.u_lo.data() + k), _mm_add_epi32(floor4(_mm_sub_ps(uc, tol)), ione));
    _mm_store_si128(reinterpret_cast<__m128i*>(out.u_hi.data() + k), floor4(_mm_add_ps(uc, tol)));
    _mm_store_si128(reinterpret_cast<__m128i*>(out.v_lo.data() + k), _mm_add_epi32(floor4(_mm_sub_ps(vc, tol)), ione));
    _mm_store_si128(reinterpret_cast<__m128i*>(out.v_hi.data() + k), floor4(_mm_add_ps(vc, tol)));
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
                                const std::vector<std::array<uint32_t, 3>>& triangles, bool closed) {
  if (object >= 0x80000000u) throw std::invalid_argument("TriangleRaster::set_object: object id must be < 2^31");
  if (objects_.size() <= object) objects_.resize(static_cast<std::size_t>(object) + 1);
  for (const auto& t : triangles) {
    if (t[0] >= vertices.size() || t[1] >= vertices.size() || t[2] >= vertices.size())
      throw std::invalid_argument("TriangleRaster::set_object: a vertex index is out of range");
  }
  committed_ = false;
  Object& o = objects_[object];
  o = Object{};
  const std::size_t n = triangles.size();
  if (n > 0) {
    std::vector<Eigen::Vector3f> centroid(n);
    for (std::size_t k = 0; k < n; ++k) {
      const auto& t = triangles[k];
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
        const auto& t = triangles[index[k]];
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
        o.triangles.push_back(index[k]);
      }
      c.vertex_count = static_cast<uint32_t>(o.vertices.size()) - c.vertex_begin;
      c.key_count = static_cast<uint32_t>(o.triangles.size()) - c.key_begin;
      c.lo = c.hi = o.vertices[c.vertex_begin];
      for (uint32_t k = c.vertex_begin; k < c.vertex_begin + c.vertex_count; ++k) {
        c.lo = c.lo.cwiseMin(o.vertices[k]);
        c.hi = c.hi.cwiseMax(o.vertices[k]);
      }
      for (std::size_t k = r.begin; k < r.end; ++k) {
        for (uint32_t vi : triangles[index[k]]) local[vi] = -1;
      }
      o.chunks.push_back(c);
    }
  }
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
  for (std::size_t id = 0; id < objects_.size(); ++id) {
    const Object& o = objects_[id];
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
      max_chunk_vertices_ = std::max(max_chunk_vertices_, padded);
      chunks_.push_back(c);
    }
    corners_.insert(corners_.end(), o.corners.begin(), o.corners.end());
    for (uint32_t t : o.triangles) slots_.push_back(Slot{static_cast<uint32_t>(id), t});
  }
}

bool TriangleRaster::render(const PinholeView& view, float max_range_m, uint32_t* keys) const {
  const int W = view.width, H = view.height;
  if (W < 1 || H < 1 || !committed_) return false;
  const int S = (W + 3) & ~3;  // padded row stride
  const auto Sz = static_cast<std::size_t>(S);
  const int TW = (W + kTile - 1) / kTile, TH = (H + kTile - 1) / kTile;
  const auto TWz = static_cast<std::size_t>(TW);
  Scratch& s = scratch();
  s.zk.resize(2 * Sz * static_cast<std::size_t>(H));
  for (std::size_t g = 0; g < s.zk.size(); g += 8) {
    uint32_t* q = s.zk.data() + g;
    q[0] = q[1] = q[2] = q[3] = 0u;  // 1 / z = 0.0f
    q[4] = q[5] = q[6] = q[7] = kNoKey;
  }
  s.tile_far.assign(TWz * static_cast<std::size_t>(TH), 0.0f);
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
  uint32_t* zk = s.zk.data();
  const std::size_t row_stride = 2 * Sz;
  float* tile_far = s.tile_far.data();
  uint8_t* tile_dirty = s.tile_dirty.data();

  // ---- frustum culling; visible chunks near to far (by their box's nearest optical z)
  s.order.clear();
  for (std::size_t ci = 0; ci < chunks_.size(); ++ci) {
    const Chunk& c = chunks_[ci];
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
  std::sort(s.order.begin(), s.order.end());

  // A tile's far bound, recomputed (it was written since).
  auto refresh = [&](std::size_t t, int tx, int ty) {
    const int u0 = tx * kTile, u1 = std::min(W, u0 + kTile);
    const int v0 = ty * kTile, v1 = std::min(H, v0 + kTile);
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
    if (u1 - u0 == kTile) {
      __m128 m = _mm_set1_ps(std::numeric_limits<float>::infinity());
      for (int v = v0; v < v1; ++v) {
        const uint32_t* row = zk + static_cast<std::size_t>(v) * row_stride + 2 * u0;
        for (int g = 0; g < kTile; g += 4)
          m = _mm_min_ps(m, _mm_castsi128_ps(_mm_load_si128(reinterpret_cast<const __m128i*>(row + 2 * g))));
      }
      m = _mm_min_ps(m, _mm_shuffle_ps(m, m, _MM_SHUFFLE(1, 0, 3, 2)));
      m = _mm_min_ps(m, _mm_shuffle_ps(m, m, _MM_SHUFFLE(2, 3, 0, 1)));
      tile_far[t] = _mm_cvtss_f32(m);
      tile_dirty[t] = 0;
      return;
    }
#endif
    float m = std::numeric_limits<float>::infinity();
    for (int v = v0; v < v1; ++v) {
      const uint32_t* row = zk + static_cast<std::size_t>(v) * row_stride;
      for (int u = u0; u < u1; ++u) m = std::min(m, load_z(row, u));
    }
    tile_far[t] = m;
    tile_dirty[t] = 0;
  };

  for (const auto& [z_near, ci] : s.order) {
    const Chunk& c = chunks_[ci];
    // ---- coarse occlusion: skip the chunk where every tile under its box is nearer than the box
    if (z_near > kNearZ) {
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
      const int tx0 = static_cast<int>(std::clamp(u_min - 1.0f, 0.0f, u_last)) / kTile;
      const int tx1 = static_cast<int>(std::clamp(u_max + 1.0f, 0.0f, u_last)) / kTile;
      const int ty0 = static_cast<int>(std::clamp(v_min - 1.0f, 0.0f, v_last)) / kTile;
      const int ty1 = static_cast<int>(std::clamp(v_max + 1.0f, 0.0f, v_last)) / kTile;
      const float chunk_iz = 1.0f / z_near;  // the box's nearest point
      bool hidden = true;
      for (int ty = ty0; ty <= ty1 && hidden; ++ty) {
        for (int tx = tx0; tx <= tx1 && hidden; ++tx) {
          const std::size_t t = static_cast<std::size_t>(ty) * TWz + static_cast<std::size_t>(tx);
          if (tile_dirty[t] != 0) refresh(t, tx, ty);
          hidden = tile_far[t] > chunk_iz;
        }
      }
      if (hidden) continue;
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

    for (uint32_t t = 0; t < c.key_count; ++t) {
      const uint32_t key = c.key_begin + t;
      const std::array<uint16_t, 3>& corner = corners_[key];
      const uint16_t a = corner[0], b = corner[1], d = corner[2];
      int u0, u1, v0, v1;
      bool check_hidden = true;
      if (all_front) {
        u0 = std::max(std::min(std::min(ulo[a], ulo[b]), ulo[d]), 0);
        u1 = std::min(std::max(std::max(uhi[a], uhi[b]), uhi[d]), W - 1);
        v0 = std::max(std::min(std::min(vlo[a], vlo[b]), vlo[d]), 0);
        v1 = std::min(std::max(std::max(vhi[a], vhi[b]), vhi[d]), H - 1);
        if ((u0 > u1) | (v0 > v1)) continue;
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
        bool hidden = true;
        for (int ty = ty0; ty <= ty1 && hidden; ++ty) {
          for (int tx = tx0; tx <= tx1 && hidden; ++tx) {
            const std::size_t ti = static_cast<std::size_t>(ty) * TWz + static_cast<std::size_t>(tx);
            if (tile_dirty[ti] != 0) refresh(ti, tx, ty);
            hidden = tile_far[ti] > tri_iz;
          }
        }
        if (hidden) continue;
      }

      // Edge functions e_k(r) = (v_i x v_j) . r, signed so that inside is >= 0 for both windings. The
      // cross products in double (then rounded): in float they cancel for far, small triangles (their
      // edges would move by a few hundredths of a pixel); v_j x v_i is still exactly -(v_i x v_j).
      const Eigen::Vector3f va(cx_[a], cy_[a], cz_[a]), vb(cx_[b], cy_[b], cz_[b]), vd(cx_[d], cy_[d], cz_[d]);
      const Eigen::Vector3d da = va.cast<double>(), db = vb.cast<double>(), dd = vd.cast<double>();
      const Eigen::Vector3f c0 = db.cross(dd).cast<float>();  // opposite a
      const Eigen::Vector3f c1 = dd.cross(da).cast<float>();  // opposite b
      const Eigen::Vector3f c2 = da.cross(db).cast<float>();  // opposite d
      // det(va, vb, vd) = n . va with n = (vb - va) x (vd - va): from the edges, not va . (vb x vd),
      // which cancels badly for triangles seen nearly edge-on (silhouettes). 1 / z = n . r / det.
      const Eigen::Vector3f nrm = (vb - va).cross(vd - va);
      const float det = nrm.dot(va);
      if (!(det != 0.0f) || !std::isfinite(det)) continue;
      const float sign = det < 0.0f ? -1.0f : 1.0f;
      const float e[3][3] = {{sign * c0.x(), sign * c0.y(), sign * c0.z()},
                             {sign * c1.x(), sign * c1.y(), sign * c1.z()},
                             {sign * c2.x(), sign * c2.y(), sign * c2.z()}};
      const Eigen::Vector3f p = nrm / det;  // 1 / z = p . r
      const float pz[3] = {p.x(), p.y(), p.z()};
      if (scan_triangle(xn, yn, zk, row_stride, u0, u1, v0, v1, e, pz, key)) {
        for (int ty = ty0; ty <= ty1; ++ty) {
          for (int tx = tx0; tx <= tx1; ++tx) tile_dirty[static_cast<std::size_t>(ty) * TWz + static_cast<std::size_t>(tx)] = 1;
        }
      }
    }
  }
  // Out, without the padding; beyond max range along the optical axis is beyond it along the ray too.
  const float min_iz = 1.0f / max_range_m;
  for (int v = 0; v < H; ++v) {
    const uint32_t* row = zk + static_cast<std::size_t>(v) * row_stride;
    uint32_t* out = keys + static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
    int g = 0;
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
    const __m128 lo = _mm_set1_ps(min_iz);
    const __m128i none = _mm_set1_epi32(static_cast<int>(kNoKey));
    for (; g + 4 <= W; g += 4) {
      const __m128i* q = reinterpret_cast<const __m128i*>(row + 2 * g);
      const __m128i far = _mm_castps_si128(_mm_cmplt_ps(_mm_castsi128_ps(_mm_load_si128(q)), lo));
      const __m128i key = _mm_or_si128(_mm_and_si128(far, none), _mm_andnot_si128(far, _mm_load_si128(q + 1)));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + g), key);
    }
#endif
    for (; g < W; ++g) {
      const uint32_t* q = row + 2 * (g & ~3) + (g & 3);
      out[g] = load_z(row, g) < min_iz ? kNoKey : q[4];
    }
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
