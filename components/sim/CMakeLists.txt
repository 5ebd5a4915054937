# components/sim: the corn-field simulator (DESIGN §6).

# ---- sensor models (cornfusion_sim_sensors) ------------------------------------------------------
# Pure algorithm library: ray casts (RayCaster, ray_caster.hpp) -> RGB-D frames, LiDAR sweeps, IMU
# samples; the rig's extrinsics and the robot's trajectory. No DDS, no runtime headers.
cornfusion_library(cornfusion_sim_sensors
  SOURCES src/rig.cpp src/camera.cpp src/lidar.cpp src/imu.cpp src/trajectory.cpp
  DEPS Eigen3::Eigen opencv_core)
# ---- end sensor models ---------------------------------------------------------------------------

# ---- field model and Embree scene (cornfusion_sim_scene) -----------------------------------------
# Pure algorithm library: the seeded corn field (field.hpp), its triangle meshes (mesh.hpp) and the
# Embree 3 scene implementing RayCaster (scene.hpp). Embree stays out of the public headers.
find_package(embree 3 REQUIRED)
cornfusion_library(cornfusion_sim_scene
  SOURCES src/field.cpp src/mesh.cpp src/scene.cpp src/raster.cpp src/shadow_map.cpp
  DEPS Eigen3::Eigen
  PRIVATE_DEPS embree)
# ---- end field model and Embree scene ------------------------------------------------------------

# ---- one simulated run (cornfusion_sim) ----------------------------------------------------------
# Pure library: a scenario's field + scene + rig + motion + sensors stepped by sim time (simulation.hpp).
cornfusion_library(cornfusion_sim
  SOURCES src/simulation.cpp
  DEPS cornfusion_sim_scene cornfusion_sim_sensors cornfusion_ranging)
# ---- end one simulated run -----------------------------------------------------------------------

# ---- simulator component (cornfusion_sim_components) ---------------------------------------------
# cornfusion::sim::FieldSimulator: the field, rig and sensors above wired to the sensor topics, /clock,
# /tf_static and the ground truth (component.cpp).
cornfusion_component(cornfusion_sim_components SOURCES component.cpp
  DEPS cornfusion_sim cornfusion_common)
# ---- end simulator component ---------------------------------------------------------------------

# ---- corn sim (corn-sim) -------------------------------------------------------------------------
# `corn sim render SCENARIO --frame N`: `corn` runs corn-sim from its own directory for `corn sim ...`.
add_executable(corn-sim tools/corn_sim.cpp)
target_link_libraries(corn-sim PRIVATE cornfusion_sim cornfusion_viz cornfusion_cli cornfusion_warnings)
install(TARGETS corn-sim RUNTIME DESTINATION bin)
# ---- end corn sim --------------------------------------------------------------------------------
