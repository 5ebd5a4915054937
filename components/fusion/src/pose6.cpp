#include "cornfusion/fusion/pose6.hpp"

#include <algorithm>
#include <cmath>

namespace cornfusion::fusion {

namespace {

Eigen::Matrix3d axis_rotation(int axis, double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

/// [e_axis]x: d/dtheta R_axis(theta) = R_axis(theta) [e_axis]x.
Eigen::Matrix3d hat(int axis) {
  const Eigen::Vector3d e = Eigen::Vector3d::Unit(axis);
  Eigen::Matrix3d K;
  K << 0.0, -e.z(), e.y(), e.z(), 0.0, -e.x(), -e.y(), e.x(), 0.0;
  return K;
}

}  // namespace

Eigen::Matrix3d rotation_xyz(const Eigen::Vector3d& phi_rad) {
  return (Eigen::AngleAxisd(phi_rad.x(), Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(phi_rad.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(phi_rad.z(), Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

Eigen::Isometry3d to_isometry(const Pose6& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotation_xyz(p.tail<3>());
  T.translation() = p.head<3>();
  return T;
}

Pose6 to_pose6(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d& R = T.linear();
  Pose6 p;
  p.head<3>() = T.translation();
  p[4] = std::asin(std::clamp(R(0, 2), -1.0, 1.0));
  if (std::abs(R(0, 2)) < 1.0 - 1e-12) {
    p[3] = std::atan2(-R(1, 2), R(2, 2));
    p[5] = std::atan2(-R(0, 1), R(0, 0));
  } else {  // gimbal lock: only phi_x +- phi_z is determined; put it all in phi_x
    p[3] = std::atan2(R(2, 1), R(1, 1));
    p[5] = 0.0;
  }
  return p;
}

RotationDerivatives rotation_derivatives(const Eigen::Vector3d& phi_rad) {
  // Per axis a: R_a, its first derivative R_a K_a and its second R_a K_a K_a.
  std::array<std::array<Eigen::Matrix3d, 3>, 3> f;  // f[a][order]
  for (int a = 0; a < 3; ++a) {
    const Eigen::Matrix3d R = axis_rotation(a, phi_rad[a]);
    const Eigen::Matrix3d K = hat(a);
    f[static_cast<std::size_t>(a)] = {R, R * K, R * K * K};
  }
  // R = Rx Ry Rz; differentiate each factor by how often its axis occurs in (i, j).
  auto product = [&](int ox, int oy, int oz) {
    return Eigen::Matrix3d(f[0][static_cast<std::size_t>(ox)] * f[1][static_cast<std::size_t>(oy)] *
                           f[2][static_cast<std::size_t>(oz)]);
  };
  RotationDerivatives d;
  for (int i = 0; i < 3; ++i) {
    std::array<int, 3> o{0, 0, 0};
    ++o[static_cast<std::size_t>(i)];
    d.dR[static_cast<std::size_t>(i)] = product(o[0], o[1], o[2]);
    for (int j = 0; j < 3; ++j) {
      std::array<int, 3> o2 = o;
      ++o2[static_cast<std::size_t>(j)];
      d.d2R[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = product(o2[0], o2[1], o2[2]);
    }
  }
  return d;
}

}  // namespace cornfusion::fusion
