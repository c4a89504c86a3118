#pragma once

#include <pcl_mchmm/features/mesh_feature_base.h>

#include <pcl/common/point_tests.h>
#include <pcl/conversions.h>

#include <cmath>

namespace pcl_mchmm {

template <typename PointInT, typename PointOutT>
void
MeshFeatureBase<PointInT, PointOutT>::setInputMesh (
    const pcl::PolygonMesh::ConstPtr& mesh)
{
  if (!mesh) {
    PCL_ERROR ("[pcl_mchmm::%s::setInputMesh] The mesh is null.\n",
               getClassName().c_str());
    return;
  }
  auto cloud = pcl::make_shared<pcl::PointCloud<PointInT>>();
  pcl::fromPCLPointCloud2 (mesh->cloud, *cloud);
  this->setSearchSurface (cloud);
  setPolygons (mesh->polygons);
}

template <typename PointInT, typename PointOutT>
bool
MeshFeatureBase<PointInT, PointOutT>::initCompute()
{
  // The support radius is the only neighbourhood parameter; k is a placeholder so that
  // Feature's "exactly one of k and radius" check passes when the radius is left to its
  // default.
  k_ = search_radius_ > 0.0 ? 0 : 1;
  if (!Base::initCompute())
    return false;
  if (polygons_.empty()) {
    PCL_ERROR (
        "[pcl_mchmm::%s::initCompute] No polygons: call setInputMesh or setPolygons.\n",
        getClassName().c_str());
    return false;
  }
  const std::size_t n = surface_->size();
  for (const auto& poly : polygons_)
    for (const auto idx : poly.vertices)
      if (idx < 0 || static_cast<std::size_t> (idx) >= n) {
        PCL_ERROR ("[pcl_mchmm::%s::initCompute] A polygon references vertex %d but "
                   "the search surface "
                   "has %zu points (was setSearchSurface forgotten?).\n",
                   getClassName().c_str(),
                   static_cast<int> (idx),
                   n);
        return false;
      }
  if (mesh_ && mesh_surface_ == surface_.get() &&
      static_cast<std::size_t> (mesh_->numVertices()) == n)
    return true;
  std::vector<Eigen::Vector3d> vertices (n);
  for (std::size_t i = 0; i < n; ++i)
    vertices[i] = (*surface_)[i].getVector3fMap().template cast<double>();
  std::vector<std::vector<int>> polygons (polygons_.size());
  for (std::size_t i = 0; i < polygons_.size(); ++i)
    polygons[i].assign (polygons_[i].vertices.begin(), polygons_[i].vertices.end());
  auto mesh = std::make_shared<mesh::TriangleMesh>();
  std::string error;
  if (!mesh->build (std::move (vertices), polygons, mesh_settings_, &error)) {
    PCL_ERROR ("[pcl_mchmm::%s::initCompute] Invalid mesh: %s\n",
               getClassName().c_str(),
               error.c_str());
    return false;
  }
  mesh_ = mesh;
  mesh_surface_ = surface_.get();
  return true;
}

template <typename PointInT, typename PointOutT>
std::vector<int>
MeshFeatureBase<PointInT, PointOutT>::keypointVertices (double max_distance) const
{
  std::vector<int> vertices (indices_->size(), -1);
  pcl::Indices nn (1);
  std::vector<float> d2 (1);
  std::size_t far = 0;
  for (std::size_t i = 0; i < indices_->size(); ++i) {
    const PointInT& p = (*input_)[(*indices_)[i]];
    if (!pcl::isFinite (p) || tree_->nearestKSearch (p, 1, nn, d2) != 1)
      continue;
    if (std::sqrt (static_cast<double> (d2[0])) > max_distance)
      ++far;
    else
      vertices[i] = static_cast<int> (nn[0]);
  }
  if (far > 0)
    PCL_WARN ("[pcl_mchmm::%s::compute] %zu of %zu keypoints are farther than d_K = %g "
              "from the mesh (NaN descriptor).\n",
              getClassName().c_str(),
              far,
              indices_->size(),
              max_distance);
  return vertices;
}

} // namespace pcl_mchmm
