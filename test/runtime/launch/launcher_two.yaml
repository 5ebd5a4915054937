# test_launcher: a ticker in one process, a counting sink in another; they meet on /launcher/chatter.
arguments:
  domain: 60
  respawn: false
dds:
  domain_id: $(arg domain)
processes:
  - name: talker
    diagnostics_period_s: 0
    components:
      - class: launcher_toys::Ticker
        name: ticker
        parameters: {period_s: 0.02}
        remap: {out: /launcher/chatter}
  - name: listener
    diagnostics_period_s: 0
    respawn: $(arg respawn)
    respawn_delay_s: 0.2
    components:
      - class: launcher_toys::Sink
        name: sink
        parameters: {report_every: 5}
        remap: {in: /launcher/chatter}
