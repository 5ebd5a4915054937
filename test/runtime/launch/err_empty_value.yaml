# Error: 'threads:' without a value (reported at the key).
processes:
  - name: p
    threads:
    components:
      - {class: cornfusion_test::ToySink, name: sink}
