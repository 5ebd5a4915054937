# Error: 'slow' is not a choice of 'mode' (fast | exact).
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        parameters:
          mode: slow
