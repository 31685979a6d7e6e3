# libFuzzer targets, built with clang apart from the main (g++) build by tests/fuzz/run:
#   fuzz_rosbridge  the gateway's parsing of what a headset sends (rosbridge ops and their msgs)
#   fuzz_config     the YAML config loader and every service's config struct
#   fuzz_cloud      decoding a PointCloud2 layout and its bytes
#   fuzz_map_file   a saved map file: its header and checksum, the octree and TSDF behind them
# Each links only the library sources it exercises, with AddressSanitizer and UndefinedBehavior-
# Sanitizer; any report aborts the run.
cmake_minimum_required(VERSION 3.22)
project(mri_fuzz CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
get_filename_component(root ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(octomap REQUIRED)

set(sanitize -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_compile_options(-g -O1 ${sanitize})
add_link_options(${sanitize})
include_directories(${root}/common ${root}/services/headset_gateway ${root}/services/mapping ${root}/services/planning
                    ${root}/services/admittance ${root}/services/px4_bridge ${root}/services/sim)
include_directories(SYSTEM ${OCTOMAP_INCLUDE_DIRS})

add_library(fuzz_core STATIC ${root}/common/config/config.cpp ${root}/common/log/log.cpp)
target_link_libraries(fuzz_core PUBLIC yaml-cpp Eigen3::Eigen)

add_executable(fuzz_rosbridge fuzz_rosbridge.cpp ${root}/services/headset_gateway/rosbridge.cpp
               ${root}/services/headset_gateway/headset_messages.cpp)
target_link_libraries(fuzz_rosbridge PRIVATE fuzz_core nlohmann_json::nlohmann_json)

add_executable(fuzz_config fuzz_config.cpp
               ${root}/services/admittance/admittance_config.cpp
               ${root}/services/admittance/damping.cpp
               ${root}/services/mapping/mapping_config.cpp
               ${root}/services/planning/planning_config.cpp
               ${root}/services/headset_gateway/gateway_config.cpp
               ${root}/services/px4_bridge/bridge_config.cpp
               ${root}/services/sim/scenario.cpp
               ${root}/services/sim/world.cpp
               ${root}/services/sim/person_script.cpp)
target_link_libraries(fuzz_config PRIVATE fuzz_core)

add_executable(fuzz_cloud fuzz_cloud.cpp ${root}/services/mapping/cloud.cpp)
target_link_libraries(fuzz_cloud PRIVATE fuzz_core)

add_executable(fuzz_map_file fuzz_map_file.cpp ${root}/services/mapping/map_store.cpp
               ${root}/services/mapping/fused_map.cpp ${root}/services/mapping/tsdf.cpp)
target_link_libraries(fuzz_map_file PRIVATE fuzz_core ${OCTOMAP_LIBRARIES})
