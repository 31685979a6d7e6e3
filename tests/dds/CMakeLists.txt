# DDS tests: real processes over real Fast DDS. Each test uses its own domain and namespace.
include(GoogleTest)

add_executable(test_dds_processes test_processes.cpp)
target_link_libraries(test_dds_processes PRIVATE mri_dds mri_test_support GTest::gtest_main)
add_dependencies(test_dds_processes mri mri_dds_peer mri_probe_service)
target_compile_definitions(test_dds_processes PRIVATE MRI_SOURCE_DIR="${MRI_SOURCE_DIR}")
gtest_discover_tests(test_dds_processes PROPERTIES LABELS dds TIMEOUT 120 DISCOVERY_TIMEOUT 30)

add_executable(test_admittance_service test_admittance_service.cpp)
target_link_libraries(test_admittance_service PRIVATE mri_dds mri_test_support GTest::gtest_main)
target_compile_definitions(test_admittance_service PRIVATE MRI_SOURCE_DIR="${MRI_SOURCE_DIR}")
add_dependencies(test_admittance_service mri_admittance mri_dds_peer)
gtest_discover_tests(test_admittance_service PROPERTIES LABELS dds TIMEOUT 120 DISCOVERY_TIMEOUT 30)

add_executable(test_mapping_service test_mapping_service.cpp)
target_link_libraries(test_mapping_service PRIVATE mri_dds mri_mapping_lib mri_test_support GTest::gtest_main)
add_dependencies(test_mapping_service mri_mapping mri)
gtest_discover_tests(test_mapping_service PROPERTIES LABELS dds TIMEOUT 120 DISCOVERY_TIMEOUT 30)

add_executable(test_planning_service test_planning_service.cpp)
target_link_libraries(test_planning_service PRIVATE mri_dds mri_test_support GTest::gtest_main Eigen3::Eigen)
add_dependencies(test_planning_service mri_planning)
gtest_discover_tests(test_planning_service PROPERTIES LABELS dds TIMEOUT 120 DISCOVERY_TIMEOUT 30)

add_executable(test_map_to_plan test_map_to_plan.cpp)
target_link_libraries(test_map_to_plan PRIVATE mri_dds mri_test_support GTest::gtest_main Eigen3::Eigen)
target_compile_definitions(test_map_to_plan PRIVATE MRI_SOURCE_DIR="${MRI_SOURCE_DIR}")
add_dependencies(test_map_to_plan mri_mapping mri_planning)
gtest_discover_tests(test_map_to_plan PROPERTIES LABELS dds TIMEOUT 120 DISCOVERY_TIMEOUT 30)

find_package(nlohmann_json 3 REQUIRED)
add_executable(test_gateway_service test_gateway_service.cpp)
target_link_libraries(test_gateway_service PRIVATE mri_dds mri_rosbridge_client mri_test_support GTest::gtest_main nlohmann_json::nlohmann_json Threads::Threads)
add_dependencies(test_gateway_service mri_headset_gateway)
gtest_discover_tests(test_gateway_service PROPERTIES LABELS dds TIMEOUT 120 DISCOVERY_TIMEOUT 30)

add_executable(test_gateway_clients test_gateway_clients.cpp)
target_link_libraries(test_gateway_clients PRIVATE mri_dds mri_test_support GTest::gtest_main)
target_compile_definitions(test_gateway_clients PRIVATE MRI_SOURCE_DIR="${MRI_SOURCE_DIR}")
add_dependencies(test_gateway_clients mri_headset_gateway)
gtest_discover_tests(test_gateway_clients PROPERTIES LABELS dds TIMEOUT 180 DISCOVERY_TIMEOUT 30)

add_executable(test_sim_service test_sim_service.cpp)
target_link_libraries(test_sim_service PRIVATE mri_dds mri_test_support GTest::gtest_main)
add_dependencies(test_sim_service mri_sim_drone)
gtest_discover_tests(test_sim_service PROPERTIES LABELS dds TIMEOUT 120 DISCOVERY_TIMEOUT 30)

add_executable(test_drone_loop test_drone_loop.cpp)
target_link_libraries(test_drone_loop PRIVATE mri_dds mri_test_support GTest::gtest_main)
target_compile_definitions(test_drone_loop PRIVATE MRI_SOURCE_DIR="${MRI_SOURCE_DIR}")
add_dependencies(test_drone_loop mri_sim_drone mri_admittance)
gtest_discover_tests(test_drone_loop PROPERTIES LABELS dds TIMEOUT 120 DISCOVERY_TIMEOUT 30)

