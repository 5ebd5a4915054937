# Ranging tests (components/ranging).

# ---- ranging algorithms (cornfusion_ranging) -----------------------------------------------------
cornfusion_gtest(test_ranging SOURCES test_ranging.cpp DEPS cornfusion_ranging)
# Against an independent implementation: Shapely (GEOS Delaunay + union) via /usr/bin/python3
# (Debian python3-shapely, python3-numpy); fails with a clear message when they are missing.
cornfusion_gtest(test_ranging_shapely SOURCES test_ranging_shapely.cpp DEPS cornfusion_ranging
  LABELS interop TIMEOUT 300)
# ---- end ranging algorithms ----------------------------------------------------------------------
