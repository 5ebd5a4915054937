# Error: 'sensor' is not a QoS profile.
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        qos:
          /lidar/points: {profile: sensor, depth: 5}
