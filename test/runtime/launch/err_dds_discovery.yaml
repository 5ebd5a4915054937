# Error: 'broadcast' is not a dds discovery mode.
dds:
  domain_id: 3
  discovery: broadcast
processes:
  - name: p
    components:
      - {class: cornfusion_test::ToySink, name: sink}
