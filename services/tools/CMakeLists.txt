# The `mri` command line tool.
add_library(mri_tools STATIC
  launcher.cpp
  map_cmd.cpp
  topic_graph.cpp
  topic_cmd.cpp
  type_registry.cpp
)
target_include_directories(mri_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_tools PUBLIC mri_dds mri_mapping_lib)

add_executable(mri mri.cpp)
target_link_libraries(mri PRIVATE mri_tools)
