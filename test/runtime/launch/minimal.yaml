# One process, one component; arguments for the override tests.
arguments:
  seed: 1
  rings: "[4, 5]"
  label: "007"
processes:
  - name: solo
    components:
      - class: cornfusion_test::ToySource
        name: source
        namespace: robot2/
        parameters: {seed: $(arg seed), rings: $(arg rings), label: $(arg label)}
