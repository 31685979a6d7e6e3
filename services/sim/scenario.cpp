#include "scenario.hpp"

#include "config/vector3.hpp"

namespace mri::sim {

void load_world(config::Node n, World& world) {
  bool floor = true;
  n.read("floor", floor);
  world.set_floor(floor);
  if (n.has("ceiling_m")) {
    double ceiling = 3.0;
    n.read("ceiling_m", ceiling, 0.3, 100.0);
    world.set_ceiling(ceiling);
  }
  for (config::Node b : n.children("boxes")) {
    Box box;
    box.center = Eigen::Vector3d::Zero();
    box.size = Eigen::Vector3d::Ones();
    config::read_vector(b, "center_m", box.center);
    config::read_vector(b, "size_m", box.size);
    if (!(box.size.minCoeff() > 0)) b.fail("size_m", "every extent must be positive");
    b.read("yaw_rad", box.yaw_rad, -7.0, 7.0);
    b.read("name", box.name);
    world.add(box);
  }
  for (config::Node w : n.children("walls")) {
    std::vector<double> from, to, doors;
    w.read("from_m", from);
    w.read("to_m", to);
    if (from.size() != 2) w.fail("from_m", "must be [x, y]");
    if (to.size() != 2) w.fail("to_m", "must be [x, y]");
    double thickness = 0.1, height = 2.5;
    w.read("thickness_m", thickness, 0.01, 10.0);
    w.read("height_m", height, 0.01, 100.0);
    std::vector<std::pair<double, double>> gaps;
    for (config::Node d : w.children("doors")) {
      double centre = 0, width = 1;
      d.read("centre_m", centre, 0.0, 1e4);
      d.read("width_m", width, 0.01, 1e4);
      gaps.emplace_back(centre, width);
    }
    std::string name = "wall";
    w.read("name", name);
    world.add_wall({from[0], from[1]}, {to[0], to[1]}, thickness, height, gaps, name);
  }
  for (config::Node c : n.children("cylinders")) {
    Cylinder cyl;
    std::vector<double> centre;
    c.read("center_m", centre);
    if (centre.size() != 2) c.fail("center_m", "must be [x, y]");
    cyl.center = Eigen::Vector2d(centre[0], centre[1]);
    c.read("radius_m", cyl.radius_m, 0.01, 100.0);
    double height = 2.5;
    c.read("height_m", height, 0.01, 100.0);
    cyl.z_max_m = height;
    c.read("name", cyl.name);
    world.add(cyl);
  }
}

void load_drone(config::Node n, DroneStart& start) {
  config::read_vector(n, "start_m", start.position_m);
  n.read("yaw_rad", start.yaw_rad, -7.0, 7.0);
}

}  // namespace mri::sim
