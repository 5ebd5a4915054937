# test_launcher: `corn launch` supervision, `corn component list`, `corn graph`, `corn topic`, and
# the CLI's printers. Included by test/runtime/CMakeLists.txt. The toy components are a real
# component library (lib/components), so the corn binary finds them like any stage.
cornfusion_component(cornfusion_launcher_toys TEST SOURCES ${CMAKE_CURRENT_LIST_DIR}/launcher_toys.cpp
                     DEPS cornfusion_common)
cornfusion_gtest(test_launcher SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_launcher.cpp
                 DEPS cornfusion_runtime cornfusion_cli TIMEOUT 180)
target_compile_definitions(test_launcher PRIVATE CORN_BIN="$<TARGET_FILE:corn>"
                           LAUNCHER_FIXTURES="${CMAKE_CURRENT_LIST_DIR}/launch")
target_include_directories(test_launcher PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
add_dependencies(test_launcher corn cornfusion_launcher_toys)
