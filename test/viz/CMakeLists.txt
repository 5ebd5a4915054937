# Image library tests (components/viz).
cornfusion_gtest(test_viz SOURCES test_viz.cpp DEPS cornfusion_viz opencv_imgproc opencv_imgcodecs)

# ---- the recognition overlay (cornfusion_viz_overlay) + OverlayPublisher ------------------------
cornfusion_gtest(test_recognition_overlay SOURCES test_recognition_overlay.cpp
  DEPS cornfusion_viz_overlay cornfusion_runtime cornfusion_common cornfusion_msgs)
add_dependencies(test_recognition_overlay cornfusion_viz_components)
# ---- end recognition overlay ------------------------------------------------------------------------
