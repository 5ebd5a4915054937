# Error: min_m 2 is above max_m's default 1 (the check's key is set nowhere: reported at the component).
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        parameters:
          min_m: 2.0
