// Embree 3 scene: one triangle geometry per mesh, single-ray or packet tracing.
#include "cornfusion/sim/scene.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>

#include "cornfusion/sim/raster.hpp"
#include "cornfusion/sim/shadow_map.hpp"

#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
#include <emmintrin.h>
#include <xmmintrin.h>
#endif

namespace cornfusion::sim {
namespace {

const char* error_name(RTCError e) {
  switch (e) {
    case RTC_ERROR_NONE: return "none";
    case RTC_ERROR_UNKNOWN: return "unknown";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
  }
  return "?";
}

void check_device(RTCDevice device, const char* what) {
  const RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE) throw std::runtime_error(std::string("EmbreeScene: ") + what + " failed: " + error_name(e));
}

RTCBuildQuality parse_quality(const std::string& q) {
  if (q == "low") return RTC_BUILD_QUALITY_LOW;
  if (q == "medium") return RTC_BUILD_QUALITY_MEDIUM;
  if (q == "high") return RTC_BUILD_QUALITY_HIGH;
  throw std::invalid_argument("EmbreeSceneOptions.build_quality must be low, medium or high, got '" + q + "'");
}

/// One geometry's labels and shading data, indexed by Embree's primID.
struct Geometry {
  TriangleMesh mesh;          // the labels, triangles and normals used on hits
  bool single_instance = false;
  bool attached = false;
  // Labels of a single-instance mesh, so a hit needs no per-triangle lookup.
  uint32_t instance_id = 0;
  uint8_t object_class = 0;
  uint32_t plant_id = 0;
  bool smooth = false;        // options.smooth_normals && the mesh has normals
  // Per triangle, its three vertex normals side by side: one cache line per hit instead of four loads.
  std::vector<std::array<Eigen::Vector3f, 3>> corner_normals;
  Eigen::AlignedBox3f box;    // of the mesh's vertices (empty for an empty mesh)

  void set(const TriangleMesh& m, bool smooth_normals);
  /// The labels of triangle `prim` into `hit`.
  void label(uint32_t prim, RayHit& hit) const {
    if (single_instance) {
      hit.instance_id = instance_id;
      hit.object_class = object_class;
      hit.plant_id = plant_id;
    } else {
      hit.instance_id = mesh.instance_ids[prim];
      hit.object_class = mesh.object_classes[prim];
      hit.plant_id = mesh.plant_ids[prim];
    }
  }
};

void Geometry::set(const TriangleMesh& m, bool smooth_normals) {
  mesh = m;
  single_instance = !m.instance_ids.empty() &&
                    std::all_of(m.instance_ids.begin(), m.instance_ids.end(),
                                [&](uint32_t id) { return id == m.instance_ids[0]; }) &&
                    std::all_of(m.object_classes.begin(), m.object_classes.end(),
                                [&](uint8_t c) { return c == m.object_classes[0]; }) &&
                    std::all_of(m.plant_ids.begin(), m.plant_ids.end(), [&](uint32_t id) { return id == m.plant_ids[0]; });
  if (single_instance) {
    instance_id = m.instance_ids[0];
    object_class = m.object_classes[0];
    plant_id = m.plant_ids[0];
  }
  box.setEmpty();
  for (const auto& p : m.vertices_world) box.extend(p);
  smooth = smooth_normals && !m.normals_world.empty();
  corner_normals.clear();
  if (smooth) {
    corner_normals.reserve(m.triangles.size());
    for (const auto& t : m.triangles)
      corner_normals.push_back({m.normals_world[t[0]], m.normals_world[t[1]], m.normals_world[t[2]]});
  }
}

}  // namespace

namespace {
/// One Embree ray from `origin` along the unit `direction`, up to `max_range_m`.
RTCRay single_ray(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float max_range_m) {
  RTCRay ray;
  ray.org_x = origin.x();
  ray.org_y = origin.y();
  ray.org_z = origin.z();
  ray.dir_x = direction.x();
  ray.dir_y = direction.y();
  ray.dir_z = direction.z();
  ray.tnear = 0.0f;
  ray.tfar = max_range_m;
  ray.time = 0.0f;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  return ray;
}
}  // namespace

namespace {
/// The smooth normal at barycentrics (u, v) of a triangle with corner normals c, turned to the side of the
/// geometric normal ng (the sheet's side the ray is on): true, and *n, where it is non-zero and faces the ray
/// `dir`; false where the caller should take the geometric normal.
inline bool smooth_normal(const std::array<Eigen::Vector3f, 3>& c, float u, float v, const Eigen::Vector3f& ng,
                          const Eigen::Vector3f& dir, Eigen::Vector3f* n) {
  Eigen::Vector3f ns = (1.0f - u - v) * c[0] + u * c[1] + v * c[2];
  if (ns.dot(ng) < 0.0f) ns = -ns;
  const float ls = ns.norm();
  if (!(ls > 0.0f)) return false;
  ns /= ls;
  if (!(ns.dot(dir) < 0.0f)) return false;
  *n = ns;
  return true;
}
}  // namespace

