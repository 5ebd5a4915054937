# Stalk clustering tests (components/stalks).

# ---- stalk algorithms (cornfusion_stalks) --------------------------------------------------------
cornfusion_gtest(test_stalks_dbscan SOURCES test_dbscan.cpp DEPS cornfusion_stalks LABELS stalks)
cornfusion_gtest(test_stalks_fill_dbscan SOURCES test_fill_dbscan.cpp DEPS cornfusion_stalks LABELS stalks)
cornfusion_gtest(test_stalks_cloud_file SOURCES test_cloud_file.cpp DEPS cornfusion_stalks LABELS stalks)
cornfusion_gtest(test_stalks_tracking SOURCES test_tracking.cpp DEPS cornfusion_stalks LABELS stalks)
cornfusion_gtest(test_stalks_row_fit SOURCES test_row_fit.cpp DEPS cornfusion_stalks LABELS stalks)
# Against an independent implementation: scikit-learn's DBSCAN via /usr/bin/python3 (Debian
# python3-sklearn, python3-numpy); fails with a clear message when they are missing. Label interop only:
# cornfusion_gtest cannot give a test two labels (gtest_discover_tests splits the list).
cornfusion_gtest(test_stalks_dbscan_sklearn SOURCES test_dbscan_sklearn.cpp DEPS cornfusion_stalks
  LABELS interop TIMEOUT 300)
# ---- end stalk algorithms ------------------------------------------------------------------------

# ---- corn stalks (corn-stalks) -------------------------------------------------------------------
# Runs the built tool: the maize plant scan (../shared/data/maize_plant_polycam, skipped when absent),
# a synthetic multi-plant field file, and the bad-input exits.
cornfusion_gtest(test_stalks_tool SOURCES test_corn_stalks.cpp DEPS cornfusion_stalks LABELS stalks)
add_dependencies(test_stalks_tool corn-stalks)
target_compile_definitions(test_stalks_tool PRIVATE CORN_STALKS_EXE="$<TARGET_FILE:corn-stalks>"
  MAIZE_PLANT_DIR="${PROJECT_SOURCE_DIR}/../shared/data/maize_plant_polycam")
# ---- end corn stalks -----------------------------------------------------------------------------

# ---- stalks component ----
# Loads libcornfusion_stalks_component.so from lib/components by class name.
cornfusion_gtest(test_stalks_component SOURCES test_stalks_component.cpp
  DEPS cornfusion_runtime cornfusion_common cornfusion_msgs LABELS stalks TIMEOUT 60)
add_dependencies(test_stalks_component cornfusion_stalks_component)
# StalkTracking (same library): constructed StalkArray + MotionEstimate frames of a known drive.
cornfusion_gtest(test_stalk_tracking_component SOURCES test_stalk_tracking_component.cpp
  DEPS cornfusion_runtime cornfusion_common cornfusion_msgs Eigen3::Eigen LABELS stalks TIMEOUT 60)
add_dependencies(test_stalk_tracking_component cornfusion_stalks_component)
# ---- end stalks component ----
