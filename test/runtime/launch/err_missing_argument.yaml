# Error: the required argument 'robot' is not given.
arguments:
  seed: 1
  robot: {description: "which robot"}
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySink
        name: sink
        namespace: $(arg robot)
