# mri_sim_lib: the simulated world and its sensors. No DDS.
add_library(mri_sim_lib STATIC
  world.cpp
  quadrotor.cpp
  scenario.cpp
)
target_include_directories(mri_sim_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_sim_lib PUBLIC mri_core Eigen3::Eigen)

add_executable(mri_sim_drone node.cpp)
target_link_libraries(mri_sim_drone PRIVATE mri_sim_lib mri_service)
