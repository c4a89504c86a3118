#include <pcl_mchmm/evaluation/ranking.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl_mchmm {
namespace evaluation {

std::vector<int>
trueRanks (const Eigen::MatrixXd& cost, const std::vector<char>& ref_valid)
{
  std::vector<int> ranks;
  for (Eigen::Index i = 0; i < cost.rows(); ++i) {
    if (!ref_valid[i])
      continue;
    const double truth = cost (i, i);
    int rank = 1;
    for (Eigen::Index j = 0; j < cost.cols(); ++j)
      if (j != i && !(cost (i, j) > truth))
        ++rank;
    ranks.push_back (rank);
  }
  return ranks;
}

std::vector<double>
precisionCurve (const std::vector<int>& ranks, int length)
{
  std::vector<double> curve (length, 0.0);
  for (int p = 1; p <= length; ++p) {
    int hits = 0;
    for (int r : ranks)
      hits += r <= p;
    curve[p - 1] = ranks.empty() ? 0.0 : static_cast<double> (hits) / ranks.size();
  }
  return curve;
}

double
meanOfSmallest (std::vector<double> values, int k)
{
  values.erase (std::remove_if (values.begin(),
                                values.end(),
                                [] (double v) { return !std::isfinite (v); }),
                values.end());
  if (values.empty())
    return 0.0;
  const std::size_t n = std::min<std::size_t> (k, values.size());
  std::partial_sort (values.begin(), values.begin() + n, values.end());
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    sum += values[i];
  return sum / static_cast<double> (n);
}

Eigen::MatrixXd
cslsCost (const Eigen::MatrixXd& cost, int k)
{
  const Eigen::Index rows = cost.rows(), cols = cost.cols();
  Eigen::VectorXd r (rows), c (cols);
  std::vector<double> buffer;
  for (Eigen::Index i = 0; i < rows; ++i) {
    buffer.clear();
    for (Eigen::Index j = 0; j < cols; ++j)
      buffer.push_back (cost (i, j));
    r[i] = meanOfSmallest (buffer, k);
  }
  for (Eigen::Index j = 0; j < cols; ++j) {
    buffer.clear();
    for (Eigen::Index i = 0; i < rows; ++i)
      buffer.push_back (cost (i, j));
    c[j] = meanOfSmallest (buffer, k);
  }
  Eigen::MatrixXd out (rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index j = 0; j < cols; ++j)
      out (i, j) = 2.0 * cost (i, j) - r[i] - c[j];
  return out;
}

std::vector<int>
mirrorTwins (const mesh::TriangleMesh& mesh,
             const std::vector<int>& keypoints,
             double d_k)
{
  const double centre_x = mesh.boundingBox().center().x();
  std::vector<int> twin (keypoints.size(), -1);
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    Eigen::Vector3d mirrored = mesh.vertex (keypoints[i]);
    mirrored.x() = 2.0 * centre_x - mirrored.x();
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < keypoints.size(); ++j) {
      const double d = (mesh.vertex (keypoints[j]) - mirrored).norm();
      if (j != i && d < best) {
        best = d;
        twin[i] = static_cast<int> (j);
      }
    }
    if (!(best <= 0.25 * d_k))
      twin[i] = -1;
  }
  return twin;
}

Rank1Misses
countRank1Misses (const Eigen::MatrixXd& cost,
                  const std::vector<char>& ref_valid,
                  const std::vector<int>& twins)
{
  Rank1Misses out;
  for (Eigen::Index i = 0; i < cost.rows(); ++i) {
    if (!ref_valid[i])
      continue;
    // The miss "lands" on the first best-cost test keypoint other than the truth.
    Eigen::Index best = -1;
    for (Eigen::Index j = 0; j < cost.cols(); ++j)
      if (j != i && (best < 0 || cost (i, j) < cost (i, best)))
        best = j;
    if (best < 0 || cost (i, best) > cost (i, i))
      continue; // rank 1
    ++out.misses;
    if (twins[i] == best)
      ++out.to_mirror_twin;
  }
  return out;
}

} // namespace evaluation
} // namespace pcl_mchmm
