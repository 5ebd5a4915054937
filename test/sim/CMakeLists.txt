# Simulator tests (components/sim).

# ---- sensor models (cornfusion_sim_sensors) ------------------------------------------------------
cornfusion_gtest(test_sim_sensors SOURCES test_sim_sensors.cpp DEPS cornfusion_sim_sensors)
target_include_directories(test_sim_sensors PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# ---- end sensor models ---------------------------------------------------------------------------

# ---- field model and Embree scene (cornfusion_sim_scene) -----------------------------------------
cornfusion_gtest(test_sim_scene SOURCES test_sim_scene.cpp DEPS cornfusion_sim_scene)
# ---- end field model and Embree scene ------------------------------------------------------------
