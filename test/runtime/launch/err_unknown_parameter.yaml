# Error: unknown parameter 'rate' (declared: rate_hz, ...).
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        parameters:
          seed: 2
          rate: 5
