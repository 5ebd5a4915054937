# components/evaluation: metrics against the simulator's ground truth and the report files
# (docs/algorithms/evaluation.md).

# ---- metrics and reports (cornfusion_evaluation) ------------------------------------------------
find_package(nlohmann_json REQUIRED)
cornfusion_library(cornfusion_evaluation
  SOURCES src/icp.cpp src/report.cpp src/ranging_error.cpp src/stalk_scoring.cpp src/row_scoring.cpp src/plots.cpp
  DEPS cornfusion_common opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
# ---- end metrics and reports --------------------------------------------------------------------

# ---- the Evaluator component (cornfusion_evaluation_components) --------------------------------
cornfusion_component(cornfusion_evaluation_components SOURCES component.cpp
  DEPS cornfusion_evaluation cornfusion_common)
# ---- end Evaluator component --------------------------------------------------------------------

# ---- corn eval (corn-eval) ------------------------------------------------------------------------
# `corn eval SCENARIO`: `corn` runs corn-eval from its own directory for `corn eval ...`.
add_executable(corn-eval tools/corn_eval.cpp)
target_link_libraries(corn-eval PRIVATE cornfusion_cli nlohmann_json::nlohmann_json cornfusion_warnings)
add_dependencies(corn-eval cornfusion_evaluation_components)
install(TARGETS corn-eval RUNTIME DESTINATION bin)
# ---- end corn eval --------------------------------------------------------------------------------
