# Error: 1.5 for the int parameter 'seed'.
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        parameters: {rate_hz: 2, seed: 1.5}
