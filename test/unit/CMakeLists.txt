cornfusion_gtest(test_messages SOURCES test_messages.cpp DEPS cornfusion_msgs cornfusion_common)
cornfusion_gtest(test_common SOURCES test_point_cloud2.cpp test_image.cpp test_camera_info.cpp test_instances.cpp
                 DEPS cornfusion_common)
target_include_directories(test_messages PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
cornfusion_gtest(test_row_scan SOURCES test_row_scan.cpp DEPS cornfusion_demo)
