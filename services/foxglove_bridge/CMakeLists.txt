# mri_foxglove_lib: the Foxglove WebSocket protocol's frames and client ops. No DDS, no sockets.
find_package(nlohmann_json 3 REQUIRED)
add_library(mri_foxglove_lib STATIC foxglove_protocol.cpp)
target_include_directories(mri_foxglove_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_foxglove_lib PUBLIC nlohmann_json::nlohmann_json)

# The service: its WebSocket server is the gateway's (ws_server.hpp, header-only).
add_executable(mri_foxglove node.cpp foxglove_config.cpp)
target_link_libraries(mri_foxglove PRIVATE mri_foxglove_lib mri_gateway_lib mri_service Threads::Threads)
