#pragma once

/** \file serial_kdtree.h
 * \brief A pcl::search::KdTree whose single-point queries open no OpenMP region.
 *
 * Why: FLANN (1.9, which PCL's KdTreeFLANN wraps) runs every query, even a single
 * point, inside `#pragma omp parallel num_threads(params.cores)`. In a program built
 * with OpenMP that region is entered, torn down and its team allocated once per query:
 * bench_registration's BM_NearestNeighbour (5,162 single queries in a bunny scan's
 * 1 mm cloud) takes 14.1 ms through pcl::search::KdTree and 1.18 ms through this tree
 * (issue #18). ICP, the surface and scene verification and the overlap measures ask
 * millions of single queries.
 *
 * SerialKdTree builds the same FLANN index as PCL's KdTreeFLANN (a single kd-tree,
 * leaf size 15, over x, y, z) and calls its per-point search directly, so results are
 * the ones pcl::search::KdTree returns; being a pcl::search::KdTree it plugs into
 * PCL's ICP (`setSearchMethodTarget`) and anything else that takes one. Queries are
 * const and may run concurrently. Only the 3-D position is used, whatever PointT's
 * other fields (setPointRepresentation has no effect), the search is exact
 * (setEpsilon has no effect), points with a non-finite coordinate are left out of the
 * index, and a non-finite query finds nothing.
 */

#include <pcl/search/kdtree.h>
#include <pcl/point_types.h>

#include <memory>
#include <vector>

namespace pcl_mchmm {
namespace search {

template <typename PointT>
class SerialKdTree : public pcl::search::KdTree<PointT> {
public:
  using Ptr = std::shared_ptr<SerialKdTree<PointT>>;
  using ConstPtr = std::shared_ptr<const SerialKdTree<PointT>>;
  using PointCloud = pcl::PointCloud<PointT>;
  using PointCloudConstPtr = typename PointCloud::ConstPtr;
  using pcl::search::KdTree<PointT>::nearestKSearch;
  using pcl::search::KdTree<PointT>::radiusSearch;

  /** \param[in] sorted  radius results sorted by distance (k-nearest results always
   * are); default true. */
  explicit SerialKdTree (bool sorted = true);
  ~SerialKdTree() override;

  /** \brief Indexes `cloud` (or only `indices` of it; a null cloud gives an empty
   * index). Results report indices into `cloud`. */
  void
  setInputCloud (const PointCloudConstPtr& cloud,
                 const pcl::IndicesConstPtr& indices = pcl::IndicesConstPtr()) override;

  /** \brief The k nearest indexed points, nearest first; returns how many (<= k). */
  int
  nearestKSearch (const PointT& point,
                  int k,
                  pcl::Indices& k_indices,
                  std::vector<float>& k_sqr_distances) const override;

  /** \brief The indexed points closer than `radius` (at most `max_nn` of them, the
   * nearest, when max_nn > 0); returns how many. */
  int
  radiusSearch (const PointT& point,
                double radius,
                pcl::Indices& k_indices,
                std::vector<float>& k_sqr_distances,
                unsigned int max_nn = 0) const override;

  /** \brief Number of indexed points. */
  std::size_t
  size () const;

private:
  struct Index;
  std::shared_ptr<const Index> index_;
};

extern template class SerialKdTree<pcl::PointXYZ>;
extern template class SerialKdTree<pcl::PointNormal>;

} // namespace search
} // namespace pcl_mchmm
