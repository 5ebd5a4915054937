# Image library tests (components/viz).
cornfusion_gtest(test_viz SOURCES test_viz.cpp DEPS cornfusion_viz opencv_imgproc opencv_imgcodecs)
