cmake_minimum_required(VERSION 3.25)
project(cornfusion VERSION 0.1.0 LANGUAGES C CXX)

# ---- options -------------------------------------------------------------------------------------
option(CORNFUSION_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(CORNFUSION_BUILD_TESTS "Build the test suite" ON)
option(CORNFUSION_BUILD_INTEROP "Build the interop tests (Cyclone DDS, Node.js decoders)" ON)
option(CORNFUSION_BUILD_BENCHMARKS "Build the benchmarks under test/bench" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
# Installed layout mirrors the build tree: bin/corn, lib/*.so, lib/components/*.so (the loader's
# search path is <exe>/../lib/components in both).
set(CMAKE_INSTALL_RPATH "$ORIGIN/../lib;$ORIGIN/..")

# ccache with paths relative to the source tree, so that clones in other folders (CI's fresh clone)
# hit the same cache entries.
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(ccache_launcher ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} CCACHE_NOHASHDIR=1
      CCACHE_SLOPPINESS=time_macros ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${ccache_launcher})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${ccache_launcher})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(CornfusionHelpers)

# ---- dependencies (Debian 12 packages, see scripts/deps.txt) -----------------------------------
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
# PCL is found where it is used (components/common and later stages), never in public headers.
find_package(PCL 1.13 REQUIRED COMPONENTS common)

# ---- the project -----------------------------------------------------------------------------------
add_subdirectory(idl)
add_subdirectory(components)
add_subdirectory(runtime)

if(CORNFUSION_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
