# Parameters of cornfusion_test::ToySource (read by full.yaml; inline parameters override these).
rate_hz: 5
seed: 3
mode: exact
weights: [0.25, 0.75]