struct EmbreeScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  EmbreeSceneOptions options;
  RTCBuildQuality quality = RTC_BUILD_QUALITY_HIGH;
  TraceMode mode = TraceMode::kSingle;
  std::vector<Geometry> geometries;                  // index = Embree geomID
  // Per geomID the camera's stand-ins in use (TriangleRaster::Slot::stand_in - 1 indexes them), with their
  // measured errors.
  struct KeptStandIn {
    Geometry geometry;
    double error_m = 0.0;
  };
  std::vector<std::vector<KeptStandIn>> stand_ins;
  std::unordered_map<uint32_t, unsigned> by_instance;  // instance id → geomID (single-instance meshes)
  std::size_t triangles = 0;
  TriangleRaster raster;                             // objects = geomIDs (options.raster)
  // Per raster key: the triangle as resolve() needs it, with its labels and unit geometric normal, so
  // a pixel reads one record of two cache lines and nothing else (128 bytes a triangle: ~45 MB for the
  // default field).
  struct alignas(64) KeyTriangle {
    Eigen::Vector3f v0, e1, e2;  // e1 = v1 - v0, e2 = v2 - v0
    std::array<Eigen::Vector3f, 3> corner_normals;
    Eigen::Vector3f ng = Eigen::Vector3f::UnitZ();  // e1 x e2, normalised (0 for a degenerate triangle)
    bool ng_valid = false;                          // e1 x e2 has a non-zero length
    bool smooth = false;
    uint8_t object_class = 0;
    bool stand_in = false;  // a camera stand-in's triangle (its lattice: at most 17 steps however large)
    uint32_t instance_id = 0, plant_id = 0;
    // The shadow along the map's direction (resolve() with a sun direction), in the record's second cache
    // line, which resolve() reads anyway: valid where sun_generation is Impl::sun_generation. sun_word =
    // RasterCaster::kSunLit, kSunShadowed or kSunAsk for the whole triangle, or n << 2 (n >= 1): the map's
    // answers at the triangle's lattice of n steps, their blocked bits in sun_bits in
    // SunShadowMap::triangle_points()' order. Written by resolve() under map_mutex.
    mutable uint32_t sun_generation = 0;
    mutable uint32_t sun_word = 0;
    mutable std::array<uint8_t, 24> sun_bits{};
  };
  std::vector<KeyTriangle> key_triangles;
  // resolve() reads a record's first 24 words four at a time: v0, e1, e2, corner_normals, ng, then the
  // flags (ng_valid, smooth, object_class: one word), instance_id and plant_id.
  static_assert(offsetof(KeyTriangle, e1) == 12 && offsetof(KeyTriangle, corner_normals) == 36 &&
                    offsetof(KeyTriangle, ng) == 72 && offsetof(KeyTriangle, ng_valid) == 84 &&
                    offsetof(KeyTriangle, smooth) == 85 && offsetof(KeyTriangle, object_class) == 86 &&
                    offsetof(KeyTriangle, stand_in) == 87 &&
                    offsetof(KeyTriangle, instance_id) == 88 && offsetof(KeyTriangle, plant_id) == 92 &&
                    sizeof(bool) == 1 && sizeof(KeyTriangle) == 128,
                "KeyTriangle's fields are not where resolve() loads them");
  // resolve_four() writes RayHits as eight words: hit (1, its padding 0), distance_m, normal_world,
  // instance_id, object_class (its padding 0), plant_id; and reads four Vector3f as 12 floats.
  static_assert(offsetof(RayHit, hit) == 0 && offsetof(RayHit, distance_m) == 4 &&
                    offsetof(RayHit, normal_world) == 8 && offsetof(RayHit, instance_id) == 20 && offsetof(RayHit, object_class) == 24 &&
                    offsetof(RayHit, plant_id) == 28 && sizeof(RayHit) == 32 && sizeof(Eigen::Vector3f) == 12,
                "RayHit is not laid out as resolve() writes it");
  Eigen::AlignedBox3f bounds;                        // of every mesh the scene has held
  // The sun shadow map (options.shadow_map.texel_m > 0), built on first use; shared so a query can
  // go on without the lock while another thread (re)builds it.
  mutable std::mutex map_mutex;
  mutable std::shared_ptr<SunShadowMap> map;
  mutable Eigen::Vector3f map_direction = Eigen::Vector3f::Zero();  // as asked (the map's key)
  // The sun answers' generation (KeyTriangle::sun_generation): a new one whenever the map or the keys
  // (commit_raster() number `classes_keys`) changed since the last resolve() with the sun; 0 = none.
  static constexpr float kLatticeSpacingTexels = 0.5f;  // lattice points at most this far apart...
  static constexpr int kLatticeMaxSteps = 17;             // ...on triangles of up to this many steps (24 bytes)
  static constexpr float kLatticeLiftM = 0.0025f;         // RgbdCamera's shadow-ray lift at 5 m
  uint64_t keys_generation = 0;
  mutable uint32_t sun_generation = 0;
  mutable std::shared_ptr<const SunShadowMap> classes_map;  // (kept alive: compared by address)
  mutable uint64_t classes_keys = 0;

  std::vector<RTCGeometry> handles;                  // index = geomID
  ~Impl() {
    for (RTCGeometry g : handles) rtcReleaseGeometry(g);
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }

  /// Writes m's vertices and triangles into g's buffers, reallocating them if the sizes changed, and
  /// commits the geometry.
  void fill(RTCGeometry g, const TriangleMesh& m, bool same_sizes) {
    float* v = nullptr;
    unsigned* idx = nullptr;
    if (same_sizes) {
      v = static_cast<float*>(rtcGetGeometryBufferData(g, RTC_BUFFER_TYPE_VERTEX, 0));
      idx = static_cast<unsigned*>(rtcGetGeometryBufferData(g, RTC_BUFFER_TYPE_INDEX, 0));
    } else {
      v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                      3 * sizeof(float), m.vertices_world.size()));
      idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(unsigned), m.triangles.size()));
    }
    check_device(device, "setting geometry buffers");
    if (v == nullptr || idx == nullptr) throw std::runtime_error("EmbreeScene: Embree returned no geometry buffer");
    for (std::size_t k = 0; k < m.vertices_world.size(); ++k) {
      v[3 * k + 0] = m.vertices_world[k].x();
      v[3 * k + 1] = m.vertices_world[k].y();
      v[3 * k + 2] = m.vertices_world[k].z();
    }
    for (std::size_t k = 0; k < m.triangles.size(); ++k) {
      idx[3 * k + 0] = m.triangles[k][0];
      idx[3 * k + 1] = m.triangles[k][1];
      idx[3 * k + 2] = m.triangles[k][2];
    }
    if (same_sizes) {
      rtcUpdateGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0);
      rtcUpdateGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0);
    }
    rtcCommitGeometry(g);
    check_device(device, "rtcCommitGeometry");
  }

  /// A new geometry for m, attached as geom_id; the scene keeps a reference, so does `handles`.
  void attach(unsigned geom_id, const TriangleMesh& m) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    check_device(device, "rtcNewGeometry");
    handles.push_back(g);  // released in ~Impl
    rtcSetGeometryBuildQuality(g, quality);
    fill(g, m, false);
    rtcAttachGeometryByID(scene, g, geom_id);
    check_device(device, "rtcAttachGeometryByID");
  }

  void commit() {
    rtcCommitScene(scene);
    check_device(device, "rtcCommitScene");
  }

  /// The stand-ins of geometry `id` (labels checked by the constructor) whose error is within
  /// options.stand_in_max_error_m, kept in stand_ins[id], for the raster.
  std::vector<TriangleRaster::StandIn> accept_stand_ins(unsigned id, const std::vector<StandIn>& given) {
    std::vector<TriangleRaster::StandIn> out;
    stand_ins[id].clear();
    if (!(options.stand_in_max_error_m > 0.0f)) return out;
    const TriangleMesh& m = geometries[id].mesh;
    for (const StandIn& st : given) {
      if (st.mesh.empty()) continue;
      const TriangleMesh part = st.replaces.empty() ? m : submesh(m, st.replaces);
      const double error = std::max(max_vertex_distance_m(part, st.mesh), max_vertex_distance_m(st.mesh, part));
      if (!(error <= static_cast<double>(options.stand_in_max_error_m))) continue;
      // Its shadows come from lattices of its (larger) triangles' points, coarser than its mesh's: a pixel takes
      // the nearest point's answer, up to spacing / sqrt(3) away. The raster draws it where that, too, spans at
      // most half a pixel.
      double lattice_m = 0.0;
      if (options.shadow_map.texel_m > 0.0f) {
        for (const auto& t : st.mesh.triangles) {
          const Eigen::Vector3f& a = st.mesh.vertices_world[t[0]];
          const Eigen::Vector3f& b = st.mesh.vertices_world[t[1]];
          const Eigen::Vector3f& c = st.mesh.vertices_world[t[2]];
          const float longest = std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()});
          lattice_m = std::max(lattice_m, static_cast<double>(longest / static_cast<float>(lattice_steps(longest, true))) / std::sqrt(3.0));
        }
      }
      TriangleRaster::StandIn r;
      r.replaces = st.replaces;
      r.vertices = st.mesh.vertices_world;
      r.triangles = st.mesh.triangles;
      r.closed = st.mesh.outward_closed;
      r.error_m = static_cast<float>(std::max(error, lattice_m));
      out.push_back(std::move(r));
      KeptStandIn kept;
      kept.geometry.set(st.mesh, options.smooth_normals);
      kept.error_m = error;
      stand_ins[id].push_back(std::move(kept));
    }
    return out;
  }

  /// Commits the raster and rebuilds key_triangles to match its keys.
  void commit_raster() {
    raster.commit();
    ++keys_generation;
    key_triangles.resize(raster.slot_count());
    for (std::size_t k = 0; k < key_triangles.size(); ++k) {
      const TriangleRaster::Slot slot = raster.slot(static_cast<uint32_t>(k));
      const Geometry& g = slot.stand_in != 0 ? stand_ins[slot.object][slot.stand_in - 1].geometry : geometries[slot.object];
      const auto& t = g.mesh.triangles[slot.triangle];
      KeyTriangle& kt = key_triangles[k];
      kt.v0 = g.mesh.vertices_world[t[0]];
      kt.e1 = g.mesh.vertices_world[t[1]] - kt.v0;
      kt.e2 = g.mesh.vertices_world[t[2]] - kt.v0;
      if (g.smooth) kt.corner_normals = g.corner_normals[slot.triangle];
      kt.smooth = g.smooth;
      // The unit geometric normal, once per triangle instead of once per pixel (same float operations).
      const Eigen::Vector3f ng = kt.e1.cross(kt.e2);
      const float len = ng.norm();
      kt.ng_valid = len > 0.0f;
      kt.ng = kt.ng_valid ? Eigen::Vector3f(ng / len) : Eigen::Vector3f::Zero();
      RayHit labels;
      g.label(slot.triangle, labels);
      kt.instance_id = labels.instance_id;
      kt.object_class = labels.object_class;
      kt.plant_id = labels.plant_id;
      kt.stand_in = slot.stand_in != 0;
    }
  }

  /// A shadow map along `direction` over the bounds: rasterised from the raster's triangles where
  /// there is one (the same first hits as rays up to float rounding, 3.4x fewer instructions), else by
  /// rays.
  std::shared_ptr<SunShadowMap> build_map(const RayCaster& self, const Eigen::Vector3f& direction) const {
    if (options.raster) return std::make_shared<SunShadowMap>(raster, direction, bounds, options.shadow_map);
    return std::make_shared<SunShadowMap>(self, direction, bounds, options.shadow_map);
  }

  /// The shadow map along `direction` (built here on first use), or null where there is none for it: no
  /// map configured, a direction that is not finite and non-zero, an empty scene, or a map of another
  /// direction. @pre map_mutex is held.
  std::shared_ptr<SunShadowMap> map_along(const RayCaster& self, const Eigen::Vector3f& direction) const {
    if (!(options.shadow_map.texel_m > 0.0f && direction.allFinite() && direction.squaredNorm() > 0.0f &&
          !bounds.isEmpty()))
      return nullptr;
    if (!map) {
      map = build_map(self, direction);
      map_direction = direction;
    }
    return map_direction == direction ? map : nullptr;
  }

  /// The steps of classify()'s lattice on a triangle whose longest edge is `longest` [m]: of 0.5 texel where
  /// that takes at most kLatticeMaxSteps, else of a texel, else 0 (ask per point) or, for a stand-in's
  /// triangle, kLatticeMaxSteps.
  int lattice_steps(float longest, bool stand_in) const {
    float steps = std::ceil(longest / (kLatticeSpacingTexels * options.shadow_map.texel_m));
    if (steps > static_cast<float>(kLatticeMaxSteps)) steps = std::ceil(longest / options.shadow_map.texel_m);
    if (stand_in && std::isfinite(steps)) steps = std::min(steps, static_cast<float>(kLatticeMaxSteps));
    if (!(steps <= static_cast<float>(kLatticeMaxSteps))) return 0;
    return std::max(1, static_cast<int>(steps));
  }

  /// Classifies `t` for the shadow along map `m` (KeyTriangle::sun_word): SunShadowMap::triangle() of it,
  /// else its lattice where the map answers every point of it, else kSunAsk. @pre map_mutex is held.
  void classify(const SunShadowMap& m, const KeyTriangle& t) const {
    t.sun_generation = sun_generation;
    const Eigen::Vector3f a = t.v0, b = t.v0 + t.e1, c = t.v0 + t.e2;
    const SunShadowMap::Answer whole = m.triangle(a, b, c);
    t.sun_word = whole == SunShadowMap::Answer::kFree      ? RasterCaster::kSunLit
                 : whole == SunShadowMap::Answer::kBlocked ? RasterCaster::kSunShadowed
                                                           : RasterCaster::kSunAsk;
    // A shadow edge nearby: the map's answers at a lattice, each pixel taking its nearest point's, are an
    // interpolated map's answers to within the lattice spacing (edge_margin 0.5); a smaller margin asks for
    // the exact band around the edges, per point.
    if (whole != SunShadowMap::Answer::kUnknown || options.shadow_map.edge_margin < 0.5f) return;
    const float longest = std::max({t.e1.norm(), t.e2.norm(), (t.e2 - t.e1).norm()});
    // A stand-in's triangle is seen from afar (a pixel spans more than its lattice spacing, see
    // accept_stand_ins()): its lattice has at most 17 steps however large the triangle.
    const int n = lattice_steps(longest, t.stand_in);
    if (n == 0) return;  // too large (or not finite): per point
    const std::size_t count = static_cast<std::size_t>(n + 1) * static_cast<std::size_t>(n + 2) / 2;
    SunShadowMap::Answer points[(kLatticeMaxSteps + 1) * (kLatticeMaxSteps + 2) / 2];
    static_assert((kLatticeMaxSteps + 1) * (kLatticeMaxSteps + 2) / 2 <= 8 * 24, "the lattice fits sun_bits");
    m.triangle_points(a, b, c, n, kLatticeLiftM, points);
    std::array<uint8_t, 24> bits{};
    for (std::size_t q = 0; q < count; ++q) {
      if (points[q] == SunShadowMap::Answer::kUnknown) return;  // too oblique a receiver, or degenerate
      if (points[q] == SunShadowMap::Answer::kBlocked) bits[q >> 3] = static_cast<uint8_t>(bits[q >> 3] | 1u << (q & 7));
    }
    t.sun_bits = bits;
    t.sun_word = static_cast<uint32_t>(n) << 2;
  }

  /// The shadow at barycentrics (u, v) (u, v >= 0, u + v <= 1) of key triangle `t` along map `m`
  /// (classified here on first sight): its class, or on a lattice the answer at the lattice point nearest
  /// to (u, v) (without branches: lattice and whole triangles alternate from pixel to pixel).
  /// @pre map_mutex is held.
  [[gnu::always_inline]] uint8_t sun_at(const SunShadowMap& m, const KeyTriangle& t, float u, float v) const {
    if (t.sun_generation != sun_generation) classify(m, t);
    const uint32_t word = t.sun_word;
    const int n = static_cast<int>(word >> 2);  // 0: not a lattice (point (0, 0) is then read and not used)
    const float nf = static_cast<float>(n);
    int i = static_cast<int>(u * nf + 0.5f), j = static_cast<int>(v * nf + 0.5f);
    // Rounding both up can step off the lattice (i + j <= n) by one: back along the larger coordinate.
    // (Selects as arithmetic: as branches they are mispredicted on ~40 % of the pixels.)
    const int over = std::max(0, i + j - n);
    const int back_i = over * static_cast<int>(u >= v);
    i -= back_i;
    j -= over - back_i;
    const int q = j * (n + 1) - ((j * (j - 1)) >> 1) + i;  // row j holds n - j + 1 points
    const uint32_t bit = static_cast<uint32_t>(t.sun_bits[static_cast<std::size_t>(q >> 3)]) >> (q & 7) & 1u;
    const uint32_t lattice = 0u - static_cast<uint32_t>(n != 0);  // all ones on a lattice
    return static_cast<uint8_t>((bit & lattice) | (word & 3u & ~lattice));
  }

