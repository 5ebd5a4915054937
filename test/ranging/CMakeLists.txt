# Ranging tests (components/ranging).

# ---- ranging algorithms (cornfusion_ranging) -----------------------------------------------------
cornfusion_gtest(test_ranging SOURCES test_ranging.cpp DEPS cornfusion_ranging)
# Against an independent implementation: Shapely (GEOS Delaunay + union) via /usr/bin/python3
# (Debian python3-shapely, python3-numpy); fails with a clear message when they are missing.
cornfusion_gtest(test_ranging_shapely SOURCES test_ranging_shapely.cpp DEPS cornfusion_ranging
  LABELS interop TIMEOUT 300)
# ---- end ranging algorithms ----------------------------------------------------------------------

# ---- ranging component (cornfusion_ranging_component) --------------------------------------------
# Loads libcornfusion_ranging_component.so from lib/components by class name; the expected values come from
# cornfusion_ranging on the same points.
cornfusion_gtest(test_ranging_component SOURCES test_ranging_component.cpp
  DEPS cornfusion_ranging cornfusion_runtime cornfusion_common cornfusion_msgs TIMEOUT 60)
add_dependencies(test_ranging_component cornfusion_ranging_component)
# ---- end ranging component -----------------------------------------------------------------------
