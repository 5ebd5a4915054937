# demo: the interim summary printer of make run (SensorSummary, launch_yaml/demo.yaml) until the pipeline's
# outputs replace it, and the analytic row scan + printer of the first demo (RowScanSource, ScanPrinter).
cornfusion_library(cornfusion_demo SOURCES src/row_scan.cpp DEPS Eigen3::Eigen)
cornfusion_component(cornfusion_demo_components SOURCES component.cpp DEPS cornfusion_demo cornfusion_common)
