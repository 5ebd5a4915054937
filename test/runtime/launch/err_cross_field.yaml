# Error: max_m 0.2 is below min_m 0.5 (a check over two parameters, reported at max_m).
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        parameters:
          min_m: 0.5
          max_m: 0.2
