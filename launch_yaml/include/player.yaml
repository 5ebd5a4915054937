# A recording played in place of the simulator: include this instead of include/simulator.yaml (one line, the
# file) and everything downstream (sim time from the recorded /clock, topics, QoS) stays as it is.
#   include:
#     - file: ../include/player.yaml
#       args: {file: run.mcap}
arguments:
  file: {description: "the MCAP recording to play"}
  rate: {default: "1.0", description: "playback speed"}
  loop: {default: "false", description: "start again at the end"}
  exit_at_end: {default: "true", description: "stop the player's process (and the launch) at the end of the file"}

processes:
  - name: sim
    use_sim_time: true
    required: $(arg exit_at_end)
    components:
      - class: cornfusion::recording::Player
        name: player
        parameters: {file: $(arg file), rate: $(arg rate), loop: $(arg loop), exit_at_end: $(arg exit_at_end)}
