# mri_gateway_lib: the headset side's algorithms and protocol: marker filter, user force law, headset
# frames, rosbridge v2 parsing, the table of bridged topics and their codecs (gateway_wire.hpp). No DDS
# participant. Its compiled sources open no sockets; the header-only WebSocket/HTTP server
# (ws_server.hpp) is for the node and its tests.
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenSSL REQUIRED)
add_library(mri_gateway_lib STATIC
  marker_filter.cpp
  force_source.cpp
  stamp_sync.cpp
  rosbridge.cpp
  rosapi.cpp
  auth.cpp
  subscriptions.cpp
  voxel_delta.cpp
  headset_messages.cpp
  gateway_config.cpp
)
target_include_directories(mri_gateway_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_gateway_lib PUBLIC mri_core Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE OpenSSL::Crypto)

add_executable(mri_headset_gateway node.cpp)
target_link_libraries(mri_headset_gateway PRIVATE mri_gateway_lib mri_service Threads::Threads)
