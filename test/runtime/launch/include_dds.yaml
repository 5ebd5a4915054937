# No dds: section of its own: the included file's (domain_id 7) applies to every process.
include:
  - file: common/sinks.yaml
processes:
  - name: main
    components:
      - {class: "::cornfusion_test::ToySink", name: sink}
