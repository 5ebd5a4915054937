# Included by err_cycle_a.yaml, and includes it back.
include:
  - file: err_cycle_a.yaml
processes:
  - name: b
    components:
      - {class: cornfusion_test::ToySink, name: b}
