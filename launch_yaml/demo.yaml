# The default graph of `make run`: the corn-field simulator drives the robot along an inter-row
# (config/scenarios/drive.yaml) and publishes the RGB-D camera, the 16-line LiDAR, the IMU and the ground
# truth; a second process receives them over Fast DDS and prints one line per LiDAR sweep. The pipeline's
# stages join this graph as they land (recognition, fusion and ranging, stalks), replacing the summary.
#   corn launch launch_yaml/demo.yaml --duration 10 [seed:=2] [scenario:=field_row]
arguments:
  scenario: {default: "drive", description: "a file name of config/scenarios/ without .yaml"}
  seed: {default: "1", description: "field, wobble and sensor-noise seed"}

include:
  - file: include/simulator.yaml
    args: {scenario: $(arg scenario), seed: $(arg seed)}

processes:
  - name: perception
    use_sim_time: true
    components:
      - class: cornfusion::demo::SensorSummary
        name: summary
