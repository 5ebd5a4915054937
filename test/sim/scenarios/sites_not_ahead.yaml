# A simulator launch whose scenario file (config/scenarios/sites_not_ahead.yaml) has a mistake: the loader must name it.
processes:
  - name: sim
    components:
      - class: cornfusion::sim::FieldSimulator
        name: simulator
        parameter_files: [config/scenarios/sites_not_ahead.yaml]
