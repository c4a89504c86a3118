// search::SerialKdTree against brute force and against PCL's pcl::search::KdTree on
// the same cloud: k-nearest and radius queries (bounded and not), index subsets,
// non-finite points and queries, empty clouds.

#include <pcl_mchmm/search/serial_kdtree.h>

#include <pcl/search/kdtree.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

using pcl_mchmm::search::SerialKdTree;

namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr
randomCloud (int n, unsigned seed)
{
  std::mt19937 rng (seed);
  std::uniform_real_distribution<float> u (-1.0f, 1.0f);
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (int i = 0; i < n; ++i)
    cloud->push_back (pcl::PointXYZ (u (rng), u (rng), 0.2f * u (rng)));
  return cloud;
}

float
sq (const pcl::PointXYZ& a, const pcl::PointXYZ& b)
{
  return (a.getVector3fMap() - b.getVector3fMap()).squaredNorm();
}

} // namespace

TEST (SerialKdTree, MatchesBruteForceAndPclTree)
{
  const auto cloud = randomCloud (2000, 1);
  const auto queries = randomCloud (200, 2);
  SerialKdTree<pcl::PointXYZ> tree;
  tree.setInputCloud (cloud);
  ASSERT_EQ (tree.size(), cloud->size());
  pcl::search::KdTree<pcl::PointXYZ> pcl_tree;
  pcl_tree.setInputCloud (cloud);
  pcl::Indices idx, pidx;
  std::vector<float> d2, pd2;
  for (const auto& q : *queries) {
    // Brute force: the squared distances in order.
    std::vector<float> all;
    for (const auto& p : *cloud)
      all.push_back (sq (p, q));
    std::sort (all.begin(), all.end());
    for (int k : {1, 7}) {
      ASSERT_EQ (tree.nearestKSearch (q, k, idx, d2), k);
      for (int m = 0; m < k; ++m) {
        EXPECT_FLOAT_EQ (d2[m], all[m]);
        EXPECT_FLOAT_EQ (d2[m], sq ((*cloud)[idx[m]], q));
      }
      pcl_tree.nearestKSearch (q, k, pidx, pd2);
      EXPECT_EQ (idx, pidx);
    }
    const double r = 0.1;
    const auto inside =
        std::lower_bound (all.begin(), all.end(), static_cast<float> (r * r)) -
        all.begin();
    ASSERT_EQ (tree.radiusSearch (q, r, idx, d2), inside);
    EXPECT_TRUE (std::is_sorted (d2.begin(), d2.end()));
    for (std::size_t m = 0; m < idx.size(); ++m)
      EXPECT_LT (sq ((*cloud)[idx[m]], q), r * r);
    pcl_tree.radiusSearch (q, r, pidx, pd2);
    EXPECT_EQ (d2, pd2);
    // Bounded: the nearest max_nn of them.
    const int bounded = tree.radiusSearch (q, r, idx, d2, 1);
    EXPECT_EQ (bounded, std::min<long> (1, inside));
    if (bounded == 1) {
      EXPECT_FLOAT_EQ (d2[0], all[0]);
    }
  }
}

TEST (SerialKdTree, IndicesNonFinitePointsAndEmptyInput)
{
  auto cloud = randomCloud (500, 3);
  (*cloud)[10].x = std::numeric_limits<float>::quiet_NaN();
  (*cloud)[11].z = std::numeric_limits<float>::infinity();
  auto indices = pcl::make_shared<pcl::Indices>();
  for (int i = 0; i < 500; i += 2)
    indices->push_back (i);
  indices->push_back (1000); // out of range: ignored
  SerialKdTree<pcl::PointXYZ> tree;
  tree.setInputCloud (cloud, indices);
  EXPECT_EQ (tree.size(), 249u); // 250 even indices, the NaN one left out
  pcl::Indices idx;
  std::vector<float> d2;
  const auto queries = randomCloud (50, 4);
  for (const auto& q : *queries) {
    ASSERT_EQ (tree.nearestKSearch (q, 3, idx, d2), 3);
    for (const int i : idx) {
      EXPECT_EQ (i % 2, 0); // reported in the cloud's numbering
      EXPECT_NE (i, 10);
    }
  }
  // Asking for more neighbours than there are points returns them all.
  EXPECT_EQ (tree.nearestKSearch ((*cloud)[0], 1000, idx, d2), 249);
  EXPECT_EQ (tree.radiusSearch ((*cloud)[0], 10.0, idx, d2, 1000), 249);
  // A non-finite query, k <= 0, a radius <= 0 find nothing.
  pcl::PointXYZ bad (std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f);
  EXPECT_EQ (tree.nearestKSearch (bad, 1, idx, d2), 0);
  EXPECT_TRUE (idx.empty());
  EXPECT_EQ (tree.nearestKSearch ((*cloud)[0], 0, idx, d2), 0);
  EXPECT_EQ (tree.radiusSearch ((*cloud)[0], 0.0, idx, d2), 0);
  // Empty and null clouds: an empty index.
  SerialKdTree<pcl::PointXYZ> empty;
  empty.setInputCloud (pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>());
  EXPECT_EQ (empty.nearestKSearch ((*cloud)[0], 1, idx, d2), 0);
  empty.setInputCloud (nullptr);
  EXPECT_EQ (empty.radiusSearch ((*cloud)[0], 1.0, idx, d2), 0);
}
