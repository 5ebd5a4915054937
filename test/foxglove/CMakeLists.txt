# Foxglove bridge tests (components/foxglove).

# ---- protocol, server and bridge component -------------------------------------------------------------
# Loads libcornfusion_foxglove_components.so from lib/components; websocketpp clients on standalone asio.
find_package(nlohmann_json 3 REQUIRED)
cornfusion_gtest(test_foxglove SOURCES test_foxglove.cpp
  DEPS cornfusion_foxglove cornfusion_message_types cornfusion_runtime cornfusion_msgs nlohmann_json::nlohmann_json
       Threads::Threads TIMEOUT 120)
target_compile_definitions(test_foxglove PRIVATE ASIO_STANDALONE _WEBSOCKETPP_CPP11_STL_)
add_dependencies(test_foxglove cornfusion_foxglove_components)
# asio inlined at -O2 trips GCC 12's -Wnull-dereference inside /usr/include/asio (see components/foxglove).
set_source_files_properties(test_foxglove.cpp PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
# ---- end protocol, server and bridge component ---------------------------------------------------------
