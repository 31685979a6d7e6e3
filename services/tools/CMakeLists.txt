# The `mri` command line tool.
add_library(mri_tools STATIC
  bag_cmd.cpp
  campaign_cmd.cpp
  compose.cpp
  config_check.cpp
  launch_file.cpp
  launcher.cpp
  map_cmd.cpp
  msgs_cmd.cpp
  proc_sample.cpp
  px4_cmd.cpp
  shm_cleanup.cpp
  sim_cmd.cpp
  sim_plan.cpp
  topic_graph.cpp
  topic_cmd.cpp
  type_registry.cpp
)
target_include_directories(mri_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_tools PUBLIC mri_dds mri_bag mri_mapping_lib mri_planning_lib mri_report_lib mri_recording_lib mri_px4_lib mri_closed_loop_lib)
# mri sim finds config/ and the web page in the source tree unless MRI_CONFIG_DIR / MRI_WEB_DIR say otherwise.
target_compile_definitions(mri_tools PRIVATE MRI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(mri mri.cpp)
target_link_libraries(mri PRIVATE mri_tools)
