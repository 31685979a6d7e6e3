# mri_core: logging, config, counters, clocks. No DDS: algorithm libraries may use it.
add_library(mri_core STATIC
  log/log.cpp
  config/config.cpp
  config/pipeline_check.cpp
)
target_include_directories(mri_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_core PUBLIC yaml-cpp Threads::Threads)

# mri_dds: typed RAII participant, writers and readers built from the named QoS profiles.
add_library(mri_dds STATIC
  dds/dds_config.cpp
  dds/participant.cpp
  dds/endpoint.cpp
  dds/ros_graph.cpp
  dds/raw.cpp
)
target_include_directories(mri_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_dds PUBLIC mri_core mri_msgs fastrtps fastcdr)
target_compile_definitions(mri_dds PRIVATE MRI_SOURCE_QOS_FILE="${MRI_SOURCE_DIR}/config/qos/mri_qos.xml")

# mri_service: the runner every service process starts through.
add_library(mri_service STATIC
  service/runner.cpp
)
target_link_libraries(mri_service PUBLIC mri_dds PkgConfig::SYSTEMD)

# mri_mcap: MCAP files, written and read (common/mcap). No DDS; zlib's CRC-32, zstd and lz4 frames.
find_package(ZLIB REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
add_library(mri_mcap STATIC mcap/mcap.cpp)
target_include_directories(mri_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_mcap PRIVATE ZLIB::ZLIB PkgConfig::ZSTD PkgConfig::LZ4)

# mri_bag: pipeline topics recorded into MCAP (ros2 profile) and played back onto DDS.
add_library(mri_bag STATIC bag/bag.cpp)
target_link_libraries(mri_bag PUBLIC mri_dds mri_mcap)