#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  /// sun_at() of four pixels (keys, their barycentrics u and v in lanes): the same answers, four lanes at
  /// a time (the lattice index in float: exact for these small integers). @pre map_mutex is held.
  [[gnu::always_inline]] void sun_four(const SunShadowMap& m, const KeyTriangle* kts, const uint32_t* keys, __m128 u,
                                       __m128 v, uint8_t* answers) const {
    const KeyTriangle* t[4] = {kts + keys[0], kts + keys[1], kts + keys[2], kts + keys[3]};
    for (const KeyTriangle* k : t)
      if (k->sun_generation != sun_generation) classify(m, *k);
    const __m128i word = _mm_setr_epi32(static_cast<int>(t[0]->sun_word), static_cast<int>(t[1]->sun_word),
                                        static_cast<int>(t[2]->sun_word), static_cast<int>(t[3]->sun_word));
    const __m128i n = _mm_srli_epi32(word, 2);
    const __m128 nf = _mm_cvtepi32_ps(n), half = _mm_set1_ps(0.5f);
    __m128i i = _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(u, nf), half));
    __m128i j = _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(v, nf), half));
    const __m128i d = _mm_sub_epi32(_mm_add_epi32(i, j), n);
    const __m128i over = _mm_andnot_si128(_mm_srai_epi32(d, 31), d);  // max(0, d)
    const __m128i u_larger = _mm_castps_si128(_mm_cmpge_ps(u, v));
    i = _mm_sub_epi32(i, _mm_and_si128(over, u_larger));
    j = _mm_sub_epi32(j, _mm_andnot_si128(u_larger, over));
    const __m128 jf = _mm_cvtepi32_ps(j);
    const __m128 qf = _mm_add_ps(_mm_sub_ps(_mm_mul_ps(jf, _mm_add_ps(nf, _mm_set1_ps(1.0f))),
                                            _mm_mul_ps(half, _mm_mul_ps(jf, _mm_sub_ps(jf, _mm_set1_ps(1.0f))))),
                                 _mm_cvtepi32_ps(i));
    alignas(16) int32_t q[4], w[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(q), _mm_cvttps_epi32(qf));
    _mm_store_si128(reinterpret_cast<__m128i*>(w), word);
    for (std::size_t l = 0; l < 4; ++l) {
      const uint32_t bit = static_cast<uint32_t>(t[l]->sun_bits[static_cast<std::size_t>(q[l] >> 3)]) >> (q[l] & 7) & 1u;
      const auto wl = static_cast<uint32_t>(w[l]);
      const uint32_t lattice = 0u - static_cast<uint32_t>((wl >> 2) != 0);
      answers[l] = static_cast<uint8_t>((bit & lattice) | (wl & 3u & ~lattice));
    }
  }
