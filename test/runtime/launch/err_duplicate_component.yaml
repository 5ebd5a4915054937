# Error: two components named /sink (in different processes).
processes:
  - name: a
    components:
      - class: cornfusion_test::ToySink
        name: sink
  - name: b
    components:
      - class: cornfusion_test::ToySink
        name: sink
