#pragma once

#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/point_types.h>

#include <pcl/features/feature.h>
#include <pcl/PolygonMesh.h>
#include <pcl/Vertices.h>

namespace pcl_mchmm {

/** \brief MC-HMM descriptors (Castellani, Cristani, Murino, TPAMI 2011) as a
 * pcl::Feature.
 *
 * Keypoints come from `setInputCloud` / `setIndices` (as for every PCL feature); the
 * mesh is the search surface plus its polygons (`setInputMesh`, or `setSearchSurface` +
 * `setPolygons`, like ROPSEstimation). Each keypoint is mapped to its nearest mesh
 * vertex; from there geodesic rings -> observations [si, bv, sv, nd] -> a circular
 * Gaussian HMM trained per keypoint. Output i belongs to keypoint
 * `(*indices_)[i]`.
 *
 * `setRadiusSearch (r)` sets the support radius d_K (mesh units). When it is not
 * called, d_K is `settings.support_ratio` (5%) of the mesh's bounding-box diagonal.
 * `setKSearch` is not used.
 *
 * Keypoints whose neighbourhood is invalid (too few valid rings, e.g. at a scan border)
 * get a NaN signature, `output.is_dense = false`, and are counted in the log (PCL
 * convention).
 *
 * The surface must hold finite points only (`pcl_mchmm::io::loadPolygonMesh` compacts
 * range scans).
 */
template <typename PointInT, typename PointOutT = MCHMMSignature>
class MCHMMEstimation : public pcl::Feature<PointInT, PointOutT> {
public:
  using Ptr = pcl::shared_ptr<MCHMMEstimation<PointInT, PointOutT>>;
  using ConstPtr = pcl::shared_ptr<const MCHMMEstimation<PointInT, PointOutT>>;
  using Base = pcl::Feature<PointInT, PointOutT>;
  using PointCloudOut = typename Base::PointCloudOut;
  using PointCloudIn = typename Base::PointCloudIn;

  using Base::feature_name_;
  using Base::getClassName;
  using Base::indices_;
  using Base::input_;
  using Base::k_;
  using Base::search_radius_;
  using Base::surface_;
  using Base::tree_;

  MCHMMEstimation() { feature_name_ = "MCHMMEstimation"; }

  /** \brief The mesh: its vertices become the search surface, its polygons the
   * connectivity. */
  void
  setInputMesh (const pcl::PolygonMesh::ConstPtr& mesh);

  /** \brief Polygons indexing the search surface (ROPS-style). */
  void
  setPolygons (const std::vector<pcl::Vertices>& polygons)
  {
    polygons_ = polygons;
    describer_.reset();
  }
  const std::vector<pcl::Vertices>&
  getPolygons () const
  {
    return polygons_;
  }

  /** \brief All stage settings (defaults documented in features::MCHMMSettings). */
  void
  setSettings (const features::MCHMMSettings& settings)
  {
    settings_ = settings;
    describer_.reset();
  }
  const features::MCHMMSettings&
  getSettings () const
  {
    return settings_;
  }

  /** \brief How faces are repaired and oriented when the mesh is built (default:
   * outward normals; set a viewpoint for range scans). */
  void
  setMeshBuildSettings (const mesh::MeshBuildSettings& settings)
  {
    mesh_settings_ = settings;
    describer_.reset();
  }

  /** \brief OpenMP threads (default 1); the output does not depend on it. */
  void
  setNumberOfThreads (unsigned int threads)
  {
    settings_.num_threads = std::max (1u, threads);
  }
  /** \brief Seed of the HMM initialisation (default 0). */
  void
  setSeed (std::uint64_t seed)
  {
    settings_.seed = seed;
  }

  /** \brief Reuses a describer already prepared on this very mesh (same vertices, in
   * order), e.g. one that detected the keypoints, so curvature and saliency are not
   * computed twice. */
  void
  setDescriber (const features::MCHMMDescriber::Ptr& describer)
  {
    describer_ = describer;
  }
  /** \brief The describer of the last compute (curvature, saliency map, keypoints,
   * timings). */
  features::MCHMMDescriber::Ptr
  getDescriber () const
  {
    return describer_;
  }

  /** \brief Number of keypoints of the last compute that got a NaN signature. */
  std::size_t
  getNumberOfInvalid () const
  {
    return invalid_count_;
  }

protected:
  bool
  initCompute () override;

private:
  void
  computeFeature (PointCloudOut& output) override;

  std::vector<pcl::Vertices> polygons_;
  features::MCHMMSettings settings_;
  mesh::MeshBuildSettings mesh_settings_;
  features::MCHMMDescriber::Ptr describer_;
  std::size_t invalid_count_ = 0;
};

} // namespace pcl_mchmm

#define PCL_INSTANTIATE_MCHMMEstimation(T, OutT)                                       \
  template class pcl_mchmm::MCHMMEstimation<T, OutT>;

#ifdef PCL_NO_PRECOMPILE
#include <pcl_mchmm/features/impl/mchmm_estimation.hpp>
#endif