#endif

  /// A miss as cast() reports it.
  static void miss(float max_range, RayHit& hit) {
    hit.hit = false;
    hit.distance_m = max_range;
    hit.normal_world = Eigen::Vector3f::UnitZ();
    hit.instance_id = 0;
    hit.object_class = 0;
    hit.plant_id = 0;
  }

  static constexpr float kTol = 1e-3f;  ///< resolve()'s barycentric slack: the raster decided coverage, rounding differs

  /// resolve() for one pixel `i`: its hit from key's record, or a miss, or i appended to `redo` (cast
  /// it as a ray).
  /// `sun_map`: null, or the map along which pixel i's shadow goes to *sun_answer (sun_at(); kSunAsk unless
  /// the hit lies on key's triangle). @pre map_mutex is held if sun_map is not null.
  static void resolve_one(const Impl& s, const Eigen::Vector3f& origin, const Eigen::Vector3f& d, uint32_t key,
                          float max_range_m, RayHit& hit, std::vector<uint32_t>& redo, std::size_t i,
                          const SunShadowMap* sun_map, uint8_t* sun_answer) {
    if (sun_map != nullptr) *sun_answer = RasterCaster::kSunAsk;
    if (key == kMissKey) {
      miss(max_range_m, hit);
      return;
    }
    if (key >= s.key_triangles.size()) {
      redo.push_back(static_cast<uint32_t>(i));
      return;
    }
    const KeyTriangle& kt = s.key_triangles[key];
    // Moeller-Trumbore; hit = (1 - u - v) v0 + u v1 + v v2 as Embree reports it.
    const Eigen::Vector3f p = d.cross(kt.e2);
    const float det = kt.e1.dot(p);
    const Eigen::Vector3f tv = origin - kt.v0;
    const Eigen::Vector3f q = tv.cross(kt.e1);
    const float inv = 1.0f / det;
    float u = tv.dot(p) * inv;
    float v = d.dot(q) * inv;
    const float t = kt.e2.dot(q) * inv;
    if (!(t > 0.0f && u >= -kTol && v >= -kTol && u + v <= 1.0f + kTol)) {
      redo.push_back(static_cast<uint32_t>(i));
      return;
    }
    if (t > max_range_m) {
      miss(max_range_m, hit);
      return;
    }
    hit.hit = true;
    hit.distance_m = t;
    hit.instance_id = kt.instance_id;
    hit.object_class = kt.object_class;
    hit.plant_id = kt.plant_id;
    u = std::clamp(u, 0.0f, 1.0f);
    v = std::clamp(v, 0.0f, 1.0f - u);
    if (sun_map != nullptr) *sun_answer = s.sun_at(*sun_map, kt, u, v);
    // The geometric normal facing the ray (det = -d . (e1 x e2)), and the smooth one as finish() makes it.
    const Eigen::Vector3f ng = det < 0.0f ? Eigen::Vector3f(-kt.ng) : kt.ng;
    if (kt.smooth) {
      if (smooth_normal(kt.corner_normals, u, v, ng, d, &hit.normal_world)) return;
    }
    hit.normal_world = kt.ng_valid ? ng : Eigen::Vector3f(-d);
  }

