// PCL's NDT (pcl::NormalDistributionsTransform: Magnusson's score, Newton steps with a More-Thuente
// line search, in double) behind the interface of ndt.hpp. PCL stays in src/pcl_ndt.cpp: this header
// has no PCL types. Uses resolution_m, min_points_per_voxel, outlier_ratio, max_iterations,
// pcl_step_size_m, translation_tolerance_m and rotation_tolerance_rad of RegistrationParams (PCL's
// own covariance regularisation, eigenvalue floor 0.01 of the largest, and its radius search of
// voxel centroids within resolution_m apply).
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "cornfusion/fusion/ndt.hpp"

namespace cornfusion::fusion {

/// Status: kOk if PCL reports convergence (hasConverged) with fewer than max_iterations iterations,
/// kNotConverged otherwise; kTooFewPoints / kNoOverlap checked before calling PCL as align_ndt_lm
/// does (PCL prints and returns early on those). score = -(PCL's transformation likelihood: its
/// score per source point, higher is better), so lower is better as for ndt_lm. A target whose
/// bounding box spans 2^31 voxels or more (PCL's int32 voxel index) is not handed to PCL:
/// kNotConverged with a message.
/// @throws std::invalid_argument as validate(), or if guess is not finite.
RegistrationResult align_pcl_ndt(const std::vector<Eigen::Vector3d>& target_m,
                                 const std::vector<Eigen::Vector3d>& source_m, const Eigen::Isometry3d& guess,
                                 const RegistrationParams& params);

}  // namespace cornfusion::fusion
