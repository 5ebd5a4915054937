# Error: YAML syntax (an unclosed flow sequence).
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        parameters: {weights: [1, 2}
