# npm decoders vs our CDR bytes (see README.md here).
#
# Three CTest tests, chained by fixtures (label interop):
#   npm_rosmsg2.write    our PubSubTypes serialise PointCloud2, Image, CameraInfo, Imu, TFMessage
#   npm_rosmsg2.node     @foxglove/rosmsg2-serialization decodes them (every field) and re-encodes them
#   npm_rosmsg2.check    our PubSubTypes decode the npm-encoded bytes (every field)
# The npm packages come from scripts/setup.sh (<build>/npm/node_modules, locked by package-lock.json
# here); without them npm_rosmsg2.node fails and says so. Nothing is skipped.
find_program(NODE node REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_executable(npm_interop_messages npm_interop_messages.cpp)
target_link_libraries(npm_interop_messages PRIVATE cornfusion_msgs nlohmann_json::nlohmann_json cornfusion_warnings)

set(npm_interop_dir ${CMAKE_CURRENT_BINARY_DIR}/rosmsg2)
set(npm_node_modules ${CMAKE_BINARY_DIR}/npm/node_modules)

add_test(NAME npm_rosmsg2.write COMMAND npm_interop_messages write ${npm_interop_dir})
add_test(NAME npm_rosmsg2.node
         COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/rosmsg2_interop.mjs ${npm_node_modules} ${npm_interop_dir})
add_test(NAME npm_rosmsg2.check COMMAND npm_interop_messages check ${npm_interop_dir})

set_tests_properties(npm_rosmsg2.write PROPERTIES FIXTURES_SETUP npm_rosmsg2_ours)
set_tests_properties(npm_rosmsg2.node PROPERTIES FIXTURES_REQUIRED npm_rosmsg2_ours
                                                 FIXTURES_SETUP npm_rosmsg2_theirs)
set_tests_properties(npm_rosmsg2.check PROPERTIES FIXTURES_REQUIRED "npm_rosmsg2_ours;npm_rosmsg2_theirs")
set_tests_properties(npm_rosmsg2.write npm_rosmsg2.node npm_rosmsg2.check PROPERTIES
                     LABELS interop TIMEOUT 60)
