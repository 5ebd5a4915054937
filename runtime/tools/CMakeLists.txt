# corn, the command-line tool: launch, container, component list, topic list/info/echo/hz, graph.

# `corn topic echo` prints any message type: fastddsgen's C++ has no reflection, so the printers
# (to_yaml per type, and the table ROS type name -> subscribe + print) are generated from idl/.
# Debian's python3 by path: no virtual environment or other interpreter changes the build.
find_program(CORNFUSION_PYTHON3 python3 HINTS /usr/bin NO_DEFAULT_PATH REQUIRED)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_command(
  OUTPUT ${gen_dir}/message_yaml_gen.hpp ${gen_dir}/message_yaml_gen.cpp
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
  COMMAND ${CORNFUSION_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/gen_message_yaml.py ${gen_dir}/message_yaml_gen
          ${CORNFUSION_ALL_IDL}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gen_message_yaml.py ${CORNFUSION_ALL_IDL}
  COMMENT "Generating the message printers of corn topic echo"
  VERBATIM)

# The generic message table (message_types.hpp: type info, ROS 2 .msg definition, CDR bytes per ROS
# type name) for the recorder, the player and bridges, generated from idl/ with the same IDL parser.
add_custom_command(
  OUTPUT ${gen_dir}/message_types_gen.cpp
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
  COMMAND ${CORNFUSION_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/gen_message_types.py ${gen_dir}/message_types_gen
          ${CORNFUSION_ALL_IDL}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gen_message_types.py ${CMAKE_CURRENT_SOURCE_DIR}/gen_message_yaml.py
          ${CORNFUSION_ALL_IDL}
  COMMENT "Generating the message type table (definitions, CDR)"
  VERBATIM)
add_library(cornfusion_message_types SHARED ${gen_dir}/message_types_gen.cpp)
target_link_libraries(cornfusion_message_types PUBLIC cornfusion_msgs PRIVATE fastcdr cornfusion_warnings)
install(TARGETS cornfusion_message_types LIBRARY DESTINATION lib)

# Everything but main(), as a library: test_launcher tests the printers, the dot output and the
# statistics directly.
add_library(cornfusion_cli STATIC
  cli.cpp cmd_launch.cpp cmd_component.cpp cmd_topic.cpp cmd_graph.cpp inspect.cpp message_yaml.cpp
  ${gen_dir}/message_yaml_gen.cpp)
target_include_directories(cornfusion_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${gen_dir}
                           PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
target_link_libraries(cornfusion_cli PUBLIC cornfusion_runtime cornfusion_msgs
                      PRIVATE cornfusion_common cornfusion_warnings)

add_executable(corn corn.cpp)
install(TARGETS corn RUNTIME DESTINATION bin)
target_link_libraries(corn PRIVATE cornfusion_cli cornfusion_warnings)
