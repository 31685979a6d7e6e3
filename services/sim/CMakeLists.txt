# mri_sim_lib: the simulated world, its sensors, the quadrotor, the PX4 stand-in's state machine and the
# scripted person. No DDS.
add_library(mri_sim_lib STATIC
  world.cpp
  quadrotor.cpp
  scenario.cpp
  person_script.cpp
  headset_sensor.cpp
  px4_stand_in.cpp
)
target_include_directories(mri_sim_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_sim_lib PUBLIC mri_core Eigen3::Eigen mri_admittance_lib mri_px4_lib)

# mri_closed_loop_lib: the whole control loop in one process (person, marker filter, admittance with its
# safety filter, quadrotor, mapping), on simulated time. No DDS.
add_library(mri_closed_loop_lib STATIC closed_loop.cpp)
target_link_libraries(mri_closed_loop_lib PUBLIC mri_sim_lib mri_admittance_lib mri_mapping_lib mri_gateway_lib)

# mri_report_lib: recordings and the simulation report (metrics, pass criteria, HTML with SVG). No DDS.
find_package(nlohmann_json 3 REQUIRED)
add_library(mri_report_lib STATIC
  process_stats.cpp
  report_spec.cpp
  report_metrics.cpp
  report_checks.cpp
  report_render.cpp
  svg_plot.cpp
)
target_link_libraries(mri_report_lib PUBLIC mri_sim_lib nlohmann_json::nlohmann_json)

add_executable(mri_sim_drone node.cpp)
target_link_libraries(mri_sim_drone PRIVATE mri_sim_lib mri_px4_lib mri_service)

# mri_rosbridge_client: a rosbridge v2 client's WebSocket connection (the scripted person's, the
# tests'). Sockets, no DDS.
add_library(mri_rosbridge_client STATIC rosbridge_client.cpp)
target_include_directories(mri_rosbridge_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_rosbridge_client PUBLIC Threads::Threads)

add_executable(mri_sim_person person.cpp)
target_link_libraries(mri_sim_person PRIVATE mri_sim_lib mri_gateway_lib mri_rosbridge_client mri_service Threads::Threads)

# mri_recording_lib: a run's Recording read from the recorder's MCAP file (the messages' CDR decoded).
add_library(mri_recording_lib STATIC recording_mcap.cpp)
target_link_libraries(mri_recording_lib PUBLIC mri_report_lib mri_mcap mri_msgs)

add_executable(mri_sim_recorder recorder.cpp)
target_link_libraries(mri_sim_recorder PRIVATE mri_bag mri_service)
