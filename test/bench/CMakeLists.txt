# Benchmarks (not tests): `make bench` builds them; each prints the machine and compares against
# its baseline in the same run. Figures go into docs/performance.md.
find_package(benchmark REQUIRED)
add_custom_target(benchmarks)

# Does fastddsgen's -typeobject cost anything per message construction? The same benchmark is
# built against types generated without (cornfusion_msgs) and with -typeobject, and
# run_typeobject_bench.sh runs both and prints the ratio.
cornfusion_generate_idl(OUT_DIR ${CMAKE_BINARY_DIR}/gen_typeobject OUT_VAR typeobject_sources
                        EXTRA_FLAGS -typeobject PACKAGES builtin_interfaces std_msgs geometry_msgs sensor_msgs)
add_library(bench_msgs_typeobject STATIC ${typeobject_sources})
target_include_directories(bench_msgs_typeobject SYSTEM PUBLIC ${CMAKE_BINARY_DIR}/gen_typeobject)
target_link_libraries(bench_msgs_typeobject PUBLIC fastrtps fastcdr)
target_compile_options(bench_msgs_typeobject PRIVATE -w)

add_executable(bench_msg_construct EXCLUDE_FROM_ALL bench_msg_construct.cpp)
target_link_libraries(bench_msg_construct PRIVATE cornfusion_msgs benchmark::benchmark cornfusion_warnings)
add_executable(bench_msg_construct_typeobject EXCLUDE_FROM_ALL bench_msg_construct.cpp)
target_link_libraries(bench_msg_construct_typeobject PRIVATE bench_msgs_typeobject benchmark::benchmark cornfusion_warnings)
target_compile_definitions(bench_msg_construct_typeobject PRIVATE CORNFUSION_BENCH_VARIANT="typeobject")
set_target_properties(bench_msgs_typeobject PROPERTIES EXCLUDE_FROM_ALL ON)
add_dependencies(benchmarks bench_msg_construct bench_msg_construct_typeobject)

# Transport: ours in-process, ours inter-process, raw Fast DDS, side by side (docs/performance.md).
add_executable(bench_transport_peer EXCLUDE_FROM_ALL bench_transport_peer.cpp)
target_link_libraries(bench_transport_peer PRIVATE cornfusion_runtime fastrtps cornfusion_warnings)
add_executable(bench_transport EXCLUDE_FROM_ALL bench_transport.cpp)
target_link_libraries(bench_transport PRIVATE cornfusion_runtime fastrtps cornfusion_warnings)
target_compile_definitions(bench_transport PRIVATE BENCH_TRANSPORT_PEER="$<TARGET_FILE:bench_transport_peer>")
add_dependencies(bench_transport bench_transport_peer)
add_dependencies(benchmarks bench_transport)

# ---- simulator ray casting (cornfusion_sim_scene) ------------------------------------------------
# Rays/s for a camera frame and a LiDAR sweep of the default field on one thread, per trace mode.
add_executable(bench_sim_raycast EXCLUDE_FROM_ALL bench_sim_raycast.cpp)
target_link_libraries(bench_sim_raycast PRIVATE cornfusion_sim_scene benchmark::benchmark cornfusion_warnings)
add_dependencies(benchmarks bench_sim_raycast)
# ---- end simulator ray casting -------------------------------------------------------------------

# ---- simulator sensor models (cornfusion_sim_sensors) ----------------------------------------------
# Per-frame cost of the camera / LiDAR / IMU models with an analytic scene; BM_CastOnly* is the
# baseline (the same rays cast, nothing else) in the same run.
add_executable(bench_sim_sensors EXCLUDE_FROM_ALL bench_sim_sensors.cpp)
target_link_libraries(bench_sim_sensors PRIVATE cornfusion_sim_sensors benchmark::benchmark cornfusion_warnings)
target_include_directories(bench_sim_sensors PRIVATE ${PROJECT_SOURCE_DIR}/test/sim)
add_dependencies(benchmarks bench_sim_sensors)
# ---- end simulator sensor models -------------------------------------------------------------------

# ---- simulator whole frames (cornfusion_sim_scene + cornfusion_sim_sensors) ----------------------------
# Per-frame thread CPU time of the camera (Embree rays vs raster + shadow map), the LiDAR sweep and the
# IMU over the default field, and the rig's simulated seconds per wall second on one core.
add_executable(bench_sim_frame EXCLUDE_FROM_ALL bench_sim_frame.cpp)
target_link_libraries(bench_sim_frame PRIVATE cornfusion_sim_scene cornfusion_sim_sensors cornfusion_warnings)
add_dependencies(benchmarks bench_sim_frame)
# ---- end simulator whole frames --------------------------------------------------------------------

# The whole simulated rig (camera + LiDAR + IMU) in sim seconds per CPU second, per sensor.
add_executable(bench_sim_rig EXCLUDE_FROM_ALL bench_sim_rig.cpp)
target_link_libraries(bench_sim_rig PRIVATE cornfusion_sim cornfusion_warnings)
add_dependencies(benchmarks bench_sim_rig)

