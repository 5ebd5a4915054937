# Evaluation tests (components/evaluation).

# ---- metrics (cornfusion_evaluation) ---------------------------------------------------------------
cornfusion_gtest(test_evaluation_icp SOURCES test_icp.cpp test_ranging_error.cpp DEPS cornfusion_evaluation)
cornfusion_gtest(test_evaluation_stalks SOURCES test_stalk_scoring.cpp DEPS cornfusion_evaluation)
# Row lines and odometry against the truth; fit_rows() checks the sign conventions.
cornfusion_gtest(test_evaluation_rows SOURCES test_row_scoring.cpp DEPS cornfusion_evaluation cornfusion_stalks)
# The report's PNG plots.
cornfusion_gtest(test_evaluation_plots SOURCES test_plots.cpp DEPS cornfusion_evaluation opencv_imgcodecs)
# ---- end metrics ---------------------------------------------------------------------------------------

# ---- the Evaluator component (cornfusion_evaluation_components) --------------------------------
find_package(nlohmann_json REQUIRED)
cornfusion_gtest(test_evaluator_component SOURCES test_evaluator_component.cpp
  DEPS cornfusion_runtime cornfusion_common cornfusion_msgs nlohmann_json::nlohmann_json opencv_core)
add_dependencies(test_evaluator_component cornfusion_evaluation_components)
# ---- end Evaluator component --------------------------------------------------------------------

# ---- corn eval (corn-eval + the shipped launch_yaml/eval files) ---------------------------------
cornfusion_gtest(test_corn_eval SOURCES test_corn_eval.cpp DEPS cornfusion_runtime nlohmann_json::nlohmann_json TIMEOUT 300)
# Every component library a shipped launch file names (the demo graph is the whole pipeline).
add_dependencies(test_corn_eval corn corn-eval cornfusion_evaluation_components cornfusion_sim_components
  cornfusion_segmentation_components cornfusion_leaf_postprocess_components cornfusion_demo_components
  cornfusion_sync_component cornfusion_projection_component cornfusion_stalks_component
  cornfusion_ranging_component cornfusion_viz_components cornfusion_fusion_component)
# ---- end corn eval --------------------------------------------------------------------------------
