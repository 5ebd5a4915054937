# The corn-field simulator (cornfusion::sim::FieldSimulator) driving a sim-time graph: it publishes
# /clock, the RGB-D camera, the 16-line LiDAR, the IMU, /tf_static and the ground truth; a printer in a
# second process (so the cloud crosses Fast DDS) summarises every LiDAR sweep.
#   corn launch launch_yaml/sim_demo.yaml --duration 10 [seed:=2] [speed_mps:=0.2] [free_running:=true]
arguments:
  seed: {default: "1", description: "field, wobble and sensor-noise seed"}
  speed_mps: {default: "0.1", description: "robot speed along the inter-row [m/s]"}
  free_running: {default: "false", description: "run sim time as fast as it computes"}
  camera_width: {default: "640", description: "colour / depth image width [px]"}
  camera_height: {default: "480", description: "colour / depth image height [px]"}

processes:
  - name: sim
    use_sim_time: true
    components:
      - class: cornfusion::sim::FieldSimulator
        name: simulator
        parameters:
          seed: $(arg seed)
          speed_mps: $(arg speed_mps)
          free_running: $(arg free_running)
          camera_width: $(arg camera_width)
          camera_height: $(arg camera_height)
  - name: perception
    use_sim_time: true
    components:
      - class: cornfusion::demo::ScanPrinter
        name: summary