#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  /// resolve() for the four pixels i .. i + 3 (origins, directions, keys, hits point to their first), all of
  /// whose keys name a record: SSE2, the scalar code's float operations lane by lane (so the same hits); the
  /// lanes it would send to rays or report as misses go through resolve_one().
  /// (Inlined into resolve()'s loop: as a call it costs ~2 M instructions a frame.)
  [[gnu::always_inline]] static void resolve_four(const Impl& s, const Eigen::Vector3f* origins,
                                                  const Eigen::Vector3f* directions, const uint32_t* keys,
                                                  float max_range_m, RayHit* hits, std::vector<uint32_t>& redo,
                                                  std::size_t i, const SunShadowMap* sun_map,
                                                  uint8_t* sun_answers) {
    const KeyTriangle* kts = s.key_triangles.data();
    // The records' first 24 words (v0, e1, e2, the corner normals, ng, the flags, the ids), one register per
    // word and lane.
    __m128 f[24];
    for (int b = 0; b < 6; ++b) {
      const float* r0 = reinterpret_cast<const float*>(kts + keys[0]) + 4 * b;
      const float* r1 = reinterpret_cast<const float*>(kts + keys[1]) + 4 * b;
      const float* r2 = reinterpret_cast<const float*>(kts + keys[2]) + 4 * b;
      const float* r3 = reinterpret_cast<const float*>(kts + keys[3]) + 4 * b;
      __m128 a = _mm_loadu_ps(r0), c = _mm_loadu_ps(r1), d = _mm_loadu_ps(r2), e = _mm_loadu_ps(r3);
      _MM_TRANSPOSE4_PS(a, c, d, e);
      f[4 * b] = a;
      f[4 * b + 1] = c;
      f[4 * b + 2] = d;
      f[4 * b + 3] = e;
    }
    const __m128 v0x = f[0], v0y = f[1], v0z = f[2], e1x = f[3], e1y = f[4], e1z = f[5], e2x = f[6], e2y = f[7],
                 e2z = f[8];
    const Eigen::Vector3f* dr = directions;
    // Four vectors (12 floats in a row) as x, y and z registers: three loads and six shuffles.
    auto soa = [](const Eigen::Vector3f* p, __m128& x, __m128& y, __m128& z) {
      const float* q = p[0].data();
      // a = x0 y0 z0 x1, b = y1 z1 x2 y2, c = z2 x3 y3 z3
      const __m128 a = _mm_loadu_ps(q), b = _mm_loadu_ps(q + 4), c = _mm_loadu_ps(q + 8);
      x = _mm_shuffle_ps(a, _mm_shuffle_ps(b, c, _MM_SHUFFLE(1, 1, 2, 2)), _MM_SHUFFLE(2, 0, 3, 0));
      y = _mm_shuffle_ps(_mm_shuffle_ps(a, b, _MM_SHUFFLE(0, 0, 1, 1)), _mm_shuffle_ps(b, c, _MM_SHUFFLE(2, 2, 3, 3)),
                         _MM_SHUFFLE(2, 0, 2, 0));
      z = _mm_shuffle_ps(_mm_shuffle_ps(a, b, _MM_SHUFFLE(1, 1, 2, 2)), c, _MM_SHUFFLE(3, 0, 2, 0));
    };
    __m128 dx, dy, dz, ox, oy, oz;
    soa(directions, dx, dy, dz);
    soa(origins, ox, oy, oz);
    // Eigen's order: a.cross(b) = (ay bz - az by, az bx - ax bz, ax by - ay bx), a.dot(b) = ax bx + (ay by + az bz).
    auto mul = [](__m128 a, __m128 b) { return _mm_mul_ps(a, b); };
    auto dot = [&](__m128 ax, __m128 ay, __m128 az, __m128 bx, __m128 by, __m128 bz) {
      return _mm_add_ps(mul(ax, bx), _mm_add_ps(mul(ay, by), mul(az, bz)));
    };
    const __m128 px = _mm_sub_ps(mul(dy, e2z), mul(dz, e2y));
    const __m128 py = _mm_sub_ps(mul(dz, e2x), mul(dx, e2z));
    const __m128 pz = _mm_sub_ps(mul(dx, e2y), mul(dy, e2x));
    const __m128 det = dot(e1x, e1y, e1z, px, py, pz);
    const __m128 tx = _mm_sub_ps(ox, v0x), ty = _mm_sub_ps(oy, v0y), tz = _mm_sub_ps(oz, v0z);
    const __m128 qx = _mm_sub_ps(mul(ty, e1z), mul(tz, e1y));
    const __m128 qy = _mm_sub_ps(mul(tz, e1x), mul(tx, e1z));
    const __m128 qz = _mm_sub_ps(mul(tx, e1y), mul(ty, e1x));
    const __m128 one = _mm_set1_ps(1.0f), zero = _mm_setzero_ps();
    const __m128 inv = _mm_div_ps(one, det);
    __m128 u = mul(dot(tx, ty, tz, px, py, pz), inv);
    __m128 v = mul(dot(dx, dy, dz, qx, qy, qz), inv);
    const __m128 t = mul(dot(e2x, e2y, e2z, qx, qy, qz), inv);
    const __m128 tol = _mm_set1_ps(-kTol), upper = _mm_set1_ps(1.0f + kTol);
    const __m128 inside = _mm_and_ps(_mm_and_ps(_mm_cmpgt_ps(t, zero), _mm_cmpge_ps(u, tol)),
                                     _mm_and_ps(_mm_cmpge_ps(v, tol), _mm_cmple_ps(_mm_add_ps(u, v), upper)));
    const int plain = _mm_movemask_ps(_mm_and_ps(inside, _mm_cmple_ps(t, _mm_set1_ps(max_range_m))));
    // The geometric normal facing the ray; the smooth one from the clamped barycentrics.
    const __m128 flip = _mm_and_ps(_mm_cmplt_ps(det, zero), _mm_set1_ps(-0.0f));
    const __m128 gx = _mm_xor_ps(f[18], flip), gy = _mm_xor_ps(f[19], flip), gz = _mm_xor_ps(f[20], flip);
    u = _mm_min_ps(_mm_max_ps(u, zero), one);
    v = _mm_min_ps(_mm_max_ps(v, zero), _mm_sub_ps(one, u));
    const __m128 w = _mm_sub_ps(_mm_sub_ps(one, u), v);
    __m128 nx = _mm_add_ps(_mm_add_ps(mul(w, f[9]), mul(u, f[12])), mul(v, f[15]));
    __m128 ny = _mm_add_ps(_mm_add_ps(mul(w, f[10]), mul(u, f[13])), mul(v, f[16]));
    __m128 nz = _mm_add_ps(_mm_add_ps(mul(w, f[11]), mul(u, f[14])), mul(v, f[17]));
    const __m128 back = _mm_and_ps(_mm_cmplt_ps(dot(nx, ny, nz, gx, gy, gz), zero), _mm_set1_ps(-0.0f));
    nx = _mm_xor_ps(nx, back);
    ny = _mm_xor_ps(ny, back);
    nz = _mm_xor_ps(nz, back);
    const __m128 len = _mm_sqrt_ps(dot(nx, ny, nz, nx, ny, nz));
    const __m128 pos = _mm_cmpgt_ps(len, zero);
    const __m128 safe = _mm_or_ps(_mm_and_ps(pos, len), _mm_andnot_ps(pos, one));
    nx = _mm_div_ps(nx, safe);
    ny = _mm_div_ps(ny, safe);
    nz = _mm_div_ps(nz, safe);
    const __m128 smooth_lanes = _mm_and_ps(pos, _mm_cmplt_ps(dot(nx, ny, nz, dx, dy, dz), zero));
    if (plain == 0xF) {
      // All four are hits: their RayHits built in registers (the scalar code's choices lane by lane) and
      // stored as two 16-byte rows each.
      const __m128i flags = _mm_castps_si128(f[21]);  // bytes: ng_valid, smooth, object_class, padding
      const __m128i byte = _mm_set1_epi32(0xFF), none = _mm_setzero_si128();
      const __m128 valid = _mm_castsi128_ps(_mm_cmpgt_epi32(_mm_and_si128(flags, byte), none));
      const __m128 smooth = _mm_castsi128_ps(_mm_cmpgt_epi32(_mm_and_si128(_mm_srli_epi32(flags, 8), byte), none));
      const __m128 cls = _mm_castsi128_ps(_mm_and_si128(_mm_srli_epi32(flags, 16), byte));
      const __m128 use_s = _mm_and_ps(smooth, smooth_lanes);
      const __m128 sign = _mm_set1_ps(-0.0f);
      auto pick = [&](__m128 ns, __m128 g, __m128 dd) {
        const __m128 flat = _mm_or_ps(_mm_and_ps(valid, g), _mm_andnot_ps(valid, _mm_xor_ps(dd, sign)));
        return _mm_or_ps(_mm_and_ps(use_s, ns), _mm_andnot_ps(use_s, flat));
      };
      __m128 r0 = _mm_castsi128_ps(_mm_set1_epi32(1)), r1 = t, r2 = pick(nx, gx, dx), r3 = pick(ny, gy, dy);
      __m128 r4 = pick(nz, gz, dz), r5 = f[22], r6 = cls, r7 = f[23];
      _MM_TRANSPOSE4_PS(r0, r1, r2, r3);  // per lane: hit, distance_m, normal x, y
      _MM_TRANSPOSE4_PS(r4, r5, r6, r7);  // per lane: normal z, instance_id, object_class, plant_id
      float* h = reinterpret_cast<float*>(hits);
      _mm_storeu_ps(h, r0);
      _mm_storeu_ps(h + 4, r4);
      _mm_storeu_ps(h + 8, r1);
      _mm_storeu_ps(h + 12, r5);
      _mm_storeu_ps(h + 16, r2);
      _mm_storeu_ps(h + 20, r6);
      _mm_storeu_ps(h + 24, r3);
      _mm_storeu_ps(h + 28, r7);
      if (sun_map != nullptr) s.sun_four(*sun_map, kts, keys, u, v, sun_answers);
      return;
    }
    const int smooth_ok = _mm_movemask_ps(smooth_lanes);
    alignas(16) float out[9][4];
    _mm_store_ps(out[7], u);
    _mm_store_ps(out[8], v);
    _mm_store_ps(out[0], t);
    _mm_store_ps(out[1], gx);
    _mm_store_ps(out[2], gy);
    _mm_store_ps(out[3], gz);
    _mm_store_ps(out[4], nx);
    _mm_store_ps(out[5], ny);
    _mm_store_ps(out[6], nz);
    for (std::size_t l = 0; l < 4; ++l) {
      if ((plain >> l & 1) == 0) {
        resolve_one(s, origins[l], directions[l], keys[l], max_range_m, hits[l], redo, i + l, sun_map,
                    sun_answers + l);
        continue;
      }
      const KeyTriangle& kt = kts[keys[l]];
      if (sun_map != nullptr) sun_answers[l] = s.sun_at(*sun_map, kt, out[7][l], out[8][l]);
      RayHit& hit = hits[l];
      hit.hit = true;
      hit.distance_m = out[0][l];
      hit.instance_id = kt.instance_id;
      hit.object_class = kt.object_class;
      hit.plant_id = kt.plant_id;
      if (kt.smooth && (smooth_ok >> l & 1) != 0) {
        hit.normal_world = Eigen::Vector3f(out[4][l], out[5][l], out[6][l]);
      } else {
        hit.normal_world = kt.ng_valid ? Eigen::Vector3f(out[1][l], out[2][l], out[3][l]) : Eigen::Vector3f(-dr[l]);
      }
    }
  }
