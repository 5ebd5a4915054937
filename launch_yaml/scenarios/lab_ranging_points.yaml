# Scenario lab_ranging_points: the simulator runs config/scenarios/lab_ranging_points.yaml (what it reproduces is described there and
# in docs/simulator.md). The pipeline stages join this graph as they land; for now a second process
# prints one line per LiDAR sweep about every stream it receives over Fast DDS.
#   corn launch launch_yaml/scenarios/lab_ranging_points.yaml [seed:=2] [free_running:=true]
#   corn sim render lab_ranging_points --frame 0
arguments:
  seed: {default: "1", description: "field, wobble and sensor-noise seed"}
  free_running: {default: "false", description: "run sim time as fast as it computes"}
  duration_s: {default: "0", description: "sim seconds to run (0 = to the scenario's end)"}

include:
  - file: ../include/simulator.yaml
    args: {scenario: lab_ranging_points, seed: $(arg seed), free_running: $(arg free_running), duration_s: $(arg duration_s)}

processes:
  - name: perception
    use_sim_time: true
    components:
      - class: cornfusion::demo::SensorSummary
        name: summary
