# mri_admittance_lib: the variable admittance controller, force field and safety layer. No DDS.
add_library(mri_admittance_lib STATIC
  mass_spring_damper.cpp
  damping.cpp
  repulsion.cpp
  path_reference.cpp
  safety.cpp
  controller.cpp
  admittance_config.cpp
)
target_include_directories(mri_admittance_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_admittance_lib PUBLIC mri_core Eigen3::Eigen)

add_executable(mri_admittance node.cpp)
target_link_libraries(mri_admittance PRIVATE mri_admittance_lib mri_service)
