# Message types, written as rosidl writes them. C++ is generated at build time into
# ${CMAKE_CURRENT_BINARY_DIR}/gen (never committed) and compiled into mri_msgs.
set(MRI_IDL_FILES
  builtin_interfaces/msg/Time.idl
  builtin_interfaces/msg/Duration.idl
  std_msgs/msg/Header.idl
  std_msgs/msg/String.idl
  std_msgs/msg/ColorRGBA.idl
  geometry_msgs/msg/Point.idl
  geometry_msgs/msg/Vector3.idl
  geometry_msgs/msg/Quaternion.idl
  geometry_msgs/msg/Pose.idl
  geometry_msgs/msg/PoseStamped.idl
  geometry_msgs/msg/PoseWithCovariance.idl
  geometry_msgs/msg/Twist.idl
  geometry_msgs/msg/TwistWithCovariance.idl
  sensor_msgs/msg/PointField.idl
  sensor_msgs/msg/PointCloud2.idl
  sensor_msgs/msg/CompressedImage.idl
  visualization_msgs/msg/UVCoordinate.idl
  visualization_msgs/msg/MeshFile.idl
  visualization_msgs/msg/Marker.idl
  nav_msgs/msg/Odometry.idl
  nav_msgs/msg/Path.idl
  octomap_msgs/msg/Octomap.idl
  mri_msgs/msg/Counter.idl
  mri_msgs/msg/ServiceStatus.idl
  mri_msgs/msg/SensorCloud.idl
  mri_msgs/msg/LocalMap.idl
  mri_msgs/msg/Mesh.idl
  mri_msgs/msg/VirtualForce.idl
  mri_msgs/msg/Goal.idl
  mri_msgs/msg/InteractionMode.idl
  mri_msgs/msg/PlannerStatus.idl
  mri_msgs/msg/Setpoint.idl
  mri_msgs/msg/AdmittanceState.idl
  mri_msgs/msg/MapCommand.idl
  mri_msgs/msg/SimEvent.idl
  px4_msgs/msg/TrajectorySetpoint.idl
  px4_msgs/msg/OffboardControlMode.idl
  px4_msgs/msg/VehicleOdometry.idl
  px4_msgs/msg/VehicleCommand.idl
  px4_msgs/msg/VehicleStatus.idl
)

set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(gen_sources)
set(gen_headers)
set(idl_abs)
foreach(idl ${MRI_IDL_FILES})
  get_filename_component(dir ${idl} DIRECTORY)
  get_filename_component(name ${idl} NAME_WE)
  list(APPEND gen_sources ${gen_dir}/${dir}/${name}.cxx ${gen_dir}/${dir}/${name}PubSubTypes.cxx)
  list(APPEND gen_headers ${gen_dir}/${dir}/${name}.h ${gen_dir}/${dir}/${name}PubSubTypes.h)
  list(APPEND idl_abs ${CMAKE_CURRENT_SOURCE_DIR}/${idl})
endforeach()

add_custom_command(
  OUTPUT ${gen_dir}/.stamp ${gen_sources} ${gen_headers}
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/generate.sh ${CMAKE_CURRENT_SOURCE_DIR} ${gen_dir} ${gen_dir}/.stamp ${MRI_IDL_FILES}
  DEPENDS ${idl_abs} ${CMAKE_CURRENT_SOURCE_DIR}/generate.sh
  COMMENT "Generating C++ for ${CMAKE_CURRENT_LIST_DIR} IDL with fastddsgen"
  VERBATIM)

# The same types as ROS 2 sees them: .msg files (and mri_msgs as a ROS 2 package) under
# ${gen_dir}/ros2, and the table of type hashes and schemas in ros_types.cpp.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_custom_command(
  OUTPUT ${gen_dir}/ros_types.cpp
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/ros_interfaces.py ${CMAKE_CURRENT_SOURCE_DIR} ${gen_dir} ${MRI_IDL_FILES}
  DEPENDS ${idl_abs} ${CMAKE_CURRENT_SOURCE_DIR}/ros_interfaces.py
  COMMENT "Generating the ROS 2 view of the IDL (.msg, type hashes, schemas)"
  VERBATIM)

add_library(mri_msgs STATIC ${gen_sources} ${gen_dir}/ros_types.cpp)
target_include_directories(mri_msgs SYSTEM PUBLIC ${gen_dir})
target_include_directories(mri_msgs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mri_msgs PUBLIC fastrtps fastcdr)
# Generated files are independent translation units with no shared statics: compile them in batches.
set_target_properties(mri_msgs PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 13)
target_compile_options(mri_msgs PRIVATE -Wno-unused-parameter)
