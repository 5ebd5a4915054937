# demo: an analytic row scan and a per-frame printer — the interim demo graph (launch_yaml/demo.yaml)
# until the field simulator exists.
cornfusion_library(cornfusion_demo SOURCES src/row_scan.cpp DEPS Eigen3::Eigen)
cornfusion_component(cornfusion_demo_components SOURCES component.cpp DEPS cornfusion_demo cornfusion_common)