# Two hosts in network namespaces, a discovery server, no multicast (needs root for ip netns).
add_test(NAME TwoHosts.DiscoveryServerCarriesTheWholeFlowAcrossALinkWithoutMulticast
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_two_hosts.sh ${CMAKE_BINARY_DIR})
set_tests_properties(TwoHosts.DiscoveryServerCarriesTheWholeFlowAcrossALinkWithoutMulticast PROPERTIES LABELS dds TIMEOUT 180)

# Two complete pipelines on one domain, apart by namespace.
add_test(NAME TwoPipelines.OneDomainTwoNamespacesNeverSeeEachOthersSamples
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_two_pipelines.sh ${CMAKE_BINARY_DIR})
set_tests_properties(TwoPipelines.OneDomainTwoNamespacesNeverSeeEachOthersSamples PROPERTIES
  LABELS dds TIMEOUT 180 ENVIRONMENT "MRI_DOMAIN_ID=63")

# DDS Security: intruders get nothing to the admittance; the gateway's identity does.
add_test(NAME Security.IntrudersGetNoForceThroughAndTheGatewayDoes
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_security.sh ${CMAKE_BINARY_DIR})
set_tests_properties(Security.IntrudersGetNoForceThroughAndTheGatewayDoes PROPERTIES
  LABELS dds TIMEOUT 180 ENVIRONMENT "MRI_DOMAIN_ID=65")

add_executable(test_px4_bridge test_px4_bridge.cpp)
target_link_libraries(test_px4_bridge PRIVATE mri_dds mri_test_support GTest::gtest_main)
add_dependencies(test_px4_bridge mri_px4_bridge mri_sim_drone mri)
target_link_libraries(test_px4_bridge PRIVATE Eigen3::Eigen)
gtest_discover_tests(test_px4_bridge PROPERTIES LABELS dds TIMEOUT 120 DISCOVERY_TIMEOUT 30)

add_executable(test_hostile_battery test_hostile_battery.cpp)
target_link_libraries(test_hostile_battery PRIVATE mri_dds mri_test_support GTest::gtest_main)
target_compile_definitions(test_hostile_battery PRIVATE MRI_SOURCE_DIR="${MRI_SOURCE_DIR}")
add_dependencies(test_hostile_battery mri_mapping mri_planning mri_admittance mri_headset_gateway mri_px4_bridge)
gtest_discover_tests(test_hostile_battery PROPERTIES LABELS dds TIMEOUT 180 DISCOVERY_TIMEOUT 30)

find_package(nlohmann_json 3 REQUIRED)
add_executable(test_bag test_bag.cpp)
target_link_libraries(test_bag PRIVATE mri_dds mri_mcap mri_test_support GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(test_bag PRIVATE MRI_SOURCE_DIR="${MRI_SOURCE_DIR}")
add_dependencies(test_bag mri mri_mapping)
gtest_discover_tests(test_bag PROPERTIES LABELS dds TIMEOUT 180 DISCOVERY_TIMEOUT 30)

# ROS 2 nodes find the pipeline with the shipped settings (a host as a network namespace).
add_executable(ros2_peer ros2_peer.cpp)
target_link_libraries(ros2_peer PRIVATE mri_dds)
target_include_directories(ros2_peer PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
add_test(NAME Ros2Discovery.StockLocalhostAndDiscoveryServerNodesSeeThePlannerAndTalkToIt
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_ros2_discovery.sh ${CMAKE_BINARY_DIR})
set_tests_properties(Ros2Discovery.StockLocalhostAndDiscoveryServerNodesSeeThePlannerAndTalkToIt PROPERTIES
  LABELS dds TIMEOUT 180 ENVIRONMENT "MRI_DOMAIN_ID=66")
add_dependencies(ros2_peer mri_planning mri_mapping)

add_executable(test_foxglove_bridge test_foxglove_bridge.cpp)
target_link_libraries(test_foxglove_bridge PRIVATE mri_dds mri_test_support GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(test_foxglove_bridge PRIVATE MRI_SOURCE_DIR="${MRI_SOURCE_DIR}")
add_dependencies(test_foxglove_bridge mri_foxglove)
gtest_discover_tests(test_foxglove_bridge PROPERTIES LABELS dds TIMEOUT 120 DISCOVERY_TIMEOUT 30)

add_executable(test_data_sharing test_data_sharing.cpp)
target_link_libraries(test_data_sharing PRIVATE mri_dds mri_test_support GTest::gtest_main)
add_dependencies(test_data_sharing mri_mapping)
gtest_discover_tests(test_data_sharing PROPERTIES LABELS dds TIMEOUT 120 DISCOVERY_TIMEOUT 30)
