# The in-house executor: component API, transports, executor, loader, container, launch, CLI.
cornfusion_library(cornfusion_runtime SHARED
  SOURCES
    src/qos.cpp src/clock.cpp src/logger.cpp src/parameters.cpp src/registry.cpp src/loader.cpp
    src/executor.cpp src/dds.cpp src/graph.cpp src/component.cpp src/container.cpp
    src/launch.cpp src/launch_names.cpp src/launch_params.cpp src/launch_substitution.cpp src/launch_yaml.cpp
    src/launcher.cpp src/shm_cleanup.cpp
  DEPS cornfusion_msgs
  PRIVATE_DEPS cornfusion_common yaml-cpp ${CMAKE_DL_LIBS} Threads::Threads)

add_subdirectory(tools)
