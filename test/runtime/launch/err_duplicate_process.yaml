# Error: two processes named 'a'.
processes:
  - name: a
    components:
      - {class: cornfusion_test::ToySink, name: one}
  - name: a
    components:
      - {class: cornfusion_test::ToySink, name: two}
