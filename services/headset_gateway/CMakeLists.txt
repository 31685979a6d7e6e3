# mri_gateway_lib: the headset side's algorithms: marker filter, user force law, headset frames. No DDS.
add_library(mri_gateway_lib STATIC
  marker_filter.cpp
)
target_include_directories(mri_gateway_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_gateway_lib PUBLIC Eigen3::Eigen)
