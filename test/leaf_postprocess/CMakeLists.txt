# Leaf post-processing tests (components/leaf_postprocess).

# ---- leaf post-processing algorithms (cornfusion_leaf_postprocess) ------------------------------
cornfusion_gtest(test_leaf_postprocess_mask SOURCES test_mask_postprocess.cpp DEPS cornfusion_leaf_postprocess opencv_imgproc)
cornfusion_gtest(test_leaf_postprocess_region SOURCES test_region.cpp DEPS cornfusion_leaf_postprocess opencv_imgproc)
cornfusion_gtest(test_leaf_postprocess_region_cells SOURCES test_region_cells.cpp DEPS cornfusion_leaf_postprocess opencv_imgproc)
cornfusion_gtest(test_leaf_postprocess_merge SOURCES test_leaf_merge.cpp DEPS cornfusion_leaf_postprocess opencv_imgproc)
cornfusion_gtest(test_leaf_postprocess_overlap SOURCES test_overlap_check.cpp DEPS cornfusion_leaf_postprocess opencv_imgproc)
# Against an independent implementation: Shapely (GEOS buffer) via /usr/bin/python3 (Debian
# python3-shapely); fails with a clear message when it is missing.
cornfusion_gtest(test_leaf_postprocess_shapely SOURCES test_shapely.cpp DEPS cornfusion_leaf_postprocess opencv_imgproc
  LABELS interop TIMEOUT 300)
cornfusion_gtest(test_leaf_postprocess_stamp_join SOURCES test_stamp_join.cpp DEPS cornfusion_leaf_postprocess)
# ---- end leaf post-processing algorithms ---------------------------------------------------------

# ---- leaf post-processing components (cornfusion_leaf_postprocess_components) ---------------------
# Loads libcornfusion_leaf_postprocess_components.so from the build tree's lib/components by class name.
cornfusion_gtest(test_leaf_postprocess_component SOURCES test_leaf_postprocess_component.cpp
  DEPS cornfusion_runtime cornfusion_common cornfusion_msgs cornfusion_leaf_postprocess opencv_imgproc TIMEOUT 120)
add_dependencies(test_leaf_postprocess_component cornfusion_leaf_postprocess_components)
# ---- end leaf post-processing components ---------------------------------------------------------
