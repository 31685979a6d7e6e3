# mri_px4_lib: PX4's frames, its clock and its offboard rules, and the bridge's config. No DDS.
add_library(mri_px4_lib STATIC px4_frames.cpp bridge_config.cpp)
target_include_directories(mri_px4_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_px4_lib PUBLIC mri_core Eigen3::Eigen)

add_executable(mri_px4_bridge node.cpp)
target_link_libraries(mri_px4_bridge PRIVATE mri_px4_lib mri_service)
