# Error: rate_hz 1000 is outside its declared range [0.1, 100].
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        parameters:
          rate_hz: 1000
