# Error: element 1 of the double list 'weights' is not a number.
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        parameters:
          weights: [0.5, half]
