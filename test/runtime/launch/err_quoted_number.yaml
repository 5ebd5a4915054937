# Error: a quoted "4" is a string, not the int parameter 'count'.
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        parameters:
          count: "4"
