# Error: unknown component class.
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySorce
        name: source
