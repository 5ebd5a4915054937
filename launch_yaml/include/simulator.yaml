# The corn-field simulator in its own process, configured by the rig (config/rig.yaml) and one scenario
# (config/scenarios/<scenario>.yaml). Included by the scenario launch files and by demo.yaml.
arguments:
  scenario: {description: "a file name of config/scenarios/ without .yaml"}
  seed: {default: "1", description: "field, wobble and sensor-noise seed"}
  free_running: {default: "false", description: "run sim time as fast as it computes (evaluation runs)"}
  exit_at_end: {default: "true", description: "stop the simulator's process when the scenario is over"}
  duration_s: {default: "0", description: "sim seconds to run (0 = to the scenario's end, or for ever)"}
  lockstep_topic: {default: "", description: "free-running: wait for each frame's acknowledgement on this topic (evaluation)"}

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
