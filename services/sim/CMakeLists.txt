# mri_sim_lib: the simulated world and its sensors. No DDS.
add_library(mri_sim_lib STATIC
  world.cpp
  quadrotor.cpp
)
target_include_directories(mri_sim_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_sim_lib PUBLIC Eigen3::Eigen)
