# test_launcher: a sink whose input nobody publishes (a graph-check problem).
dds:
  domain_id: 67
processes:
  - name: lonely
    diagnostics_period_s: 0
    components:
      - class: launcher_toys::Sink
        name: sink
        remap: {in: /launcher/nobody_publishes_this}
