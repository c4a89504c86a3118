// The ranking arithmetic of the TOSCA protocol (evaluation/ranking.h) against brute
// force and hand-computed truth.
#include <pcl_mchmm/evaluation/ranking.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace {

using namespace pcl_mchmm::evaluation;
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST (Ranking, TrueRanksCountTiesAgainstTheTruth)
{
  Eigen::MatrixXd cost (3, 3);
  // Row 0: truth best. Row 1: one tie with the truth (rank 2), one better (rank 3).
  // Row 2: all equal (rank 3: a constant descriptor ranks nothing first).
  cost << 0.1, 0.5, 0.9, //
      0.2, 0.4, 0.4,     //
      7.0, 7.0, 7.0;
  EXPECT_EQ (trueRanks (cost, {1, 1, 1}), (std::vector<int>{1, 3, 3}));
  // An invalid reference keypoint is skipped, the others keep their rows.
  EXPECT_EQ (trueRanks (cost, {1, 0, 1}), (std::vector<int>{1, 3}));
  // +inf everywhere is one big tie; NaN counts against the truth like a tie.
  Eigen::MatrixXd bad (2, 2);
  bad << kInf, kInf, std::nan (""), 1.0;
  EXPECT_EQ (trueRanks (bad, {1, 1}), (std::vector<int>{2, 2}));
}

TEST (Ranking, TrueRanksMatchBruteForceSorting)
{
  std::mt19937 rng (5);
  std::uniform_int_distribution<int> level (0, 4); // few levels: many ties
  const int n = 12;
  Eigen::MatrixXd cost (n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      cost (i, j) = level (rng);
  const std::vector<int> ranks = trueRanks (cost, std::vector<char> (n, 1));
  ASSERT_EQ (ranks.size(), static_cast<std::size_t> (n));
  for (int i = 0; i < n; ++i) {
    // Sort the row with the truth placed after every equal cost: its 1-based position.
    std::vector<std::pair<double, int>> row;
    for (int j = 0; j < n; ++j)
      row.emplace_back (cost (i, j), j == i ? 1 : 0);
    std::sort (row.begin(), row.end());
    const auto it = std::find_if (
        row.begin(), row.end(), [] (const auto& e) { return e.second == 1; });
    EXPECT_EQ (ranks[i], 1 + static_cast<int> (it - row.begin())) << "row " << i;
  }
}

TEST (Ranking, PrecisionCurveIsTheFractionWithinP)
{
  const std::vector<double> curve = precisionCurve ({1, 3, 3, 5}, 6);
  const std::vector<double> expected = {0.25, 0.25, 0.75, 0.75, 1.0, 1.0};
  ASSERT_EQ (curve.size(), expected.size());
  for (std::size_t p = 0; p < curve.size(); ++p)
    EXPECT_DOUBLE_EQ (curve[p], expected[p]) << "P = " << p + 1;
  EXPECT_EQ (precisionCurve ({}, 3), (std::vector<double>{0.0, 0.0, 0.0}));
}

TEST (Ranking, MeanOfSmallestIgnoresNonFiniteEntries)
{
  EXPECT_DOUBLE_EQ (meanOfSmallest ({4.0, kInf, 1.0, 3.0, std::nan ("")}, 2), 2.0);
  EXPECT_DOUBLE_EQ (meanOfSmallest ({5.0, kInf}, 3), 5.0); // fewer than k finite
  EXPECT_DOUBLE_EQ (meanOfSmallest ({kInf, -kInf}, 2), 0.0);
}

TEST (Ranking, CslsCostMatchesTheDirectFormula)
{
  std::mt19937 rng (11);
  std::uniform_real_distribution<double> u (0.0, 10.0);
  const int rows = 5, cols = 7, k = 3;
  Eigen::MatrixXd cost (rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j)
      cost (i, j) = u (rng);
  cost (2, 4) = kInf; // an invalid pair stays +inf and is left out of the means
  const Eigen::MatrixXd out = cslsCost (cost, k);
  auto meanK = [&] (std::vector<double> v) {
    v.erase (std::remove (v.begin(), v.end(), kInf), v.end());
    std::sort (v.begin(), v.end());
    return (v[0] + v[1] + v[2]) / 3.0;
  };
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      std::vector<double> row, col;
      for (int c = 0; c < cols; ++c)
        row.push_back (cost (i, c));
      for (int r = 0; r < rows; ++r)
        col.push_back (cost (r, j));
      const double expected = 2.0 * cost (i, j) - meanK (row) - meanK (col);
      if (std::isinf (cost (i, j)))
        EXPECT_TRUE (std::isinf (out (i, j)));
      else
        EXPECT_NEAR (out (i, j), expected, 1e-12) << i << ", " << j;
    }
}

