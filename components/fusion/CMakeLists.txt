# components/fusion: depth downsampling, per-sensor NDT registration, IMU gyro integration and the
# optimal confidence fusion (DESIGN §5 steps 8-11, docs/algorithms/fusion.md).

# ---- fusion algorithms (cornfusion_fusion) -------------------------------------------------------
# Pure algorithm library on Eigen. PCL (the pcl_ndt alternative) only inside src/pcl_ndt.cpp.
find_package(PCL 1.13 REQUIRED COMPONENTS common registration)
cornfusion_library(cornfusion_fusion
  SOURCES src/voxel_nearest.cpp src/pose6.cpp src/ndt.cpp src/pcl_ndt.cpp src/gyro_integration.cpp
    src/confidence_fusion.cpp src/object_noise.cpp src/motion_fusion.cpp
  DEPS Eigen3::Eigen
  PRIVATE_DEPS pcl_common pcl_registration)
# GCC 12 reports a false maybe-uninitialized inside Eigen's JacobiSVD as PCL's NDT template
# (instantiated in this file) uses it; the warning is about PCL's / Eigen's code, not ours.
set_source_files_properties(src/pcl_ndt.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
# The parameter validator and base binder (header-only, cornfusion/common/param_validator.hpp,
# base_binder.hpp; motion_fusion.hpp includes the latter); nothing of common is linked.
target_include_directories(cornfusion_fusion PUBLIC ${PROJECT_SOURCE_DIR}/components/common/include)
# ---- end fusion algorithms -----------------------------------------------------------------------

# ---- fusion component ----------------------------------------------------------------------------
# cornfusion::fusion::MotionFusion: object points + IMU slice + /tf_static -> /fusion/motion (MotionEstimate:
# registration per sensor, IMU comparison, confidence weights) and /fusion/obstacles (fused cloud).
cornfusion_component(cornfusion_fusion_component SOURCES component.cpp
  DEPS cornfusion_fusion cornfusion_projection cornfusion_common)
# ---- end fusion component ------------------------------------------------------------------------
