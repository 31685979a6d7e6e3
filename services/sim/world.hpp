// The simulated world: a floor (z = 0), an optional ceiling, boxes (axis-aligned or turned about z)
// and vertical cylinders, with ray casts and distance queries against them.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace mri::sim {

struct Box {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Ones();  // full extents, m
  double yaw_rad = 0;                              // turned about z
  std::string name;
};

struct Cylinder {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // x, y
  double radius_m = 0.2;
  double z_min_m = 0, z_max_m = 3;
  std::string name;
};

class World {
 public:
  void add(const Box& b) { boxes_.push_back(b); }
  void add(const Cylinder& c) { cylinders_.push_back(c); }
  // Removes the last cylinder, else the last box, of that name; false when there is none.
  bool remove_last(const std::string& name);
  // The floor is the plane z = 0 (on by default); the ceiling, when set, the plane z = height.
  void set_floor(bool present) { floor_ = present; }
  void set_ceiling(std::optional<double> height_m) { ceiling_m_ = height_m; }
  bool floor() const { return floor_; }
  const std::optional<double>& ceiling_m() const { return ceiling_m_; }
  // A wall between two points on the floor (thickness, height), with optional door gaps along it:
  // each gap is (distance from `from` to the gap's centre, gap width), full height.
  void add_wall(const Eigen::Vector2d& from, const Eigen::Vector2d& to, double thickness_m, double height_m,
                const std::vector<std::pair<double, double>>& gaps = {}, const std::string& name = "wall");

  // Distance along the unit direction to the first surface within max_m; nullopt when none.
  std::optional<double> raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_m) const;
  // Distance from p to the nearest surface (0 inside an obstacle).
  double distance(const Eigen::Vector3d& p) const;
  // The same, to the boxes and cylinders of one name only (infinity when none has it).
  double distance_to(const std::string& name, const Eigen::Vector3d& p) const;
  bool inside_obstacle(const Eigen::Vector3d& p) const { return distance(p) <= 0.0; }

  const std::vector<Box>& boxes() const { return boxes_; }
  const std::vector<Cylinder>& cylinders() const { return cylinders_; }

 private:
  std::vector<Box> boxes_;
  std::vector<Cylinder> cylinders_;
  bool floor_ = true;
  std::optional<double> ceiling_m_;
};

// A pinhole depth camera (stereo-like): pixels cast rays; depth noise grows with depth squared.
struct DepthCameraParams {
  int width = 320;
  int height = 240;
  double horizontal_fov_rad = 1.2;  // ~69 deg
  double min_range_m = 0.3;
  double max_range_m = 4.0;
  double noise_at_1m_m = 0.0;       // sigma = noise_at_1m * depth^2
  double dropout = 0.0;             // probability a pixel returns nothing
};

// Points in the camera frame (x forward, y left, z up: the body convention), one per valid pixel.
// Pixels that see nothing within max range give nothing. seed makes noise and dropouts repeatable.
std::vector<Eigen::Vector3f> render_depth(const World& world, const Eigen::Isometry3d& camera_to_world,
                                          const DepthCameraParams& params, unsigned seed);

}  // namespace mri::sim
