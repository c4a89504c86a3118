#pragma once

#include <pcl_mchmm/search/serial_kdtree.h>

#include <flann/algorithms/dist.h>
#include <flann/algorithms/kdtree_single_index.h>
#include <flann/util/result_set.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl_mchmm {
namespace search {

template <typename PointT>
struct SerialKdTree<PointT>::Index {
  using Tree = flann::KDTreeSingleIndex<flann::L2_Simple<float>>;
  std::vector<float> xyz;        ///< row-major, 3 per indexed point
  std::vector<pcl::index_t> ids; ///< row -> index into the input cloud
  std::unique_ptr<Tree> tree;
  flann::SearchParams params{-1, 0.0f, true}; ///< exact search (`sorted` unused)
};

template <typename PointT>
SerialKdTree<PointT>::SerialKdTree (bool sorted)
: pcl::search::KdTree<PointT> (sorted), index_ (std::make_shared<Index>())
{
  this->name_ = "SerialKdTree";
}

template <typename PointT>
SerialKdTree<PointT>::~SerialKdTree() = default;

template <typename PointT>
void
SerialKdTree<PointT>::setInputCloud (const PointCloudConstPtr& cloud,
                                     const pcl::IndicesConstPtr& indices)
{
  // The base class's own FLANN tree is not built (it would only double the memory):
  // every query of pcl::search::KdTree that reaches it is overridden here.
  this->input_ = cloud;
  this->indices_ = indices;
  auto index = std::make_shared<Index>();
  if (!cloud) {
    index_ = index;
    return;
  }
  const std::size_t n = indices ? indices->size() : cloud->size();
  index->xyz.reserve (3 * n);
  index->ids.reserve (n);
  for (std::size_t r = 0; r < n; ++r) {
    const pcl::index_t i = indices ? (*indices)[r] : static_cast<pcl::index_t> (r);
    if (i < 0 || static_cast<std::size_t> (i) >= cloud->size())
      continue;
    const PointT& p = (*cloud)[i];
    if (!std::isfinite (p.x) || !std::isfinite (p.y) || !std::isfinite (p.z))
      continue;
    index->xyz.insert (index->xyz.end(), {p.x, p.y, p.z});
    index->ids.push_back (i);
  }
  if (!index->ids.empty()) {
    // PCL's KdTreeFLANN: one kd-tree, leaf size 15.
    index->tree = std::make_unique<typename Index::Tree> (
        flann::Matrix<float> (index->xyz.data(), index->ids.size(), 3),
        flann::KDTreeSingleIndexParams (15));
    index->tree->buildIndex();
  }
  index_ = index;
}

template <typename PointT>
std::size_t
SerialKdTree<PointT>::size() const
{
  return index_->ids.size();
}

template <typename PointT>
int
SerialKdTree<PointT>::nearestKSearch (const PointT& point,
                                      int k,
                                      pcl::Indices& k_indices,
                                      std::vector<float>& k_sqr_distances) const
{
  k_indices.clear();
  k_sqr_distances.clear();
  const Index& index = *index_;
  if (!index.tree || k <= 0 || !std::isfinite (point.x) || !std::isfinite (point.y) ||
      !std::isfinite (point.z))
    return 0;
  const std::size_t want = std::min<std::size_t> (k, index.ids.size());
  flann::KNNSimpleResultSet<float> result (want);
  const float query[3] = {point.x, point.y, point.z};
  index.tree->findNeighbors (result, query, index.params);
  const std::size_t found = std::min (result.size(), want);
  std::vector<std::size_t> rows (found);
  k_sqr_distances.resize (found);
  result.copy (rows.data(), k_sqr_distances.data(), found, true);
  k_indices.resize (found);
  for (std::size_t m = 0; m < found; ++m)
    k_indices[m] = index.ids[rows[m]];
  return static_cast<int> (found);
}

template <typename PointT>
int
SerialKdTree<PointT>::radiusSearch (const PointT& point,
                                    double radius,
                                    pcl::Indices& k_indices,
                                    std::vector<float>& k_sqr_distances,
                                    unsigned int max_nn) const
{
  k_indices.clear();
  k_sqr_distances.clear();
  const Index& index = *index_;
  if (!index.tree || !(radius > 0.0) || !std::isfinite (point.x) ||
      !std::isfinite (point.y) || !std::isfinite (point.z))
    return 0;
  const float r2 = static_cast<float> (radius * radius);
  const float query[3] = {point.x, point.y, point.z};
  std::vector<std::size_t> rows;
  auto collect = [&] (auto& result) {
    index.tree->findNeighbors (result, query, index.params);
    const std::size_t found = result.size();
    rows.resize (found);
    k_sqr_distances.resize (found);
    if (found > 0)
      result.copy (rows.data(), k_sqr_distances.data(), found, this->sorted_results_);
  };
  if (max_nn > 0 && max_nn < index.ids.size()) {
    flann::KNNRadiusResultSet<float> result (r2, max_nn);
    collect (result);
  }
  else {
    flann::RadiusResultSet<float> result (r2);
    collect (result);
  }
  k_indices.resize (rows.size());
  for (std::size_t m = 0; m < rows.size(); ++m)
    k_indices[m] = index.ids[rows[m]];
  return static_cast<int> (rows.size());
}

} // namespace search
} // namespace pcl_mchmm
