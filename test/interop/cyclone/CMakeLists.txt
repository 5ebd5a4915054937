# Cyclone DDS reader vs our Fast DDS writer (see README.md here).
#
# Three targets, kept apart because both vendors' generated headers are named alike
# ("sensor_msgs/msg/PointCloud2.h" exists in gen/ for fastddsgen and in gen-cyclone/ for idlc):
#   cornfusion_cyclone_types   idlc's C output, compiled with -w (generated code, not ours)
#   cornfusion_cyclone_reader  our C++ around Cyclone's C API; sees only gen-cyclone/ headers and
#                              hands out plain C++ copies of the samples (cyclone_reader.hpp)
#   test_interop_cyclone       the gtest: Fast DDS writer (gen/ headers) + the Cyclone reader above
find_package(CycloneDDS REQUIRED)
find_program(CYCLONE_IDLC idlc HINTS /usr/bin REQUIRED)

set(cyclone_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen-cyclone)

# The types the test reads and every IDL they include. Generated at build time into the build tree,
# one folder per package so that idlc's '#include "std_msgs/msg/Header.h"' resolves.
# -t: no XTypes type information in the descriptors (as rmw_cyclonedds: matching is by type name).
set(cyclone_idl_types
    builtin_interfaces/msg/Time
    std_msgs/msg/Header
    geometry_msgs/msg/Quaternion
    geometry_msgs/msg/Vector3
    sensor_msgs/msg/PointField
    sensor_msgs/msg/PointCloud2
    sensor_msgs/msg/Image
    sensor_msgs/msg/Imu)
set(cyclone_gen_sources)
foreach(t ${cyclone_idl_types})
  get_filename_component(pkg_dir ${t} DIRECTORY)
  set(idl ${CORNFUSION_IDL_DIR}/${t}.idl)
  add_custom_command(
    OUTPUT ${cyclone_gen_dir}/${t}.c ${cyclone_gen_dir}/${t}.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${cyclone_gen_dir}/${pkg_dir}
    COMMAND ${CYCLONE_IDLC} -t -f case-sensitive -Wno-implicit-extensibility -I ${CORNFUSION_IDL_DIR}
            -o ${cyclone_gen_dir}/${pkg_dir} ${idl}
    DEPENDS ${idl} ${CORNFUSION_ALL_IDL}
    COMMENT "idlc ${t}"
    VERBATIM)
  list(APPEND cyclone_gen_sources ${cyclone_gen_dir}/${t}.c)
endforeach()

add_library(cornfusion_cyclone_types STATIC ${cyclone_gen_sources})
target_include_directories(cornfusion_cyclone_types SYSTEM PUBLIC ${cyclone_gen_dir})
target_link_libraries(cornfusion_cyclone_types PUBLIC CycloneDDS::ddsc)
target_compile_options(cornfusion_cyclone_types PRIVATE -w)   # generated code: not ours to warn about

add_library(cornfusion_cyclone_reader STATIC cyclone_reader.cpp)
target_include_directories(cornfusion_cyclone_reader PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cornfusion_cyclone_reader PRIVATE cornfusion_cyclone_types cornfusion_warnings)

cornfusion_gtest(test_interop_cyclone SOURCES test_interop_cyclone.cpp
                 DEPS cornfusion_cyclone_reader cornfusion_msgs cornfusion_common fastrtps
                 LABELS interop TIMEOUT 60)
