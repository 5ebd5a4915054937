# The corn-field simulator in its own process, configured by the rig (config/rig.yaml) and one scenario
# (config/scenarios/<scenario>.yaml). Included by the scenario launch files and by demo.yaml.
arguments:
  scenario: {description: "a file name of config/scenarios/ without .yaml"}
  seed: {default: "1", description: "field, wobble and sensor-noise seed"}
  free_running: {default: "false", description: "run sim time as fast as it computes (evaluation runs)"}
  exit_at_end: {default: "true", description: "stop the simulator's process when the scenario is over"}
  duration_s: {default: "0", description: "sim seconds to run (0 = to the scenario's end, or for ever)"}
  lockstep_topic: {default: "", description: "free-running: wait for each frame's acknowledgement on this topic (evaluation)"}
  # Sensor noise (the simulator's defaults: D435, TM16, BMI088), for sweeps.
  depth_rms_k_per_m: {default: "0.01", description: "depth RMS error = k z^2 [1/m]"}
  lidar_far_accuracy_m: {default: "0.02", description: "LiDAR accuracy (2 sigma) from 0.5 m [m]"}
  lidar_near_accuracy_m: {default: "0.05", description: "LiDAR accuracy (2 sigma) below 0.5 m [m]"}
  gyro_noise_density: {default: "0.00024", description: "gyro white noise density [rad/s/sqrt(Hz)]"}

processes:
  - name: sim
    use_sim_time: true
    required: $(arg exit_at_end)   # the simulator's end ends the launch
    components:
      - class: cornfusion::sim::FieldSimulator
        name: simulator
        parameter_files: [config/rig.yaml, config/scenarios/$(arg scenario).yaml]
        parameters:
          seed: $(arg seed)
          free_running: $(arg free_running)
          exit_at_end: $(arg exit_at_end)
          duration_s: $(arg duration_s)
          lockstep_topic: "$(arg lockstep_topic)"
          depth_rms_k_per_m: $(arg depth_rms_k_per_m)
          lidar_far_accuracy_m: $(arg lidar_far_accuracy_m)
          lidar_near_accuracy_m: $(arg lidar_near_accuracy_m)
          gyro_noise_density_radps_rthz: $(arg gyro_noise_density)
