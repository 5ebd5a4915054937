# Error: the parameter file sets max_m below min_m.
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        parameter_files: [config/cross_field.yaml]
