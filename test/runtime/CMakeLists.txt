# Runtime tests: executor, components, transports (in-process, inter-process, two netns hosts).
add_executable(runtime_peer runtime_peer.cpp)
target_link_libraries(runtime_peer PRIVATE cornfusion_runtime cornfusion_warnings)

cornfusion_gtest(test_runtime SOURCES test_executor.cpp DEPS cornfusion_runtime)
cornfusion_gtest(test_transport SOURCES test_transport.cpp DEPS cornfusion_runtime TIMEOUT 180)
target_compile_definitions(test_transport PRIVATE CORNFUSION_RUNTIME_PEER="$<TARGET_FILE:runtime_peer>")
add_dependencies(test_transport runtime_peer)

include(${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.launch.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.launcher.cmake OPTIONAL)
