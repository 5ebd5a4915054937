# Error: the key 'name' twice in one mapping.
processes:
  - name: a
    name: b
    components:
      - {class: cornfusion_test::ToySink, name: one}
