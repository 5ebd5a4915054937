# components/foxglove: the graph live in Foxglove over the Foxglove WebSocket protocol (docs/recording.md).

# ---- protocol and server (cornfusion_foxglove) ------------------------------------------------------
# Plain library: the protocol's messages and frames (protocol.hpp, nlohmann-json) and a WebSocket server
# with bounded per-client queues (server.hpp) on websocketpp + standalone asio (header-only, kept out of
# the public headers). No DDS, no runtime.
find_package(nlohmann_json 3 REQUIRED)
cornfusion_library(cornfusion_foxglove
  SOURCES src/protocol.cpp src/server.cpp
  PRIVATE_DEPS nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(cornfusion_foxglove PRIVATE ASIO_STANDALONE _WEBSOCKETPP_CPP11_STL_)
# asio's scheduler, inlined into server.cpp at -O2, trips GCC 12's -Wnull-dereference inside
# /usr/include/asio (a false positive in the library, not in our code): off for this one file.
set_source_files_properties(src/server.cpp PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
# ---- end protocol and server --------------------------------------------------------------------------

# ---- bridge component (cornfusion_foxglove_components) ------------------------------------------------
# cornfusion::foxglove::Bridge: topics of any of our types -> Foxglove clients (generated message table).
cornfusion_component(cornfusion_foxglove_components SOURCES component.cpp
  DEPS cornfusion_foxglove cornfusion_message_types)
# ---- end bridge component -----------------------------------------------------------------------------
