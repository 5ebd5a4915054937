# Error: err_cycle_a.yaml -> err_cycle_b.yaml -> err_cycle_a.yaml.
include:
  - file: err_cycle_b.yaml
processes:
  - name: a
    components:
      - {class: cornfusion_test::ToySink, name: a}