#endif

  // Fills `hit` from Embree's answer for one ray.
  void finish(unsigned geom_id, unsigned prim_id, float u, float v, float ng_x, float ng_y, float ng_z, float tfar,
              const Eigen::Vector3f& dir, float max_range, RayHit& hit) const {
    if (geom_id == RTC_INVALID_GEOMETRY_ID) {
      miss(max_range, hit);
      return;
    }
    const Geometry& g = geometries[geom_id];
    hit.hit = true;
    hit.distance_m = tfar;
    g.label(prim_id, hit);
    Eigen::Vector3f ng(ng_x, ng_y, ng_z);
    const float len = ng.norm();
    ng = len > 0.0f ? Eigen::Vector3f(ng / len) : Eigen::Vector3f(-dir);
    if (ng.dot(dir) > 0.0f) ng = -ng;
    if (g.smooth && smooth_normal(g.corner_normals[prim_id], u, v, ng, dir, &hit.normal_world)) return;
    hit.normal_world = ng;
  }

  template <int N, typename RayHitN, typename IntersectN>
  void cast_packets(const Eigen::Vector3f* o, const Eigen::Vector3f* d, std::size_t n, float max_range, RayHit* hits,
                    RTCIntersectContext* ctx, IntersectN intersect) const {
    alignas(64) RayHitN rh;
    alignas(64) int valid[N];
    for (std::size_t base = 0; base < n; base += N) {
      const std::size_t count = std::min<std::size_t>(N, n - base);
      for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) {
        const std::size_t r = base + std::min(i, count - 1);
        valid[i] = i < count ? -1 : 0;
        rh.ray.org_x[i] = o[r].x();
        rh.ray.org_y[i] = o[r].y();
        rh.ray.org_z[i] = o[r].z();
        rh.ray.dir_x[i] = d[r].x();
        rh.ray.dir_y[i] = d[r].y();
        rh.ray.dir_z[i] = d[r].z();
        rh.ray.tnear[i] = 0.0f;
        rh.ray.tfar[i] = max_range;
        rh.ray.time[i] = 0.0f;
        rh.ray.mask[i] = 0xFFFFFFFFu;
        rh.ray.id[i] = static_cast<unsigned>(i);
        rh.ray.flags[i] = 0;
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
      }
      intersect(valid, scene, ctx, &rh);
      for (std::size_t i = 0; i < count; ++i) {
        finish(rh.hit.geomID[i], rh.hit.primID[i], rh.hit.u[i], rh.hit.v[i], rh.hit.Ng_x[i], rh.hit.Ng_y[i],
               rh.hit.Ng_z[i], rh.ray.tfar[i], d[base + i], max_range, hits[base + i]);
      }
    }
  }

  /// occluded() with the coherence hint given (scattered left-over rays run faster as incoherent).
  void occlude(const Eigen::Vector3f* o, const Eigen::Vector3f* d, std::size_t n, float max_range, uint8_t* blocked,
               bool coherent) const {
    if (n == 0) return;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    switch (mode) {
      case TraceMode::kPacket4:
        occluded_packets<4, RTCRay4>(o, d, n, max_range, blocked, &ctx, rtcOccluded4);
        return;
      case TraceMode::kPacket8:
        occluded_packets<8, RTCRay8>(o, d, n, max_range, blocked, &ctx, rtcOccluded8);
        return;
      case TraceMode::kPacket16:
        occluded_packets<16, RTCRay16>(o, d, n, max_range, blocked, &ctx, rtcOccluded16);
        return;
      case TraceMode::kAuto:
      case TraceMode::kSingle:
        break;
    }
    for (std::size_t i = 0; i < n; ++i) {
      RTCRay ray = single_ray(o[i], d[i], max_range);
      rtcOccluded1(scene, &ctx, &ray);
      blocked[i] = ray.tfar < 0.0f ? 1 : 0;
    }
  }

  template <int N, typename RayN, typename OccludedN>
  void occluded_packets(const Eigen::Vector3f* o, const Eigen::Vector3f* d, std::size_t n, float max_range,
                        uint8_t* blocked, RTCIntersectContext* ctx, OccludedN occluded) const {
    alignas(64) RayN ray;
    alignas(64) int valid[N];
    for (std::size_t base = 0; base < n; base += N) {
      const std::size_t count = std::min<std::size_t>(N, n - base);
      for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) {
        const std::size_t r = base + std::min(i, count - 1);
        valid[i] = i < count ? -1 : 0;
        ray.org_x[i] = o[r].x();
        ray.org_y[i] = o[r].y();
        ray.org_z[i] = o[r].z();
        ray.dir_x[i] = d[r].x();
        ray.dir_y[i] = d[r].y();
        ray.dir_z[i] = d[r].z();
        ray.tnear[i] = 0.0f;
        ray.tfar[i] = max_range;
        ray.time[i] = 0.0f;
        ray.mask[i] = 0xFFFFFFFFu;
        ray.id[i] = static_cast<unsigned>(i);
        ray.flags[i] = 0;
      }
      occluded(valid, scene, ctx, &ray);
      // An occluded ray has tfar set to -inf.
      for (std::size_t i = 0; i < count; ++i) blocked[base + i] = ray.tfar[i] < 0.0f ? 1 : 0;
    }
  }
};

