# test_launcher: invalid (an unknown parameter on line 9): corn launch exits 2 before any child starts.
processes:
  - name: talker
    components:
      - class: launcher_toys::Ticker
        name: ticker
        parameters:
          period_s: 0.1
          no_such_parameter: 1
