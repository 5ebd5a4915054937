# The default graph of `make run`: the corn-field simulator drives the robot along an inter-row
# (config/scenarios/drive.yaml) and publishes the RGB-D camera, the 16-line LiDAR, the IMU and the ground
# truth; the recognition stages (include/recognition.yaml) and fusion, stalks and ranging (include/fusion.yaml)
# run in their own processes, talking over Fast DDS; the summary prints one line per LiDAR sweep: what the
# sensors delivered, what the pipeline ranged (/corn/features) and the truth beside it.
#   corn launch launch_yaml/demo.yaml --duration 10 [seed:=2] [scenario:=field_row]
arguments:
  scenario: {default: "drive", description: "a file name of config/scenarios/ without .yaml"}
  seed: {default: "1", description: "field, wobble and sensor-noise seed"}

include:
  - file: include/simulator.yaml
    args: {scenario: $(arg scenario), seed: $(arg seed)}
  - file: include/recognition.yaml
    args: {seed: $(arg seed)}
  - file: include/fusion.yaml

processes:
  - name: summary
    use_sim_time: true
    components:
      - class: cornfusion::demo::SensorSummary
        name: summary
