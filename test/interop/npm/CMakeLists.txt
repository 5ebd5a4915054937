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

# ---- MCAP recordings vs @mcap/core (recording_interop.cpp, recording_interop.mjs) ---------------------
# Three CTest tests, chained by fixtures (label interop):
#   npm_mcap.write   our Recorder component records a graph into ours_{zstd,lz4,none}.mcap (+ ours.json)
#   npm_mcap.node    @mcap/core reads every record (CRCs validated) and message; rosmsg2-serialization
#                    decodes each from the stored schema; then @mcap/core's writer makes js_*.mcap
#   npm_mcap.check   our reader reads the js_*.mcap files (chunked zstd, unchunked, no summary)
add_executable(recording_interop recording_interop.cpp)
target_link_libraries(recording_interop PRIVATE cornfusion_recording cornfusion_message_types cornfusion_runtime
                      cornfusion_msgs nlohmann_json::nlohmann_json cornfusion_warnings)
target_compile_definitions(recording_interop PRIVATE CORNFUSION_COMPONENT_DIR="${CMAKE_BINARY_DIR}/lib/components")
add_dependencies(recording_interop cornfusion_recording_components)

set(npm_mcap_dir ${CMAKE_CURRENT_BINARY_DIR}/mcap)
add_test(NAME npm_mcap.write COMMAND recording_interop write ${npm_mcap_dir})
add_test(NAME npm_mcap.node
         COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/recording_interop.mjs ${npm_node_modules} ${npm_mcap_dir})
add_test(NAME npm_mcap.check COMMAND recording_interop check ${npm_mcap_dir})
set_tests_properties(npm_mcap.write PROPERTIES FIXTURES_SETUP npm_mcap_ours)
set_tests_properties(npm_mcap.node PROPERTIES FIXTURES_REQUIRED npm_mcap_ours FIXTURES_SETUP npm_mcap_theirs)
set_tests_properties(npm_mcap.check PROPERTIES FIXTURES_REQUIRED "npm_mcap_ours;npm_mcap_theirs")
set_tests_properties(npm_mcap.write npm_mcap.node npm_mcap.check PROPERTIES LABELS interop TIMEOUT 120)
# ---- end MCAP recordings vs @mcap/core --------------------------------------------------------------

# ---- Foxglove bridge vs @foxglove/ws-protocol (foxglove_interop.cpp, foxglove_client.mjs) -------------
# npm_foxglove.client: a graph with the Bridge; the Node client connects, checks the advertisement, subscribes
# and decodes messages from the advertised schema; the host compares the values (label interop).
add_executable(foxglove_interop foxglove_interop.cpp)
target_link_libraries(foxglove_interop PRIVATE cornfusion_runtime cornfusion_msgs nlohmann_json::nlohmann_json
                      Threads::Threads cornfusion_warnings)
target_compile_definitions(foxglove_interop PRIVATE CORNFUSION_COMPONENT_DIR="${CMAKE_BINARY_DIR}/lib/components")
add_dependencies(foxglove_interop cornfusion_foxglove_components)
add_test(NAME npm_foxglove.client
         COMMAND foxglove_interop ${NODE} ${npm_node_modules} ${CMAKE_CURRENT_SOURCE_DIR}/foxglove_client.mjs)
set_tests_properties(npm_foxglove.client PROPERTIES LABELS interop TIMEOUT 60)
# ---- end Foxglove bridge vs @foxglove/ws-protocol ---------------------------------------------------
