# Calibration tests (components/calibration).

# ---- calibration files (cornfusion_calibration) ------------------------------------------------
# Links the simulator's camera and rig models: the shipped config/calibration files must describe them.
cornfusion_gtest(test_calibration SOURCES test_calibration.cpp
  DEPS cornfusion_calibration cornfusion_sim_sensors cornfusion_sim_scene)
# ---- end calibration files ------------------------------------------------------------------------

# ---- CalibrationPublisher (cornfusion_calibration_components) ------------------------------------
cornfusion_gtest(test_calibration_component SOURCES test_calibration_component.cpp
  DEPS cornfusion_runtime cornfusion_common cornfusion_msgs)
add_dependencies(test_calibration_component cornfusion_calibration_components)
# ---- end CalibrationPublisher ---------------------------------------------------------------------
