// Helpers the parts of the report share (spec, metrics, checks, rendering). Internal to mri_report_lib.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <unordered_set>

#include "config/vector3.hpp"
#include "geometry/segment.hpp"
#include "report.hpp"
#include "scenario.hpp"
#include "svg_plot.hpp"

namespace mri::sim::report_detail {

using Eigen::Vector3d;

inline std::string fmt(double v, int digits = 3) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(digits);
  o << v;
  return o.str();
}

inline double distance_to_polyline(const Vector3d& q, const std::vector<Vector3d>& pts) {
  if (pts.empty()) return std::numeric_limits<double>::infinity();
  if (pts.size() == 1) return (q - pts[0]).norm();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < pts.size(); ++i) best = std::min(best, (q - geometry::project_onto_segment(q, pts[i - 1], pts[i]).point).norm());
  return best;
}

// The row of a time series at or before t (0 when t is before the first).
inline std::size_t row_at(const std::vector<double>& t, double at) {
  const auto it = std::upper_bound(t.begin(), t.end(), at);
  return it == t.begin() ? 0 : static_cast<std::size_t>(it - t.begin() - 1);
}

struct KeyHash {
  std::size_t operator()(const Eigen::Vector3i& k) const {
    return (static_cast<std::size_t>(k.x()) * 73856093u) ^ (static_cast<std::size_t>(k.y()) * 19349663u) ^
           (static_cast<std::size_t>(k.z()) * 83492791u);
  }
};
inline Eigen::Vector3i key_of(const Vector3d& p, double res) {
  return {static_cast<int>(std::floor(p.x() / res)), static_cast<int>(std::floor(p.y() / res)), static_cast<int>(std::floor(p.z() / res))};
}

}  // namespace mri::sim::report_detail
