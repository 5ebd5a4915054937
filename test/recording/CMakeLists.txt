# Recording tests (components/recording).

# ---- MCAP library (cornfusion_recording) ----------------------------------------------------------
cornfusion_gtest(test_mcap SOURCES test_mcap.cpp DEPS cornfusion_recording)
# ---- end MCAP library -----------------------------------------------------------------------------

# ---- generated message table (cornfusion_message_types, runtime/tools/gen_message_types.py) --------
cornfusion_gtest(test_message_types SOURCES test_message_types.cpp DEPS cornfusion_message_types cornfusion_msgs)
# ---- end generated message table ------------------------------------------------------------------

# ---- recorder and player components (cornfusion_recording_components) ----------------------------
# Loads libcornfusion_recording_components.so from the build tree's lib/components by class name.
cornfusion_gtest(test_record_play SOURCES test_record_play.cpp
  DEPS cornfusion_recording cornfusion_message_types cornfusion_runtime cornfusion_msgs TIMEOUT 180)
add_executable(recording_kill_helper recording_kill_helper.cpp)
target_link_libraries(recording_kill_helper PRIVATE cornfusion_runtime cornfusion_msgs cornfusion_warnings)
target_compile_definitions(recording_kill_helper PRIVATE CORNFUSION_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_compile_definitions(test_record_play PRIVATE KILL_HELPER="$<TARGET_FILE:recording_kill_helper>")
add_dependencies(test_record_play cornfusion_recording_components recording_kill_helper)
# ---- end recorder and player components -----------------------------------------------------------
