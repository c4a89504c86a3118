#pragma once
// Private to src/recognition: Eigen point lists as the PCL clouds that PCL's search,
// grouping and registration classes take.

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <vector>

namespace pcl_mchmm {
namespace recognition {
namespace detail {

inline pcl::PointCloud<pcl::PointXYZ>::Ptr
toCloud (const std::vector<Eigen::Vector3d>& points)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  cloud->resize (points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    (*cloud)[i].getVector3fMap() = points[i].cast<float>();
  return cloud;
}

} // namespace detail
} // namespace recognition
} // namespace pcl_mchmm
