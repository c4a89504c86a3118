#pragma once

#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/bounding_box.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <pcl/features/feature.h>
#include <pcl/PolygonMesh.h>
#include <pcl/Vertices.h>

#include <memory>
#include <vector>

namespace pcl_mchmm {

/** \brief What every mesh-input feature of pcl_mchmm shares (MCHMMEstimation and the
 * baselines): the mesh input (search surface + polygons, ROPS-style), the support
 * radius (`setRadiusSearch`, default 5% of the bounding-box diagonal), the TriangleMesh
 * built in initCompute (cached while the surface and polygons do not change) and
 * keypoint -> nearest mesh vertex (within d_K).
 *
 * A search surface given without polygons is a point cloud, triangulated in
 * initCompute as pcl_mchmm::io::loadPolygonMesh does for a cloud file: an organized
 * cloud (a range image) over its grid, an unorganized one by greedy projection
 * (setPointCloudSettings). The surface then becomes the triangulated cloud (non-finite
 * points dropped, or the voxel grid's points), which getSearchSurface returns. */
template <typename PointInT, typename PointOutT>
class MeshFeatureBase : public pcl::Feature<PointInT, PointOutT> {
public:
  using Base = pcl::Feature<PointInT, PointOutT>;
  using PointCloudOut = typename Base::PointCloudOut;
  using Base::getClassName;
  using Base::indices_;
  using Base::input_;
  using Base::k_;
  using Base::search_radius_;
  using Base::surface_;
  using Base::tree_;

  /** \brief The mesh: its vertices become the search surface, its polygons the
   * connectivity. */
  void
  setInputMesh (const pcl::PolygonMesh::ConstPtr& mesh);

  /** \brief Polygons indexing the search surface (ROPS-style). */
  void
  setPolygons (const std::vector<pcl::Vertices>& polygons)
  {
    polygons_ = polygons;
    mesh_.reset();
  }
  /** \brief How a search surface without polygons (a point cloud) is triangulated
   * (default: io::PointCloudSettings(); organized clouds use io::RangeScanSettings()).
   */
  void
  setPointCloudSettings (const io::PointCloudSettings& settings)
  {
    cloud_settings_ = settings;
    triangulated_surface_.reset();
    mesh_.reset();
  }
  /** \brief How faces are repaired and oriented when the mesh is built (default:
   * outward normals). */
  void
  setMeshBuildSettings (const mesh::MeshBuildSettings& settings)
  {
    mesh_settings_ = settings;
    mesh_.reset();
  }
  /** \brief Number of keypoints of the last compute that got a NaN descriptor. */
  std::size_t
  getNumberOfInvalid () const
  {
    return invalid_count_;
  }
  /** \brief The mesh built from the surface and polygons in the last compute. */
  /** \brief Supplies the TriangleMesh already built from the current search surface
   * (same vertices, in order) and polygons, so initCompute does not build it again.
   * Call it after setInputMesh / setSearchSurface + setPolygons; a vertex-count
   * mismatch makes initCompute rebuild. */
  void
  setTriangleMesh (const std::shared_ptr<const mesh::TriangleMesh>& mesh)
  {
    mesh_ = mesh;
    mesh_surface_ = surface_.get();
  }
  std::shared_ptr<const mesh::TriangleMesh>
  getTriangleMesh () const
  {
    return mesh_;
  }

protected:
  bool
  initCompute () override;
  /** \brief Nearest mesh vertex of each keypoint; -1 (a NaN descriptor) for a
   * non-finite keypoint and for one farther than `max_distance` (d_K) from every
   * vertex, which would otherwise be described by a neighbourhood it is not in (a
   * PCL_WARN counts them). */
  std::vector<int>
  keypointVertices (double max_distance) const;
  /** \brief d_K: the radius search when set, else `ratio` x the diagonal of the mesh's
   * principal-axes box (the same d_K for a rotated mesh, as MCHMMEstimation's). */
  double
  supportRadius (double ratio) const
  {
    return search_radius_ > 0.0
               ? search_radius_
               : ratio * mesh::boundingBoxDiagonal (
                             *mesh_, mesh::BoundingBoxType::PrincipalAxes);
  }

  /** \brief Replaces a polygon-less search surface by its triangulation (made once per
   * surface) and sets the faces' orientation in `build_settings`; false (with
   * PCL_ERROR) when it cannot be triangulated. */
  bool
  useTriangulatedSurface (mesh::MeshBuildSettings& build_settings);

  std::vector<pcl::Vertices> polygons_;
  mesh::MeshBuildSettings mesh_settings_;
  io::PointCloudSettings cloud_settings_;
  /// The last triangulated point cloud: the surface it came from (held, so that its
  /// address cannot be reused by another cloud), its points and faces.
  typename pcl::PointCloud<PointInT>::ConstPtr triangulated_from_;
  typename pcl::PointCloud<PointInT>::ConstPtr triangulated_surface_;
  std::vector<pcl::Vertices> triangulated_polygons_;
  bool triangulated_organized_ = false;
  std::shared_ptr<const mesh::TriangleMesh> mesh_;
  const void* mesh_surface_ = nullptr; ///< surface the cached mesh was built from
  std::size_t invalid_count_ = 0;
};

} // namespace pcl_mchmm

#ifdef PCL_NO_PRECOMPILE
#include <pcl_mchmm/features/impl/mesh_feature_base.hpp>
#endif
