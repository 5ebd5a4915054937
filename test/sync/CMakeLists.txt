# Synchronisation tests (components/sync).

# ---- synchronisation logic (cornfusion_sync) -----------------------------------------------------
cornfusion_gtest(test_sync SOURCES test_sync.cpp DEPS cornfusion_sync)
# ---- end synchronisation logic -------------------------------------------------------------------

# ---- sync component (cornfusion_sync_component) --------------------------------------------------
# Loads libcornfusion_sync_component.so from the build tree's lib/components by class name.
cornfusion_gtest(test_sync_component SOURCES test_sync_component.cpp
  DEPS cornfusion_runtime cornfusion_common cornfusion_msgs TIMEOUT 60)
add_dependencies(test_sync_component cornfusion_sync_component)
# ---- end sync component --------------------------------------------------------------------------
