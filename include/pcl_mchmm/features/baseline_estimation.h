#pragma once

/** \file baseline_estimation.h
 * \brief The paper's two baselines as pcl::Feature subclasses with mesh input (like
 * MCHMMEstimation): GeodesicSpinImageEstimation and ExponentialMapEstimation.
 */

#include <pcl_mchmm/features/exponential_map_descriptor.h>
#include <pcl_mchmm/features/geodesic_spin_image.h>
#include <pcl_mchmm/point_types.h>

#include <pcl/features/feature.h>
#include <pcl/PolygonMesh.h>
#include <pcl/Vertices.h>

namespace pcl_mchmm {

/** \brief What both baseline features share: the mesh input (search surface + polygons,
 * ROPS-style), the support radius (`setRadiusSearch`, default 5% of the bounding-box
 * diagonal), the TriangleMesh built in initCompute (cached while the surface and
 * polygons do not change) and keypoint -> nearest mesh vertex. */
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
  std::shared_ptr<const mesh::TriangleMesh>
  getTriangleMesh () const
  {
    return mesh_;
  }

protected:
  bool
  initCompute () override;
  /** \brief Nearest mesh vertex of each keypoint (-1 for a non-finite keypoint). */
  std::vector<int>
  keypointVertices () const;
  /** \brief d_K: the radius search when set, else `ratio` x the mesh's bounding-box
   * diagonal. */
  double
  supportRadius (double ratio) const
  {
    return search_radius_ > 0.0 ? search_radius_ : ratio * mesh_->boundingBoxDiagonal();
  }

  std::vector<pcl::Vertices> polygons_;
  mesh::MeshBuildSettings mesh_settings_;
  std::shared_ptr<const mesh::TriangleMesh> mesh_;
  const void* mesh_surface_ = nullptr; ///< surface the cached mesh was built from
  std::size_t invalid_count_ = 0;
};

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
