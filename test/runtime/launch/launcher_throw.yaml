# test_launcher: a callback that throws, with the exit_process policy: the container exits non-zero.
dds:
  domain_id: 63
processes:
  - name: throwing
    diagnostics_period_s: 0
    components:
      - class: launcher_toys::Thrower
        name: thrower
        parameters: {after_s: 0.2}
        on_exception: exit_process
