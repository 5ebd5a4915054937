# Simulator tests (components/sim).

# ---- sensor models (cornfusion_sim_sensors) ------------------------------------------------------
cornfusion_gtest(test_sim_sensors SOURCES test_sim_sensors.cpp DEPS cornfusion_sim_sensors)
target_include_directories(test_sim_sensors PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# ---- end sensor models ---------------------------------------------------------------------------

# ---- field model and Embree scene (cornfusion_sim_scene) -----------------------------------------
cornfusion_gtest(test_sim_scene SOURCES test_sim_scene.cpp DEPS cornfusion_sim_scene)
cornfusion_gtest(test_sim_raster SOURCES test_sim_raster.cpp DEPS cornfusion_sim_scene cornfusion_sim_sensors)
# ---- end field model and Embree scene ------------------------------------------------------------

# ---- simulator component (cornfusion_sim_components) ---------------------------------------------
# Loads libcornfusion_sim_components.so from the build tree's lib/components by class name.
cornfusion_gtest(test_sim_component SOURCES test_sim_component.cpp
  DEPS cornfusion_runtime cornfusion_common cornfusion_msgs TIMEOUT 120)
add_dependencies(test_sim_component cornfusion_sim_components)
# ---- end simulator component ---------------------------------------------------------------------

# ---- the scenarios (cornfusion_sim + the shipped launch/config files) ----------------------------
cornfusion_gtest(test_sim_scenarios SOURCES test_sim_scenarios.cpp
  DEPS cornfusion_sim cornfusion_runtime opencv_imgproc TIMEOUT 300)
# The scenario launch files also start SensorSummary (components/demo), which the test loads too.
add_dependencies(test_sim_scenarios cornfusion_sim_components cornfusion_demo_components)
# ---- end scenarios -------------------------------------------------------------------------------
