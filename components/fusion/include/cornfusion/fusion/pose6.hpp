// The 6-DoF pose of the registration (paper eqs. 7-8): p = [t_x, t_y, t_z, phi_x, phi_y, phi_z],
// T(p, u) = R(phi) u + t with R = R_x(phi_x) R_y(phi_y) R_z(phi_z) (rotations about the fixed x, y, z
// axes applied z first). Written out this is the paper's eq. 8 matrix except for its typo in entry
// (2,2): c_x c_z - s_x s_y s_z (printed: c_x c_z - s_x s_y c_z). R is built from Eigen angle-axis
// products, never from the printed matrix. PCL's NDT uses the same parameterisation.
#pragma once

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace cornfusion::fusion {

using Pose6 = Eigen::Matrix<double, 6, 1>;  ///< [t_x, t_y, t_z] m, [phi_x, phi_y, phi_z] rad

/// R_x(phi_x) R_y(phi_y) R_z(phi_z).
Eigen::Matrix3d rotation_xyz(const Eigen::Vector3d& phi_rad);

/// The rigid transform of p (eq. 8 with the typo fixed).
Eigen::Isometry3d to_isometry(const Pose6& p);

/// The p of a rigid transform: phi_y = asin(R(0,2)), phi_x = atan2(-R(1,2), R(2,2)),
/// phi_z = atan2(-R(0,1), R(0,0)). Unique for |phi_y| < pi/2; at phi_y = +-pi/2 (gimbal lock) one of
/// the equivalent (phi_x, phi_z) is returned. @pre T's linear part is a rotation.
Pose6 to_pose6(const Eigen::Isometry3d& T);

/// First and second derivatives of R(phi) with respect to phi: dR[i] = dR/dphi_i, and
/// d2R[i][j] = d2R/(dphi_i dphi_j) (symmetric).
struct RotationDerivatives {
  std::array<Eigen::Matrix3d, 3> dR;
  std::array<std::array<Eigen::Matrix3d, 3>, 3> d2R;
};
RotationDerivatives rotation_derivatives(const Eigen::Vector3d& phi_rad);

}  // namespace cornfusion::fusion
