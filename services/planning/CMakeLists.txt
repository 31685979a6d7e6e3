# mri_planning_lib: distance field, OMPL RRT* planner and the online session. No DDS.
find_package(ompl REQUIRED)
if(NOT TARGET mri_ompl)
  add_library(mri_ompl INTERFACE)
  target_include_directories(mri_ompl SYSTEM INTERFACE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(mri_ompl INTERFACE ${OMPL_LIBRARIES})
endif()

add_library(mri_planning_lib STATIC
  distance_field.cpp
  planner.cpp
  session.cpp
  planning_config.cpp
)
target_include_directories(mri_planning_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_planning_lib PUBLIC mri_core Eigen3::Eigen PRIVATE mri_ompl)

add_executable(mri_planning node.cpp)
target_link_libraries(mri_planning PRIVATE mri_planning_lib mri_service)
