# Error: $(env NAME) of an unset variable, without a default.
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySink
        name: sink
        namespace: $(env CORNFUSION_TEST_SURELY_UNSET_VAR)
