# Error: $(arg sed) names no declared argument.
arguments:
  seed: 1
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        parameters:
          seed: $(arg sed)
