# Error inside an included file (common/err_child.yaml).
processes:
  - name: a
    components:
      - {class: cornfusion_test::ToySink, name: a}
include:
  - file: common/err_child.yaml
