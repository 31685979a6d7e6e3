# Unit tests: one gtest binary per library.
include(GoogleTest)

function(mri_unit_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE mri_test_support GTest::gtest_main)
  gtest_discover_tests(${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
endfunction()

mri_unit_test(test_config test_config.cpp)
target_link_libraries(test_config PRIVATE mri_dds Eigen3::Eigen)

mri_unit_test(test_dds_layer test_dds_layer.cpp)
target_link_libraries(test_dds_layer PRIVATE mri_dds)

mri_unit_test(test_admittance test_admittance.cpp)
target_link_libraries(test_admittance PRIVATE mri_admittance_lib)

mri_unit_test(test_safety_closed_loop test_safety_closed_loop.cpp)
target_link_libraries(test_safety_closed_loop PRIVATE mri_closed_loop_lib)
target_compile_definitions(test_safety_closed_loop PRIVATE MRI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

mri_unit_test(test_mapping test_mapping.cpp)
target_compile_definitions(test_mapping PRIVATE MRI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(test_mapping PRIVATE mri_mapping_lib)

# The services' wire units (messages <-> library structs), and that what one sends another reads.
mri_unit_test(test_wire test_admittance_wire.cpp test_mapping_wire.cpp test_sim_wire.cpp)
target_link_libraries(test_wire PRIVATE mri_admittance_lib mri_mapping_lib mri_sim_lib mri_msgs)

mri_unit_test(test_planning test_planning.cpp test_planning_wire.cpp)
target_link_libraries(test_planning PRIVATE mri_planning_lib mri_msgs)

mri_unit_test(test_gateway test_gateway.cpp test_gateway_wire.cpp)
target_link_libraries(test_gateway PRIVATE mri_gateway_lib mri_dds)

mri_unit_test(test_sim test_sim.cpp)
target_link_libraries(test_sim PRIVATE mri_sim_lib)

mri_unit_test(test_report test_report.cpp test_recording_mcap.cpp)
target_link_libraries(test_report PRIVATE mri_report_lib mri_recording_lib)

mri_unit_test(test_px4 test_px4.cpp)
target_link_libraries(test_px4 PRIVATE mri_px4_lib)

mri_unit_test(test_tools test_tools.cpp)
target_link_libraries(test_tools PRIVATE mri_tools)
target_compile_definitions(test_tools PRIVATE MRI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mri_unit_test(test_ws_server test_ws_server.cpp)
target_link_libraries(test_ws_server PRIVATE mri_gateway_lib mri_rosbridge_client Threads::Threads)

# The ROS 2 view of the IDL (type hashes, schemas).
mri_unit_test(test_ros_types test_ros_types.cpp)
target_link_libraries(test_ros_types PRIVATE mri_msgs)
# The .msg schemas agree with the IDL, as Foxglove's own .msg parser (npm @foxglove/rosmsg) reads them.
add_test(NAME RosTypes.TheSchemasReadByFoxglovesParserHaveTheIdlsTypeHashes
         COMMAND node ${PROJECT_SOURCE_DIR}/tests/dds/node/msg_schemas.mjs $<TARGET_FILE:mri>)
set_tests_properties(RosTypes.TheSchemasReadByFoxglovesParserHaveTheIdlsTypeHashes PROPERTIES LABELS unit)

mri_unit_test(test_mcap test_mcap.cpp)
target_link_libraries(test_mcap PRIVATE mri_mcap)

mri_unit_test(test_foxglove test_foxglove.cpp)
target_link_libraries(test_foxglove PRIVATE mri_foxglove_lib)
