// An analytic RayCaster for the sensor-model tests and benchmarks: planes, rectangular plates,
// spheres and vertical cylinders, intersected exactly in double precision.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "cornfusion/sim/ray_caster.hpp"

namespace cornfusion::sim::test {

struct Shape {
  enum Kind { kPlane, kPlate, kSphere, kCylinder } kind = kPlane;
  Eigen::Vector3d point{0.0, 0.0, 0.0};   ///< plane point / plate centre / sphere centre / cylinder axis point
  Eigen::Vector3d normal{0.0, 0.0, 1.0};  ///< plane and plate normal (unit)
  Eigen::Vector3d axis_u{1.0, 0.0, 0.0};  ///< plate in-plane axes (unit, orthogonal)
  Eigen::Vector3d axis_v{0.0, 1.0, 0.0};
  double half_u = 0.0, half_v = 0.0;      ///< plate half extents
  double radius = 0.0;                    ///< sphere / cylinder
  double z_min = -std::numeric_limits<double>::infinity();  ///< cylinder
  double z_max = std::numeric_limits<double>::infinity();
  uint32_t instance_id = 1;
  uint8_t object_class = 0;
  uint32_t plant_id = 0;
};

inline Shape plane(const Eigen::Vector3d& p, const Eigen::Vector3d& n, uint32_t id, uint8_t cls = 0) {
  Shape s;
  s.kind = Shape::kPlane;
  s.point = p;
  s.normal = n.normalized();
  s.instance_id = id;
  s.object_class = cls;
  return s;
}

inline Shape plate(const Eigen::Vector3d& c, const Eigen::Vector3d& n, const Eigen::Vector3d& u, double half_u,
                   double half_v, uint32_t id, uint8_t cls = 1) {
  Shape s;
  s.kind = Shape::kPlate;
  s.point = c;
  s.normal = n.normalized();
  s.axis_u = u.normalized();
  s.axis_v = s.normal.cross(s.axis_u);
  s.half_u = half_u;
  s.half_v = half_v;
  s.instance_id = id;
  s.object_class = cls;
  return s;
}

inline Shape sphere(const Eigen::Vector3d& c, double r, uint32_t id, uint8_t cls = 1) {
  Shape s;
  s.kind = Shape::kSphere;
  s.point = c;
  s.radius = r;
  s.instance_id = id;
  s.object_class = cls;
  return s;
}

inline Shape cylinder(double x, double y, double r, double z_min, double z_max, uint32_t id, uint8_t cls = 2) {
  Shape s;
  s.kind = Shape::kCylinder;
  s.point = Eigen::Vector3d(x, y, 0.0);
  s.radius = r;
  s.z_min = z_min;
  s.z_max = z_max;
  s.instance_id = id;
  s.object_class = cls;
  return s;
}

class AnalyticScene : public RayCaster {
 public:
  std::vector<Shape> shapes;

  void cast(const Eigen::Vector3f* origins, const Eigen::Vector3f* dirs, std::size_t n, float max_range_m,
            RayHit* hits) const override {
    for (std::size_t i = 0; i < n; ++i) hits[i] = cast_one(origins[i].cast<double>(), dirs[i].cast<double>(), max_range_m);
  }

  RayHit cast_one(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range) const {
    RayHit best;
    double best_t = max_range;
    Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
    const Shape* best_s = nullptr;
    for (const Shape& s : shapes) {
      double t = 0.0;
      Eigen::Vector3d nrm;
      if (intersect(s, o, d, t, nrm) && t <= best_t) {
        best_t = t;
        best_n = nrm;
        best_s = &s;
      }
    }
    if (best_s != nullptr) {
      if (best_n.dot(d) > 0.0) best_n = -best_n;
      best.hit = true;
      best.distance_m = static_cast<float>(best_t);
      best.normal_world = best_n.cast<float>();
      best.instance_id = best_s->instance_id;
      best.object_class = best_s->object_class;
      best.plant_id = best_s->plant_id;
    }
    return best;
  }

 private:
  static constexpr double kEps = 1e-9;

  static bool intersect(const Shape& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t,
                        Eigen::Vector3d& n) {
    switch (s.kind) {
      case Shape::kPlane:
      case Shape::kPlate: {
        const double dn = d.dot(s.normal);
        if (std::fabs(dn) < 1e-15) return false;
        t = (s.point - o).dot(s.normal) / dn;
        if (t <= kEps) return false;
        if (s.kind == Shape::kPlate) {
          const Eigen::Vector3d q = o + t * d - s.point;
          if (std::fabs(q.dot(s.axis_u)) > s.half_u || std::fabs(q.dot(s.axis_v)) > s.half_v) return false;
        }
        n = s.normal;
        return true;
      }
      case Shape::kSphere: {
        const Eigen::Vector3d oc = o - s.point;
        const double b = oc.dot(d);
        const double c = oc.squaredNorm() - s.radius * s.radius;
        const double disc = b * b - c;
        if (disc < 0.0) return false;
        const double sq = std::sqrt(disc);
        t = -b - sq;
        if (t <= kEps) t = -b + sq;
        if (t <= kEps) return false;
        n = (o + t * d - s.point).normalized();
        return true;
      }
      case Shape::kCylinder: {
        const double ox = o.x() - s.point.x(), oy = o.y() - s.point.y();
        const double a = d.x() * d.x() + d.y() * d.y();
        if (a < 1e-18) return false;
        const double b = ox * d.x() + oy * d.y();
        const double c = ox * ox + oy * oy - s.radius * s.radius;
        const double disc = b * b - a * c;
        if (disc < 0.0) return false;
        const double sq = std::sqrt(disc);
        for (double cand : {(-b - sq) / a, (-b + sq) / a}) {
          if (cand <= kEps) continue;
          const double z = o.z() + cand * d.z();
          if (z < s.z_min || z > s.z_max) continue;
          t = cand;
          n = Eigen::Vector3d(ox + cand * d.x(), oy + cand * d.y(), 0.0).normalized();
          return true;
        }
        return false;
      }
    }
    return false;
  }
};

}  // namespace cornfusion::sim::test
