# components/leaf_postprocess: mask post-processing, equidistant expansion polygons and leaf merging,
# overlap check (DESIGN §5 steps 4-6, paper 2.2 and end of 3.1; docs/algorithms/leaf_postprocess.md).

# ---- leaf post-processing algorithms (cornfusion_leaf_postprocess) ------------------------------
# Pure algorithm library on OpenCV + Eigen + the shared InstanceSet (cornfusion_common). Clipper
# (Debian libpolyclipping-dev, pkg-config polyclipping) does the exact polygon booleans and offsets;
# it stays in src/region.cpp.
find_package(PkgConfig REQUIRED)
pkg_check_modules(POLYCLIPPING REQUIRED IMPORTED_TARGET polyclipping)
cornfusion_library(cornfusion_leaf_postprocess
  SOURCES src/error.cpp src/depth.cpp src/region.cpp src/raster.cpp src/mask_postprocess.cpp
    src/region_cells.cpp src/leaf_merge.cpp src/euclidean_cluster.cpp src/overlap_check.cpp
  DEPS cornfusion_common Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc PkgConfig::POLYCLIPPING)
# ---- end leaf post-processing algorithms ---------------------------------------------------------

# ---- leaf post-processing components (cornfusion_leaf_postprocess_components) ---------------------
# cornfusion::leaf_postprocess::{MaskPostprocess, LeafMerge, OverlapCheck} (component.cpp).
cornfusion_component(cornfusion_leaf_postprocess_components SOURCES component.cpp
  DEPS cornfusion_leaf_postprocess cornfusion_common)
# ---- end leaf post-processing components ---------------------------------------------------------

# ---- corn leaf-postprocess (corn-leaf-postprocess) -------------------------------------------------
# `corn leaf-postprocess figures --out DIR`: the figures of docs/algorithms/leaf_postprocess.md.
add_executable(corn-leaf-postprocess tools/corn_leaf_postprocess.cpp)
target_link_libraries(corn-leaf-postprocess PRIVATE cornfusion_leaf_postprocess cornfusion_viz opencv_imgproc
  cornfusion_warnings)
install(TARGETS corn-leaf-postprocess RUNTIME DESTINATION bin)
# ---- end corn leaf-postprocess -----------------------------------------------------------------------
