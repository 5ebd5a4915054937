# components/calibration: calibration files in the formats users have (ROS camera_info YAML, frame-pair
# extrinsics YAML), validated with file:line errors, and a component publishing them (docs/calibration.md).

# ---- calibration files (cornfusion_calibration) ------------------------------------------------
cornfusion_library(cornfusion_calibration
  SOURCES src/calibration_files.cpp
  DEPS cornfusion_common Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp)
# ---- end calibration files ------------------------------------------------------------------------

# ---- CalibrationPublisher (cornfusion_calibration_components) ------------------------------------
cornfusion_component(cornfusion_calibration_components SOURCES component.cpp
  DEPS cornfusion_calibration cornfusion_common)
# ---- end CalibrationPublisher ---------------------------------------------------------------------
