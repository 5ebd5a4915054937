# components/viz: pictures a person can judge (DESIGN: `corn sim render`, the docs' figures, later
# recognition overlays). Plain library on OpenCV + Eigen: no DDS, no runtime headers, and none of the
# simulator's (its images come in as cv::Mat, its clouds as plain arrays).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
cornfusion_library(cornfusion_viz
  SOURCES src/colormap.cpp src/depth.cpp src/instances.cpp src/birds_eye.cpp src/overlay.cpp
          src/tiles.cpp src/png.cpp
  DEPS Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)

# ---- the recognition overlay (cornfusion_viz_overlay) + OverlayPublisher ------------------------
# Draws InstanceSets (cornfusion_common) on images: kept apart so cornfusion_viz stays free of messages.
cornfusion_library(cornfusion_viz_overlay
  SOURCES src/recognition_overlay.cpp
  DEPS cornfusion_viz cornfusion_common
  PRIVATE_DEPS opencv_imgproc)
cornfusion_component(cornfusion_viz_components SOURCES component.cpp
  DEPS cornfusion_viz_overlay cornfusion_common)
# ---- end recognition overlay ------------------------------------------------------------------------
