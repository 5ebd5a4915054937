# test_launcher: a container whose component ends the process (exit code 3) shortly after start.
arguments:
  domain: 63
  respawn: false
  max_respawns: 10
  mode: exit
dds:
  domain_id: $(arg domain)
processes:
  - name: crashy
    diagnostics_period_s: 0
    respawn: $(arg respawn)
    respawn_delay_s: 0.1
    max_respawns: $(arg max_respawns)
    components:
      - class: launcher_toys::Crasher
        name: crasher
        parameters: {after_s: 0.3, mode: $(arg mode)}
