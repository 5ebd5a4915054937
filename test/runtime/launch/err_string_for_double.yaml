# Error: a word for the double parameter 'rate_hz'.
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        parameters:
          rate_hz: fast
