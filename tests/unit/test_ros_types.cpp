// The ROS 2 view of the IDL: REP-2011 type hashes against the values ROS 2 itself publishes, and the
// ros2msg schemas MCAP files and Foxglove carry.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "ros_types.hpp"

using mri::dds::ros_type;
using mri::dds::ros_types;

TEST(RosTypes, TypeHashesAreTheOnesRos2Publishes) {
  // From ROS 2's own generated type support (Jazzy): a flat type, a nested one, a type with a nested
  // sequence and byte data, and the hash the issue names.
  const std::pair<const char*, const char*> published[] = {
      {"std_msgs/msg/String", "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"},
      {"builtin_interfaces/msg/Time", "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197"},
      {"std_msgs/msg/Header", "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01"},
      {"geometry_msgs/msg/Point", "RIHS01_6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881"},
      {"sensor_msgs/msg/PointCloud2", "RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5"},
  };
  for (const auto& [name, hash] : published) {
    const auto* t = ros_type(name);
    ASSERT_NE(t, nullptr) << name;
    EXPECT_STREQ(t->type_hash, hash) << name;
  }
}

TEST(RosTypes, EveryTypeHasItsDdsNameAHashAndASchema) {
  std::set<std::string> names;
  for (const auto& t : ros_types()) {
    const std::string ros = t.ros_name;
    EXPECT_TRUE(names.insert(ros).second) << ros;
    const auto first = ros.find('/'), second = ros.rfind('/');
    const std::string dds = ros.substr(0, first) + "::msg::dds_::" + ros.substr(second + 1) + "_";
    EXPECT_EQ(std::string(t.dds_name), dds);
    EXPECT_EQ(ros_type(dds), &t);
    EXPECT_EQ(std::string(t.type_hash).size(), 7u + 64u) << ros;
    EXPECT_EQ(std::string(t.type_hash).rfind("RIHS01_", 0), 0u) << ros;
    EXPECT_FALSE(std::string(t.schema).empty()) << ros;
  }
  EXPECT_GE(names.size(), 30u);
  EXPECT_EQ(ros_type("mri_msgs/msg/NoSuchType"), nullptr);
}

TEST(RosTypes, ASchemaHoldsTheDefinitionThenEachDependencyOnce) {
  const std::string s = ros_type("nav_msgs/msg/Odometry")->schema;
  const std::string rule(80, '=');
  // After the type's own comment, its first field.
  EXPECT_EQ(s.rfind("# nav_msgs/msg/Odometry", 0), 0u) << s.substr(0, 200);
  EXPECT_EQ(s.substr(s.find('\n') + 1).rfind("std_msgs/Header header", 0), 0u) << s.substr(0, 200);
  for (const char* dep : {"builtin_interfaces/msg/Time", "std_msgs/msg/Header", "geometry_msgs/msg/PoseWithCovariance",
                          "geometry_msgs/msg/Pose", "geometry_msgs/msg/Point", "geometry_msgs/msg/Quaternion",
                          "geometry_msgs/msg/TwistWithCovariance", "geometry_msgs/msg/Twist", "geometry_msgs/msg/Vector3"}) {
    const std::string marker = rule + "\nMSG: " + dep + "\n";
    const auto at = s.find(marker);
    EXPECT_NE(at, std::string::npos) << dep;
    EXPECT_EQ(s.find(marker, at + 1), std::string::npos) << dep << " twice";
  }
  // A type of this project keeps its constants and its units.
  const std::string goal = ros_type("mri_msgs/msg/Goal")->schema;
  EXPECT_NE(goal.find("uint8 ACTION_SET=1"), std::string::npos);
  EXPECT_NE(goal.find("geometry_msgs/Point position  # m, in W"), std::string::npos);
}