EmbreeScene::EmbreeScene(const std::vector<TriangleMesh>& meshes, const EmbreeSceneOptions& options,
                         const std::vector<std::vector<StandIn>>& stand_ins)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.bounds.setEmpty();
  s.options = options;
  s.quality = parse_quality(options.build_quality);
  if (options.build_threads < 1)
    throw std::invalid_argument("EmbreeSceneOptions.build_threads must be >= 1, got " +
                                std::to_string(options.build_threads));
  const ShadowMapParams& mp = options.shadow_map;
  if (!(std::isfinite(mp.texel_m) && mp.texel_m >= 0.0f))
    throw std::invalid_argument("EmbreeSceneOptions.shadow_map.texel_m must be >= 0, got " + std::to_string(mp.texel_m));
  if (!(std::isfinite(mp.bias_m) && mp.bias_m >= 0.0f))
    throw std::invalid_argument("EmbreeSceneOptions.shadow_map.bias_m must be >= 0, got " + std::to_string(mp.bias_m));
  if (!(mp.min_receiver_cos >= 0.0f && mp.min_receiver_cos <= 1.0f))
    throw std::invalid_argument("EmbreeSceneOptions.shadow_map.min_receiver_cos must be in [0, 1], got " +
                                std::to_string(mp.min_receiver_cos));
  if (!(mp.edge_margin >= 0.0f && mp.edge_margin <= 0.5f))
    throw std::invalid_argument("EmbreeSceneOptions.shadow_map.edge_margin must be in [0, 0.5], got " +
                                std::to_string(mp.edge_margin));
  for (const auto& m : meshes) m.check();
  if (!stand_ins.empty() && stand_ins.size() != meshes.size())
    throw std::invalid_argument("EmbreeScene: " + std::to_string(stand_ins.size()) + " stand-ins for " +
                                std::to_string(meshes.size()) + " meshes (give one per mesh, or none)");
  if (!(options.stand_in_max_error_m >= 0.0f) || !std::isfinite(options.stand_in_max_error_m))
    throw std::invalid_argument("EmbreeSceneOptions.stand_in_max_error_m must be finite and >= 0, got " +
                                std::to_string(options.stand_in_max_error_m));
  for (std::size_t k = 0; k < stand_ins.size(); ++k) {
    const TriangleMesh& m = meshes[k];
    for (const StandIn& st : stand_ins[k]) {
      if (st.mesh.empty()) continue;
      st.mesh.check();
      for (uint32_t t : st.replaces) {
        if (t >= m.triangle_count())
          throw std::invalid_argument("EmbreeScene: a stand-in of mesh " + std::to_string(k) + " replaces triangle " +
                                      std::to_string(t) + " of " + std::to_string(m.triangle_count()));
      }
      // The labels of the triangles it replaces, all one set, and its own the same.
      const uint32_t t0 = st.replaces.empty() ? 0u : st.replaces[0];
      auto same = [&](const std::vector<uint32_t>& ids, const std::vector<uint8_t>& classes, const std::vector<uint32_t>& plants,
                      uint32_t t) {
        return ids[t] == m.instance_ids[t0] && classes[t] == m.object_classes[t0] && plants[t] == m.plant_ids[t0];
      };
      bool ok = m.triangle_count() > 0;
      if (ok && st.replaces.empty()) {
        for (uint32_t t = 0; t < m.triangle_count() && ok; ++t) ok = same(m.instance_ids, m.object_classes, m.plant_ids, t);
      }
      for (uint32_t t : st.replaces) ok = ok && same(m.instance_ids, m.object_classes, m.plant_ids, t);
      for (uint32_t t = 0; t < st.mesh.triangle_count() && ok; ++t) ok = same(st.mesh.instance_ids, st.mesh.object_classes, st.mesh.plant_ids, t);
      if (!ok)
        throw std::invalid_argument("EmbreeScene: a stand-in of mesh " + std::to_string(k) +
                                    " does not carry the one instance, class and plant id of the triangles it replaces");
    }
  }

  const std::string config = "threads=" + std::to_string(options.build_threads);
  s.device = rtcNewDevice(config.c_str());
  if (s.device == nullptr) throw std::runtime_error(std::string("EmbreeScene: rtcNewDevice failed: ") + error_name(rtcGetDeviceError(nullptr)));
  s.scene = rtcNewScene(s.device);
  check_device(s.device, "rtcNewScene");
  // Embree builds a two-level BVH (per-geometry BVHs under a top level, so an update rebuilds only what
  // changed) when the scene's build quality is LOW; each geometry then keeps its own quality.
  rtcSetSceneBuildQuality(s.scene, options.dynamic ? RTC_BUILD_QUALITY_LOW : s.quality);
  if (options.dynamic) rtcSetSceneFlags(s.scene, RTC_SCENE_FLAG_DYNAMIC);

  switch (options.trace) {
    case TraceMode::kAuto:
      if (rtcGetDeviceProperty(s.device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) != 0) {
        s.mode = TraceMode::kPacket16;
      } else if (rtcGetDeviceProperty(s.device, RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED) != 0) {
        s.mode = TraceMode::kPacket8;
      } else if (rtcGetDeviceProperty(s.device, RTC_DEVICE_PROPERTY_NATIVE_RAY4_SUPPORTED) != 0) {
        s.mode = TraceMode::kPacket4;
      } else {
        s.mode = TraceMode::kSingle;
      }
      break;
    default:
      s.mode = options.trace;
  }

  s.geometries.reserve(meshes.size());  // (moved, not copied, as it grows)
  s.stand_ins.reserve(meshes.size());
  for (const auto& m : meshes) {
    if (m.empty()) continue;
    const auto id = static_cast<unsigned>(s.geometries.size());
    s.attach(id, m);
    Geometry g;
    g.set(m, options.smooth_normals);
    g.attached = true;
    if (g.single_instance) {
      // A second mesh with the same single id makes that id ambiguous: not updatable.
      const auto [it, inserted] = s.by_instance.emplace(m.instance_ids[0], id);
      if (!inserted) it->second = std::numeric_limits<unsigned>::max();
    } else {
      for (uint32_t iid : m.instance_ids) s.by_instance[iid] = std::numeric_limits<unsigned>::max();
    }
    s.triangles += m.triangle_count();
    s.bounds.extend(g.box);
    s.geometries.push_back(std::move(g));
    s.stand_ins.emplace_back();
    if (options.raster) {
      const std::vector<TriangleRaster::StandIn> raster_stand_ins =
          stand_ins.empty() ? std::vector<TriangleRaster::StandIn>{}
                            : s.accept_stand_ins(id, stand_ins[static_cast<std::size_t>(&m - meshes.data())]);
      s.raster.set_object(id, m.vertices_world, m.triangles, m.outward_closed, raster_stand_ins);
    }
  }
  s.commit();
  if (options.raster) s.commit_raster();
}


EmbreeScene::~EmbreeScene() = default;
EmbreeScene::EmbreeScene(EmbreeScene&&) noexcept = default;
EmbreeScene& EmbreeScene::operator=(EmbreeScene&&) noexcept = default;

void EmbreeScene::cast(const Eigen::Vector3f* origins_world, const Eigen::Vector3f* directions_world, std::size_t n,
                       float max_range_m, RayHit* hits) const {
  if (!(max_range_m > 0.0f))
    throw std::invalid_argument("EmbreeScene::cast: max_range_m must be > 0, got " + std::to_string(max_range_m));
  if (n == 0) return;
  const Impl& s = *impl_;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = s.options.coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  switch (s.mode) {
    case TraceMode::kPacket4:
      s.cast_packets<4, RTCRayHit4>(origins_world, directions_world, n, max_range_m, hits, &ctx, rtcIntersect4);
      return;
    case TraceMode::kPacket8:
      s.cast_packets<8, RTCRayHit8>(origins_world, directions_world, n, max_range_m, hits, &ctx, rtcIntersect8);
      return;
    case TraceMode::kPacket16:
      s.cast_packets<16, RTCRayHit16>(origins_world, directions_world, n, max_range_m, hits, &ctx, rtcIntersect16);
      return;
    case TraceMode::kAuto:
    case TraceMode::kSingle:
      break;
  }
  for (std::size_t i = 0; i < n; ++i) {
    RTCRayHit rh;
    rh.ray = single_ray(origins_world[i], directions_world[i], max_range_m);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(s.scene, &ctx, &rh);
    s.finish(rh.hit.geomID, rh.hit.primID, rh.hit.u, rh.hit.v, rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z, rh.ray.tfar,
             directions_world[i], max_range_m, hits[i]);
  }
}

void EmbreeScene::occluded(const Eigen::Vector3f* origins_world, const Eigen::Vector3f* directions_world,
                           std::size_t n, float max_range_m, uint8_t* blocked) const {
  if (!(max_range_m > 0.0f))
    throw std::invalid_argument("EmbreeScene::occluded: max_range_m must be > 0, got " + std::to_string(max_range_m));
  impl_->occlude(origins_world, directions_world, n, max_range_m, blocked, impl_->options.coherent);
}

void EmbreeScene::update_object(uint32_t instance_id, const TriangleMesh& mesh) {
  Impl& s = *impl_;
  const auto it = s.by_instance.find(instance_id);
  if (it == s.by_instance.end() || it->second == std::numeric_limits<unsigned>::max())
    throw std::invalid_argument("EmbreeScene::update_object: instance " + std::to_string(instance_id) +
                                " is not a geometry of its own in this scene");
  mesh.check();
  for (uint32_t iid : mesh.instance_ids) {
    if (iid != instance_id)
      throw std::invalid_argument("EmbreeScene::update_object: the new mesh carries instance " + std::to_string(iid) +
                                  ", not " + std::to_string(instance_id));
  }
  const unsigned id = it->second;
  Geometry& g = s.geometries[id];
  RTCGeometry handle = s.handles[id];
  if (mesh.empty()) {
    if (g.attached) rtcDisableGeometry(handle);
    g.attached = false;
  } else {
    const bool same_sizes = mesh.vertices_world.size() == g.mesh.vertices_world.size() &&
                            mesh.triangles.size() == g.mesh.triangles.size();
    s.fill(handle, mesh, same_sizes);
    if (!g.attached) rtcEnableGeometry(handle);
    g.attached = true;
  }
  check_device(s.device, "updating a geometry");
  s.triangles -= g.mesh.triangle_count();  // an empty (hidden) mesh counts 0
  Eigen::AlignedBox3f changed = g.box;
  g.set(mesh, s.options.smooth_normals);
  changed.extend(g.box);
  s.bounds.extend(g.box);
  s.triangles += mesh.triangle_count();
  s.commit();
  if (s.options.raster) {
    s.raster.set_object(id, mesh.vertices_world, mesh.triangles, mesh.outward_closed);  // drops its stand-in
    s.stand_ins[id].clear();
    s.commit_raster();
  }
  // The shadow map: re-cast over the old and new object (the scene is committed), or drop it when the
  // object left the box it covers (the next query rebuilds it over the grown bounds).
  if (s.map) {
    if (s.map->covers(changed)) {
      auto updated = std::make_shared<SunShadowMap>(*s.map);
      if (s.options.raster) {
        updated->update(s.raster, changed);
      } else {
        updated->update(*this, changed);
      }
      s.map = std::move(updated);
    } else {
      s.map.reset();
    }
  }
}