# ---- segmentation (cornfusion_segmentation) ------------------------------------------------------
# Per frame: the YOLOv8n-seg forward at 320 px (baseline) vs letterbox, decoding (boxes, NMS, masks) and
# contours; the oracle's error model vs the oracle with every error off.
add_executable(bench_segmentation EXCLUDE_FROM_ALL bench_segmentation.cpp)
target_link_libraries(bench_segmentation PRIVATE cornfusion_segmentation opencv_imgcodecs cornfusion_warnings)
target_compile_definitions(bench_segmentation PRIVATE
  CORNFUSION_YOLO_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/yolov8n-seg")
add_dependencies(benchmarks bench_segmentation)
# ---- end segmentation ----------------------------------------------------------------------------

# ---- recording ----
# The recorder's write path (CDR + MCAP chunks, CRC, zstd / lz4 / none) for the default rig's sensor topics
# vs a raw fwrite of the same bytes, MB/s in one run (docs/recording.md).
add_executable(bench_recording EXCLUDE_FROM_ALL bench_recording.cpp)
target_link_libraries(bench_recording PRIVATE cornfusion_recording cornfusion_message_types cornfusion_sim
                      cornfusion_common cornfusion_msgs cornfusion_warnings)
add_dependencies(benchmarks bench_recording)
# ---- end recording ----

# ---- fusion ----
# Voxel-nearest downsampling and NDT registration, ours vs PCL on the small_gicp Velodyne pair
# (same input, same result; time per call and the ratio).
find_package(PCL 1.13 REQUIRED COMPONENTS common filters kdtree registration)
add_executable(bench_fusion EXCLUDE_FROM_ALL bench_fusion.cpp)
target_link_libraries(bench_fusion PRIVATE cornfusion_fusion pcl_common pcl_filters pcl_kdtree cornfusion_warnings)
target_include_directories(bench_fusion PRIVATE ${PROJECT_SOURCE_DIR}/test/fusion)
target_compile_definitions(bench_fusion PRIVATE
  CORNFUSION_SMALL_GICP_DIR="${PROJECT_SOURCE_DIR}/../shared/data/small_gicp")
add_dependencies(benchmarks bench_fusion)
# ---- end fusion ----

# ---- projection ----
# Projection + contour screening per frame on a real simulated frame (the sweep, 640x480 depth, the contours of
# the 10 largest objects) and our Euclidean clustering vs pcl::EuclideanClusterExtraction on the same points
# (same clusters checked, ratio).
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search segmentation)
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d)
add_executable(bench_projection EXCLUDE_FROM_ALL bench_projection.cpp)
target_link_libraries(bench_projection PRIVATE cornfusion_projection cornfusion_sim opencv_calib3d opencv_imgproc
                      ${PCL_LIBRARIES} cornfusion_warnings)
target_include_directories(bench_projection SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
add_dependencies(benchmarks bench_projection)
# ---- end projection ----

# ---- stalks ----
# FILL-DBSCAN per frame (8 stalks x 2k points) against plain 3D DBSCAN, and our DBSCAN against
# scikit-learn's (10k / 100k points) in the same run.
add_executable(bench_stalks EXCLUDE_FROM_ALL bench_stalks.cpp)
target_link_libraries(bench_stalks PRIVATE cornfusion_stalks cornfusion_warnings)
target_include_directories(bench_stalks PRIVATE ${PROJECT_SOURCE_DIR}/test/stalks)
target_compile_definitions(bench_stalks PRIVATE
  BENCH_SKLEARN_SCRIPT="${PROJECT_SOURCE_DIR}/test/stalks/sklearn_dbscan.py")
add_dependencies(benchmarks bench_stalks)
# ---- end stalks ----

# ---- leaf_postprocess ----
# Per-frame cost of MaskPostprocess, LeafMerge (circles vs exact offset, closing vs inflated) and
# OverlapCheck with 20 instances; baseline: the corn_msgs round trip of the same instances.
add_executable(bench_leaf_postprocess EXCLUDE_FROM_ALL bench_leaf_postprocess.cpp)
target_link_libraries(bench_leaf_postprocess PRIVATE cornfusion_leaf_postprocess opencv_imgproc cornfusion_warnings)
add_dependencies(benchmarks bench_leaf_postprocess)
# ---- end leaf_postprocess ----

# ---- pipeline ----
# The whole pipeline per stage on field_row (issue 6): each stage's library call on one thread, in pipeline order,
# fed the previous stage's output, with the parameters of launch_yaml/eval/field_row.yaml (read by the launch
# loader: the component libraries must be built) and launch_yaml/include/fusion.yaml; the neural stage (YOLOv8n-seg)
# apart; the total against the 100 ms per-frame budget (docs/performance.md, "Whole pipeline per stage").
add_executable(bench_pipeline EXCLUDE_FROM_ALL bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE cornfusion_sim cornfusion_segmentation cornfusion_leaf_postprocess
                      cornfusion_projection cornfusion_stalks cornfusion_fusion cornfusion_ranging cornfusion_runtime
                      cornfusion_common cornfusion_warnings)
target_compile_definitions(bench_pipeline PRIVATE CORNFUSION_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CORNFUSION_YOLO_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/yolov8n-seg")
add_dependencies(bench_pipeline cornfusion_sim_components cornfusion_segmentation_components
                 cornfusion_leaf_postprocess_components cornfusion_sync_component cornfusion_projection_component
                 cornfusion_stalks_component cornfusion_evaluation_components)
add_dependencies(benchmarks bench_pipeline)
# ---- end pipeline ----

# ---- graph ----
# End-to-end latency per frame in the real graph (launch_yaml/eval/field_row.yaml in one container, as corn eval
# runs it): wall time from each sensor message to every stage's output of the same stamp, per-stage callback time,
# against the 100 ms budget (docs/performance.md, "End to end in the graph").
add_executable(bench_graph EXCLUDE_FROM_ALL bench_graph.cpp)
target_link_libraries(bench_graph PRIVATE cornfusion_runtime cornfusion_msgs cornfusion_warnings)
target_compile_definitions(bench_graph PRIVATE CORNFUSION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(bench_graph cornfusion_sim_components cornfusion_segmentation_components
                 cornfusion_leaf_postprocess_components cornfusion_sync_component cornfusion_projection_component
                 cornfusion_stalks_component cornfusion_fusion_component cornfusion_ranging_component
                 cornfusion_evaluation_components)
add_dependencies(benchmarks bench_graph)
# ---- end graph ----
