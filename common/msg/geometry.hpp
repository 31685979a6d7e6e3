// geometry_msgs points and vectors <-> Eigen.
#pragma once

#include <Eigen/Core>

#include "geometry_msgs/msg/Point.h"
#include "geometry_msgs/msg/Vector3.h"

namespace mri::msg {

inline Eigen::Vector3d vec(const geometry_msgs::msg::Point& p) { return {p.x(), p.y(), p.z()}; }
inline Eigen::Vector3d vec(const geometry_msgs::msg::Vector3& p) { return {p.x(), p.y(), p.z()}; }

inline geometry_msgs::msg::Point point(const Eigen::Vector3d& v) {
  geometry_msgs::msg::Point p;
  p.x(v.x());
  p.y(v.y());
  p.z(v.z());
  return p;
}

inline geometry_msgs::msg::Vector3 vector3(const Eigen::Vector3d& v) {
  geometry_msgs::msg::Vector3 p;
  p.x(v.x());
  p.y(v.y());
  p.z(v.z());
  return p;
}

}  // namespace mri::msg
