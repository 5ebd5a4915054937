# components/viz: pictures a person can judge (DESIGN: `corn sim render`, the docs' figures, later
# recognition overlays). Plain library on OpenCV + Eigen: no DDS, no runtime headers, and none of the
# simulator's (its images come in as cv::Mat, its clouds as plain arrays).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
cornfusion_library(cornfusion_viz
  SOURCES src/colormap.cpp src/depth.cpp src/instances.cpp src/birds_eye.cpp src/overlay.cpp
          src/tiles.cpp src/png.cpp
  DEPS Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)
