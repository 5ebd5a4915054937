# components/ranging: ranging of leaves and stalks (DESIGN §5 step 13, docs/algorithms/ranging.md).

# ---- ranging algorithms (cornfusion_ranging) -----------------------------------------------------
# Pure algorithm library: exact predicates, Delaunay triangulation, 2D alpha shape, projection plane
# and per-object ranging (mean forward distance, hull extremes and their depths). Eigen only.
cornfusion_library(cornfusion_ranging
  SOURCES src/predicates.cpp src/delaunay.cpp src/alpha_shape.cpp src/projection_plane.cpp
    src/object_range.cpp
  DEPS Eigen3::Eigen)
# The error-free transformations of the exact predicates must not be fused into FMAs.
set_source_files_properties(src/predicates.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# ---- end ranging algorithms ----------------------------------------------------------------------

# ---- ranging component ---------------------------------------------------------------------------
# cornfusion::ranging::ObjectRanging: /fusion/object_points + /tf_static -> /corn/features. The static
# transform tree of the rig comes from cornfusion_projection (transform_tree.hpp).
cornfusion_component(cornfusion_ranging_component SOURCES component.cpp
  DEPS cornfusion_ranging cornfusion_projection cornfusion_common)
# ---- end ranging component -----------------------------------------------------------------------
