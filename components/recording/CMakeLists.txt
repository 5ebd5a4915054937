# components/recording: MCAP files in the ROS 2 profile — record, play, info (docs/recording.md).

# ---- MCAP library (cornfusion_recording) ----------------------------------------------------------
# Pure library: MCAP writer (chunks, zstd / lz4, message indexes, summary, CRCs), reader of any valid
# file (recovers truncated ones), info; the ROS 2 profile's QoS metadata. No DDS, no runtime headers.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
cornfusion_library(cornfusion_recording SHARED
  SOURCES src/crc32.cpp src/codec.cpp src/mcap_writer.cpp src/mcap_reader.cpp src/mcap_info.cpp src/ros2_bag.cpp
  PRIVATE_DEPS PkgConfig::ZSTD PkgConfig::LZ4)
# ---- end MCAP library -----------------------------------------------------------------------------

# ---- recorder and player components (cornfusion_recording_components) ----------------------------
# cornfusion::recording::Recorder (topics of any of our types -> MCAP) and ::Player (MCAP -> topics and
# /clock), over the generated message table (runtime/tools/gen_message_types.py).
cornfusion_component(cornfusion_recording_components SOURCES component.cpp
  DEPS cornfusion_recording cornfusion_message_types cornfusion_common)
# ---- end recorder and player components -----------------------------------------------------------

# ---- corn record / play / bag (corn-record, corn-play, corn-bag) -----------------------------------
# `corn` runs corn-<cmd> from its own directory.
add_executable(corn-record tools/corn_record.cpp)
target_link_libraries(corn-record PRIVATE cornfusion_cli cornfusion_warnings)
add_executable(corn-play tools/corn_play.cpp)
target_link_libraries(corn-play PRIVATE cornfusion_cli cornfusion_warnings)
add_executable(corn-bag tools/corn_bag.cpp)
target_link_libraries(corn-bag PRIVATE cornfusion_recording cornfusion_cli cornfusion_warnings)
# The tools load the components at run time: build them together.
add_dependencies(corn-record cornfusion_recording_components)
add_dependencies(corn-play cornfusion_recording_components)
install(TARGETS corn-record corn-play corn-bag RUNTIME DESTINATION bin)
# ---- end corn record / play / bag ------------------------------------------------------------------
