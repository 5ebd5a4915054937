# Included by err_include_missing_arg.yaml: 'robot' has no default.
arguments:
  robot: {description: "which robot"}
processes:
  - name: needs
    components:
      - {class: cornfusion_test::ToySink, name: sink, namespace: $(arg robot)}
