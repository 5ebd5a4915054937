# The default graph of `make run`. Until the corn-field simulator lands, the input is an analytic
# 16-ring LiDAR scan of a corn row (cornfusion::demo::RowScanSource) and the output a readable
# per-frame summary. Two processes, so the scan crosses Fast DDS (shared memory) between them.
#   corn launch launch_yaml/demo.yaml --duration 10 [speed_mps:=0.2]
arguments:
  speed_mps: {default: "0.1", description: "robot speed along the row [m/s]"}
  rate_hz: {default: "10", description: "LiDAR scans per second"}

processes:
  - name: sensors
    components:
      - class: cornfusion::demo::RowScanSource
        name: lidar
        parameters:
          rate_hz: $(arg rate_hz)
          speed_mps: $(arg speed_mps)
          row_spacing_m: 0.6
          plant_spacing_m: 0.4
  - name: perception
    components:
      - class: cornfusion::demo::ScanPrinter
        name: summary
