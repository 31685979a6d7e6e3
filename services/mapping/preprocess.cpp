// The only translation unit of the mapping library that includes PCL.
#include "preprocess.hpp"

#include <algorithm>

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>

namespace mri::mapping {

namespace {
std::vector<Eigen::Vector3f> downsample(const std::vector<Eigen::Vector3f>& in, double leaf) {
  if (leaf <= 0 || in.empty()) return in;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->points.reserve(in.size());
  for (const auto& p : in) cloud->points.emplace_back(p.x(), p.y(), p.z());
  cloud->width = static_cast<std::uint32_t>(cloud->points.size());
  cloud->height = 1;
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cloud);
  const float l = static_cast<float>(leaf);
  grid.setLeafSize(l, l, l);
  pcl::PointCloud<pcl::PointXYZ> out;
  grid.filter(out);
  std::vector<Eigen::Vector3f> result;
  result.reserve(out.size());
  for (const auto& p : out.points) result.emplace_back(p.x, p.y, p.z);
  return result;
}
}  // namespace

Prepared preprocess(const std::vector<Eigen::Vector3f>& points, const Eigen::Isometry3d& T, const PreprocessParams& p) {
  Prepared r;
  // Points are placed in W in double precision: a surface on a voxel boundary then falls on the same
  // side as any other double-precision pipeline would put it.
  auto to_world = [&T](const Eigen::Vector3f& s) -> Eigen::Vector3f { return (T * s.cast<double>()).cast<float>(); };
  const float min2 = static_cast<float>(p.min_range_m * p.min_range_m);
  const float max_r = static_cast<float>(p.max_range_m);
  std::vector<Eigen::Vector3f> hits, far;
  hits.reserve(points.size());
  for (const auto& s : points) {
    const float r2 = s.squaredNorm();
    if (r2 < min2) {
      ++r.too_close;
      continue;
    }
    if (r2 > max_r * max_r) far.push_back(to_world(s * (max_r / std::sqrt(r2))));
    else hits.push_back(to_world(s));
  }
  if (p.remove_outliers && hits.size() > static_cast<std::size_t>(p.outlier_neighbours) + 1) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& h : hits) cloud->points.emplace_back(h.x(), h.y(), h.z());
    cloud->width = static_cast<std::uint32_t>(cloud->points.size());
    cloud->height = 1;
    pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
    sor.setInputCloud(cloud);
    sor.setMeanK(p.outlier_neighbours);
    sor.setStddevMulThresh(p.outlier_stddev);
    pcl::PointCloud<pcl::PointXYZ> kept;
    sor.filter(kept);
    r.removed_outliers = hits.size() - kept.size();
    hits.clear();
    for (const auto& k : kept.points) hits.emplace_back(k.x, k.y, k.z);
  }
  r.hits_w = downsample(hits, p.voxel_m);
  if (p.clear_voxel_m > p.voxel_m) r.clear_w = downsample(r.hits_w, p.clear_voxel_m);
  r.max_range_w = downsample(far, std::max(p.voxel_m, p.far_voxel_m));
  return r;
}

}  // namespace mri::mapping