TEST (Ranking, CslsDemotesAHub)
{
  // Test keypoint 2 is close to every reference (a hub): it wins row 0 and row 1 on
  // raw cost, and loses both after CSLS with k = 2.
  Eigen::MatrixXd cost (3, 3);
  cost << 1.0, 3.0, 0.9, //
      3.0, 1.0, 0.9,     //
      3.0, 3.0, 1.0;
  EXPECT_EQ (trueRanks (cost, {1, 1, 1}), (std::vector<int>{2, 2, 1}));
  EXPECT_EQ (trueRanks (cslsCost (cost, 2), {1, 1, 1}), (std::vector<int>{1, 1, 1}));
}

TEST (Ranking, MirrorTwinsOnASymmetricGrid)
{
  // Grid plane over [-1, 1]^2, 4 cells: vertices at x, y in {-1, -0.5, 0, 0.5, 1},
  // symmetric in x about the box centre x = 0.
  const pcl_mchmm::mesh::TriangleMesh grid = pcl_mchmm::mesh::makeGridPlane (1.0, 4);
  auto vertexAt = [&] (double x, double y) {
    for (int v = 0; v < grid.numVertices(); ++v)
      if ((grid.vertex (v) - Eigen::Vector3d (x, y, 0.0)).norm() < 1e-9)
        return v;
    return -1;
  };
  const std::vector<int> keypoints = {vertexAt (-1.0, 0.5),
                                      vertexAt (1.0, 0.5),
                                      vertexAt (0.0, 0.0),
                                      vertexAt (0.5, -1.0),
                                      vertexAt (-0.5, -0.5)};
  for (int k : keypoints)
    ASSERT_GE (k, 0);
  // d_K = 1: twins must lie within 0.25. Keypoint 2 sits on the mirror plane (its own
  // image is excluded, the nearest other keypoint is 0.7 away); keypoint 3's image
  // (-0.5, -1) is 0.5 from keypoint 4: too far.
  EXPECT_EQ (mirrorTwins (grid, keypoints, 1.0), (std::vector<int>{1, 0, -1, -1, -1}));
  // With d_K = 2.1 the acceptance radius is 0.525: keypoint 3 and 4 pair up, and the
  // centre keypoint finds (-0.5, -0.5) at 0.707 still too far.
  EXPECT_EQ (mirrorTwins (grid, keypoints, 2.1), (std::vector<int>{1, 0, -1, 4, 3}));
}

TEST (Ranking, Rank1MissesLandOnTheFirstBestCompetitor)
{
  Eigen::MatrixXd cost (4, 4);
  cost << 0.0, 1.0, 2.0, 3.0, // rank 1
      0.5, 1.0, 0.5, 2.0,     // miss: ties 0 and 2 at 0.5, the first (0) is "best"
      1.0, 1.0, 1.0, 1.0,     // miss by tie: lands on 0
      2.0, 2.0, 0.1, 0.2;     // miss: lands on 2
  const std::vector<int> twins = {-1, 0, 3, 2};
  const Rank1Misses all = countRank1Misses (cost, {1, 1, 1, 1}, twins);
  EXPECT_EQ (all.misses, 3);
  EXPECT_EQ (all.to_mirror_twin, 2); // rows 1 and 3
  // Agrees with P@1 of trueRanks, and invalid rows are skipped.
  const std::vector<int> ranks = trueRanks (cost, {1, 1, 1, 1});
  EXPECT_EQ (std::count_if (ranks.begin(), ranks.end(), [] (int r) { return r > 1; }),
             all.misses);
  const Rank1Misses some = countRank1Misses (cost, {1, 0, 1, 1}, twins);
  EXPECT_EQ (some.misses, 2);
  EXPECT_EQ (some.to_mirror_twin, 1);
}

} // namespace
