# Error inside a parameter file (config/bad_params.yaml: seed is not an int).
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySource
        name: source
        parameter_files: [config/bad_params.yaml]
