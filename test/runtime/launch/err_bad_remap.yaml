# Error: a remap target that is not a valid topic name.
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySink
        name: sink
        remap: {in: /camera//image}