bool EmbreeScene::rasterize(const PinholeView& view, float max_range_m, uint32_t* keys) const {
  if (!(max_range_m > 0.0f))
    throw std::invalid_argument("EmbreeScene::rasterize: max_range_m must be > 0, got " + std::to_string(max_range_m));
  if (!impl_->options.raster) return false;
  return impl_->raster.render(view, max_range_m, keys);
}

void EmbreeScene::resolve(const Eigen::Vector3f* origins_world, const Eigen::Vector3f* directions_world,
                          const uint32_t* keys, std::size_t n, float max_range_m, RayHit* hits,
                          const Eigen::Vector3f* sun_direction_world, uint8_t* sun_answers) const {
  if (!(max_range_m > 0.0f))
    throw std::invalid_argument("EmbreeScene::resolve: max_range_m must be > 0, got " + std::to_string(max_range_m));
  const Impl& s = *impl_;
  // The sun's answers: under the lock, as the records' sun fields are written on first sight; a new
  // generation of them where the map or the keys changed.
  std::unique_lock<std::mutex> lock(s.map_mutex, std::defer_lock);
  const SunShadowMap* sun_map = nullptr;
  std::shared_ptr<SunShadowMap> map;
  if (sun_direction_world != nullptr && n > 0) {
    lock.lock();
    if (s.options.raster) map = s.map_along(*this, *sun_direction_world);
    if (map) {
      if (s.classes_map != map || s.classes_keys != s.keys_generation || s.sun_generation == 0) {
        if (++s.sun_generation == 0) {  // wrapped: every record's generation could match again
          for (const Impl::KeyTriangle& t : s.key_triangles) t.sun_generation = 0;
          s.sun_generation = 1;
        }
        s.classes_map = map;
        s.classes_keys = s.keys_generation;
      }
      sun_map = map.get();
    } else {
      std::fill(sun_answers, sun_answers + n, kSunAsk);
      lock.unlock();
    }
  }
  thread_local std::vector<uint32_t> redo;
  redo.clear();
  const std::size_t slots = s.key_triangles.size();
  const Impl::KeyTriangle* kts = s.key_triangles.data();
  constexpr std::size_t kAhead = 16;  // prefetch distance (the records of far triangles are cache misses)
  auto prefetch = [&](std::size_t i) {
    if (i < n && keys[i] < slots) {
      const char* ahead = reinterpret_cast<const char*>(kts + keys[i]);
      __builtin_prefetch(ahead);
      __builtin_prefetch(ahead + 64);
    }
  };
  std::size_t i = 0;
#if defined(__SSE2__) && !defined(CORNFUSION_SIM_NO_SIMD)
  // Four pixels a step where all four name a record (resolve_four(): the same hits as resolve_one()).
  for (; i + 4 <= n; i += 4) {
    for (std::size_t l = 0; l < 4; ++l) prefetch(i + kAhead + l);
    uint8_t* sun = sun_map != nullptr ? sun_answers + i : nullptr;
    if (keys[i] < slots && keys[i + 1] < slots && keys[i + 2] < slots && keys[i + 3] < slots) {
      Impl::resolve_four(s, origins_world + i, directions_world + i, keys + i, max_range_m, hits + i, redo, i, sun_map,
                         sun);
    } else {
      for (std::size_t l = 0; l < 4; ++l)
        Impl::resolve_one(s, origins_world[i + l], directions_world[i + l], keys[i + l], max_range_m, hits[i + l], redo,
                          i + l, sun_map, sun != nullptr ? sun + l : nullptr);
    }
  }
#endif
  for (; i < n; ++i) {
    prefetch(i + kAhead);
    Impl::resolve_one(s, origins_world[i], directions_world[i], keys[i], max_range_m, hits[i], redo, i, sun_map,
                      sun_map != nullptr ? sun_answers + i : nullptr);
  }
  if (redo.empty()) return;
  // The rest as rays, in batches.
  constexpr std::size_t kBatch = 256;
  Eigen::Vector3f o[kBatch], dir[kBatch];
  RayHit h[kBatch];
  for (std::size_t b = 0; b < redo.size(); b += kBatch) {
    const std::size_t m = std::min(kBatch, redo.size() - b);
    for (std::size_t k = 0; k < m; ++k) {
      o[k] = origins_world[redo[b + k]];
      dir[k] = directions_world[redo[b + k]];
    }
    cast(o, dir, m, max_range_m, h);
    for (std::size_t k = 0; k < m; ++k) hits[redo[b + k]] = h[k];
  }
}

void EmbreeScene::prepare_shadow_map(const Eigen::Vector3f& direction_world) {
  Impl& s = *impl_;
  if (!(direction_world.allFinite() && direction_world.squaredNorm() > 0.0f))
    throw std::invalid_argument("EmbreeScene::prepare_shadow_map: direction_world must be finite and non-zero");
  if (!(s.options.shadow_map.texel_m > 0.0f) || s.bounds.isEmpty()) return;
  auto map = s.build_map(*this, direction_world);
  std::lock_guard<std::mutex> lock(s.map_mutex);
  s.map = std::move(map);
  s.map_direction = direction_world;
}

bool EmbreeScene::shadow_map_direction(Eigen::Vector3f* direction_world) const {
  const Impl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.map_mutex);
  if (!s.map) return false;
  if (direction_world != nullptr) *direction_world = s.map_direction;
  return true;
}

void EmbreeScene::occluded_parallel(const Eigen::Vector3f& direction_world, const Eigen::Vector3f* origins_world,
                                    const Eigen::Vector3f* receiver_normals_world, std::size_t n, float max_range_m,
                                    uint8_t* blocked) const {
  if (!(max_range_m > 0.0f))
    throw std::invalid_argument("EmbreeScene::occluded_parallel: max_range_m must be > 0, got " +
                                std::to_string(max_range_m));
  if (n == 0) return;
  const Impl& s = *impl_;
  std::shared_ptr<const SunShadowMap> map;
  {
    std::lock_guard<std::mutex> lock(s.map_mutex);
    map = s.map_along(*this, direction_world);
  }
  if (!map) {
    occluded(origins_world, std::vector<Eigen::Vector3f>(n, direction_world).data(), n, max_range_m, blocked);
    return;
  }
  thread_local std::vector<uint32_t> redo;
  thread_local std::vector<SunShadowMap::Answer> answers;
  redo.clear();
  answers.resize(n);
  map->query(origins_world, receiver_normals_world, n, max_range_m, answers.data());
  for (std::size_t i = 0; i < n; ++i) {
    const SunShadowMap::Answer a = answers[i];
    if (a == SunShadowMap::Answer::kUnknown) {
      redo.push_back(static_cast<uint32_t>(i));
    } else {
      blocked[i] = a == SunShadowMap::Answer::kBlocked ? 1 : 0;
    }
  }
  constexpr std::size_t kBatch = 256;
  Eigen::Vector3f o[kBatch], dir[kBatch];
  uint8_t b[kBatch];
  for (std::size_t k = 0; k < kBatch; ++k) dir[k] = direction_world;
  for (std::size_t r = 0; r < redo.size(); r += kBatch) {
    const std::size_t m = std::min(kBatch, redo.size() - r);
    for (std::size_t k = 0; k < m; ++k) o[k] = origins_world[redo[r + k]];
    s.occlude(o, dir, m, max_range_m, b, false);
    for (std::size_t k = 0; k < m; ++k) blocked[redo[r + k]] = b[k];
  }
}

TraceMode EmbreeScene::trace_mode() const { return impl_->mode; }
std::size_t EmbreeScene::geometry_count() const { return impl_->geometries.size(); }
std::size_t EmbreeScene::triangle_count() const { return impl_->triangles; }

std::size_t EmbreeScene::stand_in_count() const {
  std::size_t n = 0;
  for (const auto& kept : impl_->stand_ins) n += kept.size();
  return n;
}

double EmbreeScene::stand_in_max_error_m() const {
  double worst = 0.0;
  for (const auto& kept : impl_->stand_ins) {
    for (const Impl::KeptStandIn& k : kept) worst = std::max(worst, k.error_m);
  }
  return worst;
}

}  // namespace cornfusion::sim
