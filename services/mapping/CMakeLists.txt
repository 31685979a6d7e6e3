# mri_mapping_lib: cloud decoding, preprocessing (the one PCL unit), the fused octree with provenance,
# the TSDF mesh, persistence, PLY. No DDS.
find_package(octomap REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common filters)

add_library(mri_mapping_lib STATIC
  cloud.cpp
  fused_map.cpp
  tsdf.cpp
  map_store.cpp
  ply.cpp
  mapping_config.cpp
  preprocess.cpp
)
target_include_directories(mri_mapping_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(mri_mapping_lib SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
target_include_directories(mri_mapping_lib SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(mri_mapping_lib PUBLIC mri_core Eigen3::Eigen octomap octomath PRIVATE ${PCL_LIBRARIES})

add_executable(mri_mapping node.cpp)
target_link_libraries(mri_mapping PRIVATE mri_mapping_lib mri_service)
