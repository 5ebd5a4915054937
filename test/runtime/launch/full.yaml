# Every feature of the launch schema (test_launch: LaunchFile.LoadsEveryFeature).
# Run with rate:=12 seed:=42 and CORNFUSION_TEST_ROBOT_NS=/robot1.
arguments:
  duration_s: {default: "20", description: "how long the demo runs"}
  seed: 1
  robot_ns: $(env CORNFUSION_TEST_ROBOT_NS /robot_default)
  frame: {default: $(env CORNFUSION_TEST_SURELY_UNSET_VAR base_link)}
  rate: {description: "required: given on the command line"}
include:
  - file: common/sinks.yaml
    args: {sink_ns: $(arg robot_ns), depth: "3"}
dds:
  enabled: true
  domain_id: 7
  discovery: peers
  initial_peers: [10.0.0.2, 10.0.0.3]
  interfaces: [10.0.0.1]
  transport: udp
  shm_segment_mb: 32
strict_graph: true
processes:
  - name: perception
    threads: 2
    use_sim_time: true
    diagnostics_period_s: 0.5
    respawn: true
    respawn_delay_s: 2.5
    max_respawns: 3
    components:
      - class: cornfusion_test::ToySource
        name: source
        namespace: $(arg robot_ns)
        parameter_files: [config/toy_source.yaml]
        parameters: {seed: $(arg seed), rate_hz: $(arg rate), frames: [$(arg frame), camera], rings: [1, 0x10], count: 4}
        remap: {out: /fused/out, /camera/color/image_raw: /camera/rect/image}
        qos:
          out: {profile: sensor_data, depth: 2, deadline_s: 0.2}
          /lidar/points: {profile: latched, reliability: best_effort, history: keep_all, durability: volatile}
          status: sensor_data
        on_exception: stop_component
        concurrency: reentrant
      - class: cornfusion_test::ToySink
        name: sink
