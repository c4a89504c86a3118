#pragma once

#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/features/mesh_feature_base.h>
#include <pcl_mchmm/point_types.h>

namespace pcl_mchmm {

/** \brief MC-HMM descriptors (Castellani, Cristani, Murino, TPAMI 2011) as a
 * pcl::Feature.
 *
 * Keypoints come from `setInputCloud` / `setIndices` (as for every PCL feature); the
 * mesh is the search surface plus its polygons (`setInputMesh`, or `setSearchSurface` +
 * `setPolygons`, like ROPSEstimation). Each keypoint is mapped to its nearest mesh
 * vertex; from there geodesic rings -> observations (default [si, slope, pdir, nd,
 * dsi]; MCHMMSettings::paper() for the paper's [si, bv, sv, nd]) -> a circular Gaussian
 * HMM trained per keypoint. Output i belongs to keypoint
 * `(*indices_)[i]`.
 *
 * `setRadiusSearch (r)` sets the support radius d_K (mesh units). When it is not
 * called, d_K is `settings.support_ratio` (5%) of the diagonal of the mesh's
 * principal-axes bounding box (`settings.support_box`), which does not change when the
 * mesh is rotated.
 * `setKSearch` is not used.
 *
 * Keypoints whose neighbourhood is invalid (too few valid rings, e.g. at a scan border)
 * get a NaN signature, `output.is_dense = false`, and are counted in the log (PCL
 * convention).
 *
 * The surface of a mesh must hold finite points only (`pcl_mchmm::io::loadPolygonMesh`
 * compacts range scans). A search surface without polygons, or no surface at all (the
 * input cloud is then the surface), is a point cloud that MeshFeatureBase triangulates.
 */
template <typename PointInT, typename PointOutT = MCHMMSignature>
class MCHMMEstimation : public MeshFeatureBase<PointInT, PointOutT> {
public:
  using Ptr = pcl::shared_ptr<MCHMMEstimation<PointInT, PointOutT>>;
  using ConstPtr = pcl::shared_ptr<const MCHMMEstimation<PointInT, PointOutT>>;
  using Base = MeshFeatureBase<PointInT, PointOutT>;
  using PointCloudOut = typename Base::PointCloudOut;

  MCHMMEstimation() { this->feature_name_ = "MCHMMEstimation"; }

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
   * order, same support radius), e.g. one that detected the keypoints, so curvature and
   * saliency are not computed twice. */
  void
  setDescriber (const features::MCHMMDescriber::Ptr& describer)
  {
    describer_ = describer;
  }
  /** \brief The describer of the last compute (saliency map, keypoints, timings, and
   * the curvature at the vertices the rings needed: see MCHMMDescriber::curvature()).
   */
  features::MCHMMDescriber::Ptr
  getDescriber () const
  {
    return describer_;
  }

protected:
  bool
  initCompute () override;

private:
  void
  computeFeature (PointCloudOut& output) override;

  features::MCHMMSettings settings_;
  features::MCHMMDescriber::Ptr describer_;
};

} // namespace pcl_mchmm

#define PCL_INSTANTIATE_MCHMMEstimation(T, OutT)                                       \
  template class pcl_mchmm::MeshFeatureBase<T, OutT>;                                  \
  template class pcl_mchmm::MCHMMEstimation<T, OutT>;

#ifdef PCL_NO_PRECOMPILE
#include <pcl_mchmm/features/impl/mchmm_estimation.hpp>
#endif
