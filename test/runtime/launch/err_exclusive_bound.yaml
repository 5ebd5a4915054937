# Error: fov_deg must be < 180 (an exclusive bound).
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        parameters:
          fov_deg: 180
