// Three-element config values as Eigen vectors: [x, y, z] in YAML, finite, optionally each element
// within a range. The one reader every service's config uses for positions, boxes and per-axis gains.
#pragma once

#include <Eigen/Core>
#include <array>
#include <sstream>
#include <string>

#include "config.hpp"

namespace mri::config {

// Reads key into v when present (v keeps its default otherwise).
inline void read_vector(Node& n, const std::string& key, Eigen::Vector3d& v) {
  std::array<double, 3> a{v.x(), v.y(), v.z()};
  n.read(key, a);
  v = Eigen::Vector3d(a[0], a[1], a[2]);
}

// Reads key into v and checks min <= element <= max for every element; the error names the key and
// the element that is out of range.
inline void read_vector(Node& n, const std::string& key, Eigen::Vector3d& v, double min, double max) {
  Eigen::Vector3d candidate = v;
  read_vector(n, key, candidate);
  for (int i = 0; i < 3; ++i) {
    if (!(candidate[i] >= min && candidate[i] <= max)) {
      std::ostringstream msg;
      msg << "each element must be in [" << min << ", " << max << "], got " << candidate[i] << " at index " << i;
      n.fail(key, msg.str());
    }
  }
  v = candidate;
}

}  // namespace mri::config
