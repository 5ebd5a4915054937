# Helpers shared by every target of cornfusion.

# Warnings for our own code: on, and errors. Generated code (fastddsgen, idlc) does not get these.
add_library(cornfusion_warnings INTERFACE)
target_compile_options(cornfusion_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion -Wformat=2 -Werror)

add_library(cornfusion_sanitize INTERFACE)
if(CORNFUSION_SANITIZE)
  target_compile_options(cornfusion_sanitize INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  target_link_options(cornfusion_sanitize INTERFACE -fsanitize=address,undefined)
  link_libraries(cornfusion_sanitize)
endif()

# cornfusion_library(NAME [SHARED] SOURCES ... [DEPS ...] [PRIVATE_DEPS ...])
#   A plain library of ours: include/ is public, warnings as errors. SHARED for libraries that hold
#   process-wide state or are used by several component modules (one copy per process).
function(cornfusion_library name)
  cmake_parse_arguments(ARG "SHARED" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  if(ARG_SHARED)
    add_library(${name} SHARED ${ARG_SOURCES})
    install(TARGETS ${name} LIBRARY DESTINATION lib)
  else()
    add_library(${name} ${ARG_SOURCES})
  endif()
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS} cornfusion_warnings)
endfunction()

# cornfusion_component(NAME [TEST] SOURCES ... [DEPS ...])
#   A component library: a shared module the container loads with dlopen. Its sources hold the
#   CORNFUSION_REGISTER_COMPONENT(...) lines; DEPS are the algorithm libraries it wraps.
#   TEST: a module for the test suite only (built into lib/components, never installed).
function(cornfusion_component name)
  cmake_parse_arguments(ARG "TEST" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} SHARED ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE cornfusion_runtime ${ARG_DEPS} cornfusion_warnings)
  set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/components)
  if(NOT ARG_TEST)
    install(TARGETS ${name} LIBRARY DESTINATION lib/components)
  endif()
  set_property(GLOBAL APPEND PROPERTY CORNFUSION_COMPONENT_TARGETS ${name})
endfunction()

# cornfusion_gtest(NAME SOURCES ... [DEPS ...] [LABELS ...] [TIMEOUT s])
#   A GoogleTest executable registered with CTest test by test.
function(cornfusion_gtest name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main cornfusion_warnings)
  target_compile_definitions(${name} PRIVATE
    CORNFUSION_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CORNFUSION_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}")
endfunction()
