#include "cornfusion/common/transform.hpp"

#include <cmath>

namespace cornfusion::common {

std::optional<Eigen::Isometry3d> to_isometry(const geometry_msgs::msg::Transform& t) {
  const Eigen::Quaterniond q(t.rotation().w(), t.rotation().x(), t.rotation().y(), t.rotation().z());
  const Eigen::Vector3d p(t.translation().x(), t.translation().y(), t.translation().z());
  const double n = q.norm();
  if (!std::isfinite(n) || n < 1e-9 || !p.allFinite()) return std::nullopt;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = p;
  return T;
}

geometry_msgs::msg::Transform to_transform_msg(const Eigen::Isometry3d& T) {
  geometry_msgs::msg::Transform m;
  m.translation().x(T.translation().x());
  m.translation().y(T.translation().y());
  m.translation().z(T.translation().z());
  const Eigen::Quaterniond q(T.linear());
  m.rotation().w(q.w());
  m.rotation().x(q.x());
  m.rotation().y(q.y());
  m.rotation().z(q.z());
  return m;
}

}  // namespace cornfusion::common
