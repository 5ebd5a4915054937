# Included by full.yaml: a second process, with its own arguments.
arguments:
  sink_ns: /
  depth: 10
dds:
  domain_id: 7
processes:
  - name: sinks
    components:
      - class: cornfusion_test::ToySink
        name: sink
        namespace: $(arg sink_ns)/sinks
        qos: {in: {depth: $(arg depth)}}
