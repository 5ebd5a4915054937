# Error: unknown component key 'remaps' (the key is 'remap').
processes:
  - name: p
    components:
      - class: cornfusion_test::ToySink
        name: sink
        remaps: {in: /other}
