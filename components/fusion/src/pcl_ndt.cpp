#include "cornfusion/fusion/pcl_ndt.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/ndt.h>

namespace cornfusion::fusion {

namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr to_cloud(const std::vector<Eigen::Vector3d>& points, std::size_t& non_finite) {
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->reserve(points.size());
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3f f = p.cast<float>();
    if (!f.allFinite()) {
      ++non_finite;
      continue;
    }
    cloud->push_back(pcl::PointXYZ(f.x(), f.y(), f.z()));
  }
  return cloud;
}

}  // namespace

RegistrationResult align_pcl_ndt(const std::vector<Eigen::Vector3d>& target_m,
                                 const std::vector<Eigen::Vector3d>& source_m, const Eigen::Isometry3d& guess,
                                 const RegistrationParams& params) {
  validate(params);
  if (!guess.matrix().allFinite()) throw std::invalid_argument("registration: the initial guess is not finite");
  RegistrationResult r;
  r.T_target_source = guess;
  r.pose = to_pose6(guess);
  const auto target = to_cloud(target_m, r.num_non_finite);
  const auto source = to_cloud(source_m, r.num_non_finite);
  r.num_source_points = source->size();

  // The usable voxels and the overlap as ndt_lm counts them (PCL logs and returns early on these).
  RegistrationParams grid_params = params;
  grid_params.neighbour_voxels = "direct27";
  const NdtTarget grid(target_m, grid_params);
  r.num_target_voxels = grid.cells().size();
  if (r.num_source_points < static_cast<std::size_t>(params.min_source_points) ||
      r.num_target_voxels < static_cast<std::size_t>(params.min_target_voxels)) {
    r.status = RegistrationStatus::kTooFewPoints;
    r.message = std::to_string(r.num_source_points) + " source points, " + std::to_string(r.num_target_voxels) +
                " target voxels";
    return r;
  }
  std::vector<std::size_t> near;
  for (const Eigen::Vector3d& u : source_m) {
    if (!u.allFinite()) continue;
    grid.near_cells(guess * u, "direct27", near);
    if (!near.empty()) ++r.num_scored_points;
  }
  if (r.num_scored_points == 0) {
    r.status = RegistrationStatus::kNoOverlap;
    r.message = "no source point falls near a target voxel at the initial guess";
    return r;
  }

  // PCL's covariance grid indexes voxels with int32 over the target's bounding box; beyond that it
  // logs a warning and builds nothing.
  {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (const auto& q : *target) {
      lo = lo.cwiseMin(q.getVector3fMap().cast<double>());
      hi = hi.cwiseMax(q.getVector3fMap().cast<double>());
    }
    const Eigen::Vector3d cells = ((hi - lo) / params.resolution_m).array().floor() + 1.0;
    if (!(cells.prod() < static_cast<double>(std::numeric_limits<int32_t>::max()))) {
      r.status = RegistrationStatus::kNotConverged;
      r.message = "pcl_ndt: the target spans more voxels than PCL can index (2^31); not run";
      return r;
    }
  }

  pcl::NormalDistributionsTransform<pcl::PointXYZ, pcl::PointXYZ, double> ndt;
  ndt.setResolution(params.resolution_m);
  ndt.setStepSize(params.pcl_step_size_m);
  ndt.setOulierRatio(params.outlier_ratio);  // sic: PCL 1.13's spelling
  ndt.setMinPointPerVoxel(static_cast<unsigned int>(params.min_points_per_voxel));
  ndt.setMaximumIterations(params.max_iterations);
  // PCL compares its epsilon with the squared translation of the last step, and the rotation epsilon
  // with the cosine of its angle.
  ndt.setTransformationEpsilon(params.translation_tolerance_m * params.translation_tolerance_m);
  ndt.setTransformationRotationEpsilon(std::cos(params.rotation_tolerance_rad));
  ndt.setInputTarget(target);
  ndt.setInputSource(source);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  ndt.align(aligned, guess.matrix());

  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Matrix4d M = ndt.getFinalTransformation();
  // Re-orthonormalise (PCL composes increments in float point clouds).
  const Eigen::Quaterniond q(M.topLeftCorner<3, 3>());
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = M.topRightCorner<3, 1>();
  r.T_target_source = T;
  r.pose = to_pose6(T);
  r.iterations = ndt.getFinalNumIteration();
  r.score = -ndt.getTransformationLikelihood();
  r.converged = ndt.hasConverged() && r.iterations < params.max_iterations;
  r.status = r.converged ? RegistrationStatus::kOk : RegistrationStatus::kNotConverged;
  if (!r.converged) r.message = "PCL NDT: no convergence in " + std::to_string(r.iterations) + " iterations";
  return r;
}

}  // namespace cornfusion::fusion
