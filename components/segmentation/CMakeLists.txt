# components/segmentation: leaf / stalk instance segmentation (DESIGN §5 step 3,
# docs/algorithms/segmentation.md).

# ---- segmentation backends (cornfusion_segmentation) ---------------------------------------------
# Pure algorithm library: YOLOv8-seg head decoding (yolo_decode.hpp), the OpenCV DNN backend
# (yolo_segmenter.hpp; cv::dnn stays in its .cpp), ONNX metadata (class names), the class map (YAML)
# and the ground-truth oracle with its error model (oracle.hpp).
cornfusion_library(cornfusion_segmentation
  SOURCES src/errors.cpp src/onnx_metadata.cpp src/yolo_decode.cpp src/yolo_segmenter.cpp src/class_map.cpp
    src/contours.cpp src/oracle.cpp
  DEPS cornfusion_common opencv_core opencv_imgproc
  PRIVATE_DEPS opencv_dnn yaml-cpp)
# ---- end segmentation backends -------------------------------------------------------------------

# ---- segmentation component (cornfusion_segmentation_components) ---------------------------------
# cornfusion::segmentation::Segmenter: backend yolov8_onnx or oracle -> /segmentation/instances.
cornfusion_component(cornfusion_segmentation_components SOURCES component.cpp
  DEPS cornfusion_segmentation cornfusion_common)
# ---- end segmentation component ------------------------------------------------------------------

# ---- corn-oracle-sweep ---------------------------------------------------------------------------
# The oracle's calibration tool (docs/algorithms/segmentation.md, "Calibration"): the leaf ICP of an evaluation
# launch file for several error-model variants, on frames rendered once. A developer tool, not installed.
add_executable(corn-oracle-sweep tools/oracle_sweep.cpp)
target_link_libraries(corn-oracle-sweep PRIVATE cornfusion_segmentation cornfusion_sim cornfusion_evaluation
  cornfusion_leaf_postprocess cornfusion_cli cornfusion_warnings)
# ---- end corn-oracle-sweep -----------------------------------------------------------------------
