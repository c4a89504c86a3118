#pragma once

#include <pcl_mchmm/features/mesh_feature_base.h>

#include <pcl/common/io.h>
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
  mesh::MeshBuildSettings build_settings = mesh_settings_;
  if (polygons_.empty() && !useTriangulatedSurface (build_settings))
    return false;
  const std::vector<pcl::Vertices>& polygons =
      polygons_.empty() ? triangulated_polygons_ : polygons_;
  const std::size_t n = surface_->size();
  for (const auto& poly : polygons)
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
  std::vector<std::vector<int>> faces (polygons.size());
  for (std::size_t i = 0; i < polygons.size(); ++i)
    faces[i].assign (polygons[i].vertices.begin(), polygons[i].vertices.end());
  auto mesh = std::make_shared<mesh::TriangleMesh>();
  std::string error;
  if (!mesh->build (std::move (vertices), faces, build_settings, &error)) {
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
bool
MeshFeatureBase<PointInT, PointOutT>::useTriangulatedSurface (
    mesh::MeshBuildSettings& build_settings)
{
  const bool organized = surface_->isOrganized();
  // Triangulate once per surface: a later compute on the same cloud, or on the
  // triangulated cloud itself (which surface_ then is), reuses the result.
  if (!triangulated_surface_ ||
      (surface_ != triangulated_from_ && surface_ != triangulated_surface_)) {
    pcl::PointCloud<pcl::PointXYZ> xyz;
    pcl::copyPointCloud (*surface_, xyz);
    pcl::PolygonMesh triangulated;
    std::string error;
    const bool ok =
        organized
            ? io::triangulateOrganizedCloud (xyz, triangulated, {}, &error)
            : io::triangulatePointCloud (xyz, triangulated, cloud_settings_, &error);
    if (!ok) {
      PCL_ERROR ("[pcl_mchmm::%s::initCompute] No polygons, and the search surface "
                 "(%zu points) could not be triangulated: %s\n",
                 getClassName().c_str(),
                 surface_->size(),
                 error.c_str());
      return false;
    }
    // Through PointXYZ: the triangulated cloud holds x, y, z only, and copyPointCloud
    // fills the fields PointInT shares with it without warning about the others.
    pcl::fromPCLPointCloud2 (triangulated.cloud, xyz);
    auto surface = pcl::make_shared<pcl::PointCloud<PointInT>>();
    pcl::copyPointCloud (xyz, *surface);
    triangulated_from_ = surface_;
    triangulated_surface_ = surface;
    triangulated_polygons_ = std::move (triangulated.polygons);
    triangulated_organized_ = organized;
  }
  // The triangulated points replace the surface for this compute (the polygons index
  // them), and so the search tree that Feature::initCompute built over the cloud.
  if (surface_ != triangulated_surface_) {
    surface_ = triangulated_surface_;
    tree_->setInputCloud (surface_);
  }
  // Faces face the sensor as io::loadTriangleMesh orients a cloud file's.
  const mesh::MeshBuildSettings oriented = io::meshBuildSettings (
      triangulated_organized_ ? io::MeshSource::RangeScan : io::MeshSource::PointCloud,
      io::RangeScanSettings(),
      cloud_settings_);
  build_settings.orient_outward = oriented.orient_outward;
  build_settings.viewpoint = oriented.viewpoint;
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
