# Helpers shared by the tests: child processes, per-test domains, and a DDS peer program.
add_library(mri_test_support STATIC process.cpp)
target_include_directories(mri_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_test_support PUBLIC GTest::gtest mri_dds)

add_executable(mri_dds_peer dds_peer.cpp)
target_link_libraries(mri_dds_peer PRIVATE mri_dds)

add_executable(mri_probe_service probe_service.cpp)
target_link_libraries(mri_probe_service PRIVATE mri_service)
