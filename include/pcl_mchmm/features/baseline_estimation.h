#pragma once

/** \file baseline_estimation.h
 * \brief The paper's two baselines as pcl::Feature subclasses with mesh input (like
 * MCHMMEstimation): GeodesicSpinImageEstimation and ExponentialMapEstimation.
 */

#include <pcl_mchmm/features/exponential_map_descriptor.h>
#include <pcl_mchmm/features/geodesic_spin_image.h>
#include <pcl_mchmm/features/mesh_feature_base.h>
#include <pcl_mchmm/point_types.h>


namespace pcl_mchmm {

/** \brief Geodesic Spin Images (method.md §8.1) as a pcl::Feature; output i belongs to
 * keypoint
 * `(*indices_)[i]`, described at its nearest mesh vertex. Invalid keypoints: NaN,
 * is_dense = false. Match with features::spinImageSimilarity (higher = better). */
template <typename PointInT, typename PointOutT = GeodesicSpinImageSignature>
class GeodesicSpinImageEstimation : public MeshFeatureBase<PointInT, PointOutT> {
public:
  using Ptr = pcl::shared_ptr<GeodesicSpinImageEstimation<PointInT, PointOutT>>;
  using ConstPtr =
      pcl::shared_ptr<const GeodesicSpinImageEstimation<PointInT, PointOutT>>;
  using Base = MeshFeatureBase<PointInT, PointOutT>;
  using PointCloudOut = typename Base::PointCloudOut;

  GeodesicSpinImageEstimation() { this->feature_name_ = "GeodesicSpinImageEstimation"; }

  /** \brief All settings (defaults in features::GeodesicSpinImageSettings; the radius
   * search overrides support_radius). */
  void
  setSettings (const features::GeodesicSpinImageSettings& settings)
  {
    settings_ = settings;
  }
  const features::GeodesicSpinImageSettings&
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

private:
  void
  computeFeature (PointCloudOut& output) override;

  features::GeodesicSpinImageSettings settings_;
};

/** \brief Exponential Map Descriptors (method.md §8.2) as a pcl::Feature; output i
 * belongs to keypoint
 * `(*indices_)[i]`, described at its nearest mesh vertex. Invalid keypoints: NaN,
 * num_orientations = 0, is_dense = false. Match with features::exponentialMapSimilarity
 * (higher = better). */
template <typename PointInT, typename PointOutT = ExponentialMapSignature>
class ExponentialMapEstimation : public MeshFeatureBase<PointInT, PointOutT> {
public:
  using Ptr = pcl::shared_ptr<ExponentialMapEstimation<PointInT, PointOutT>>;
  using ConstPtr = pcl::shared_ptr<const ExponentialMapEstimation<PointInT, PointOutT>>;
  using Base = MeshFeatureBase<PointInT, PointOutT>;
  using PointCloudOut = typename Base::PointCloudOut;

  ExponentialMapEstimation() { this->feature_name_ = "ExponentialMapEstimation"; }

  /** \brief All settings (defaults in features::ExponentialMapSettings; the radius
   * search overrides support_radius). */
  void
  setSettings (const features::ExponentialMapSettings& settings)
  {
    settings_ = settings;
  }
  const features::ExponentialMapSettings&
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

private:
  void
  computeFeature (PointCloudOut& output) override;

  features::ExponentialMapSettings settings_;
};

} // namespace pcl_mchmm

#define PCL_INSTANTIATE_GeodesicSpinImageEstimation(T, OutT)                           \
  template class pcl_mchmm::MeshFeatureBase<T, OutT>;                                  \
  template class pcl_mchmm::GeodesicSpinImageEstimation<T, OutT>;
#define PCL_INSTANTIATE_ExponentialMapEstimation(T, OutT)                              \
  template class pcl_mchmm::MeshFeatureBase<T, OutT>;                                  \
  template class pcl_mchmm::ExponentialMapEstimation<T, OutT>;

#ifdef PCL_NO_PRECOMPILE
#include <pcl_mchmm/features/impl/baseline_estimation.hpp>
#endif
