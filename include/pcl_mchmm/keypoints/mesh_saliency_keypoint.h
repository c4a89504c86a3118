#pragma once

/** \file mesh_saliency_keypoint.h
 * \brief PCL-style front end of the mesh-saliency keypoint detector: a PolygonMesh in,
 * the keypoint cloud and their vertex indices out.
 */

#include <pcl_mchmm/keypoints/mesh_saliency.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/PointIndices.h>
#include <pcl/PolygonMesh.h>

#include <memory>

namespace pcl_mchmm {

/** \brief Multi-scale mesh-saliency keypoints (keypoints::MeshSaliencyDetector) with
 * the PCL API shape: setInputMesh, setters, compute.
 *
 * The keypoints are mesh vertices: the output cloud holds their positions and
 * getKeypointsIndices() their vertex indices into the input mesh's cloud, which is what
 * MCHMMEstimation::setIndices takes. A mesh with nothing salient (a sphere, a plane)
 * gives an empty cloud and no error; a missing or degenerate mesh or a bad setting
 * prints a PCL_ERROR and gives an empty cloud.
 *
 * \code
 * pcl_mchmm::MeshSaliencyKeypoint detector;
 * detector.setInputMesh (mesh);            // pcl::PolygonMesh::ConstPtr
 * detector.setRadius (d_K);                // the descriptor's support radius
 * pcl::PointCloud<pcl::PointXYZ> keypoints;
 * detector.compute (keypoints);
 * \endcode
 */
class MeshSaliencyKeypoint {
public:
  using Ptr = std::shared_ptr<MeshSaliencyKeypoint>;
  using ConstPtr = std::shared_ptr<const MeshSaliencyKeypoint>;
  using PointCloudOut = pcl::PointCloud<pcl::PointXYZ>;

  MeshSaliencyKeypoint() = default;

  /** \brief The mesh to detect keypoints on (xyz fields of its cloud; polygons are
   * fan-triangulated). */
  void
  setInputMesh (const pcl::PolygonMesh::ConstPtr& mesh)
  {
    input_mesh_ = mesh;
  }
  pcl::PolygonMesh::ConstPtr
  getInputMesh () const
  {
    return input_mesh_;
  }

  /** \brief Support radius d_K in mesh units, which sets the non-maximum-suppression
   * radius and the border margin (default 0: 5% of the diagonal of the mesh's
   * principal-axes box, the same for a rotated mesh). Give two meshes that are to be
   * matched the same d_K. */
  void
  setRadius (double radius)
  {
    settings_.support_radius = radius;
  }
  double
  getRadius () const
  {
    return settings_.support_radius;
  }

  /** \brief OpenMP threads (default 1; values < 1 mean 1). The keypoints do not depend
   * on it. */
  void
  setNumberOfThreads (int num_threads)
  {
    settings_.num_threads = num_threads;
  }
  int
  getNumberOfThreads () const
  {
    return settings_.num_threads;
  }

  /** \brief Every detector setting (scales, threshold, cap, ...; defaults in
   * keypoints::SaliencySettings). setRadius and setNumberOfThreads set two of them. */
  void
  setSaliencySettings (const keypoints::SaliencySettings& settings)
  {
    settings_ = settings;
  }
  const keypoints::SaliencySettings&
  getSaliencySettings () const
  {
    return settings_;
  }

  /** \brief How the PolygonMesh becomes a TriangleMesh (defaults: repair the winding
   * and orient closed meshes outward; for a range scan set orient_outward = false and
   * the viewpoint). */
  void
  setMeshBuildSettings (const mesh::MeshBuildSettings& settings)
  {
    build_settings_ = settings;
  }

  /** \brief Detects the keypoints, most salient first. On failure `output` is empty
   * and a PCL_ERROR names the reason. */
  void
  compute (PointCloudOut& output);

  /** \brief Vertex indices of the keypoints of the last compute(), in output order. */
  pcl::PointIndicesConstPtr
  getKeypointsIndices () const
  {
    return keypoints_indices_;
  }

  /** \brief The last compute()'s full result: the per-vertex saliency map in [0, 1],
   * the base scale and the d_K used. */
  const keypoints::SaliencyResult&
  getSaliency () const
  {
    return result_;
  }

private:
  pcl::PolygonMesh::ConstPtr input_mesh_;
  keypoints::SaliencySettings settings_;
  mesh::MeshBuildSettings build_settings_;
  keypoints::SaliencyResult result_;
  pcl::PointIndicesPtr keypoints_indices_ = pcl::make_shared<pcl::PointIndices>();
};

} // namespace pcl_mchmm
