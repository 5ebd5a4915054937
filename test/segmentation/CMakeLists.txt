# Segmentation tests (components/segmentation). The real-model tests read ../shared/data/yolov8n-seg/
# and skip with a message when it is absent.
set(CORNFUSION_YOLO_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data/yolov8n-seg")

# ---- segmentation backends (cornfusion_segmentation) ---------------------------------------------
cornfusion_gtest(test_segmentation_decode SOURCES test_segmentation_decode.cpp DEPS cornfusion_segmentation)
cornfusion_gtest(test_segmentation_yolo SOURCES test_segmentation_yolo.cpp
  DEPS cornfusion_segmentation opencv_imgcodecs TIMEOUT 300)
target_compile_definitions(test_segmentation_yolo PRIVATE CORNFUSION_YOLO_DATA_DIR="${CORNFUSION_YOLO_DATA_DIR}")
cornfusion_gtest(test_segmentation_oracle SOURCES test_segmentation_oracle.cpp DEPS cornfusion_segmentation)
# ---- end segmentation backends -------------------------------------------------------------------

# ---- segmentation component (cornfusion_segmentation_components) ---------------------------------
# Loads libcornfusion_segmentation_components.so (and the simulator's, for the oracle on simulated frames)
# from the build tree's lib/components by class name.
cornfusion_gtest(test_segmentation_component SOURCES test_segmentation_component.cpp
  DEPS cornfusion_runtime cornfusion_common cornfusion_msgs opencv_imgcodecs opencv_imgproc TIMEOUT 300)
target_compile_definitions(test_segmentation_component PRIVATE CORNFUSION_YOLO_DATA_DIR="${CORNFUSION_YOLO_DATA_DIR}")
add_dependencies(test_segmentation_component cornfusion_segmentation_components cornfusion_sim_components)
# ---- end segmentation component ------------------------------------------------------------------
