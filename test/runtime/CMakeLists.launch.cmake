# test_launch: the launch-file loader (fixtures in launch/). Included by test/runtime/CMakeLists.txt.
cornfusion_gtest(test_launch SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_launch.cpp DEPS cornfusion_runtime)
