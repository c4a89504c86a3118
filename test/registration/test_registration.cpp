// Tests of the registration area: optimal assignment (vs brute force), the one-to-one
// assignment rejector, Kabsch, and the rigid RANSAC rejector (exact recovery, noise,
// crop, failure on no overlap).

#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/registration/assignment.h>
#include <pcl_mchmm/registration/correspondence_rejection_one_to_one_assignment.h>
#include <pcl_mchmm/registration/correspondence_rejection_rigid_ransac.h>

#include <pcl/conversions.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

using namespace pcl_mchmm;
using namespace pcl_mchmm::registration;

namespace {

const double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------------------
// Brute force over every partial one-to-one matching.

struct BruteBest {
  double value = kInf; // with dummies: the objective; without: the cost of the best
                       // max-count matching
  int count = -1;      // without dummies: number of finite pairs
};

void
bruteRecurse (const Eigen::MatrixXd& C,
              int row,
              std::vector<char>& used,
              int count,
              double sum,
              bool dummies,
              double c0,
              BruteBest& best)
{
  const int M = static_cast<int> (C.rows()), N = static_cast<int> (C.cols());
  if (row == M) {
    if (dummies) {
      const double value = sum + 0.5 * c0 * (M + N - 2 * count);
      if (value < best.value)
        best.value = value;
    }
    else if (count > best.count || (count == best.count && sum < best.value)) {
      best.count = count;
      best.value = sum;
    }
    return;
  }
  bruteRecurse (C, row + 1, used, count, sum, dummies, c0, best); // row unmatched
  for (int j = 0; j < N; ++j) {
    if (used[j] || !std::isfinite (C (row, j)))
      continue;
    used[j] = 1;
    bruteRecurse (C, row + 1, used, count + 1, sum + C (row, j), dummies, c0, best);
    used[j] = 0;
  }
}

BruteBest
bruteForce (const Eigen::MatrixXd& C, double quantile)
{
  BruteBest best;
  std::vector<char> used (C.cols(), 0);
  const bool dummies = quantile >= 0.0;
  const double c0 = dummies ? assignmentDummyCost (C, quantile) : 0.0;
  bruteRecurse (C, 0, used, 0, 0.0, dummies, c0, best);
  return best;
}

/// Checks that row_to_col is one-to-one and avoids +inf; returns (count, sum of matched
/// costs).
std::pair<int, double>
checkMatching (const Eigen::MatrixXd& C, const std::vector<int>& row_to_col)
{
  EXPECT_EQ (row_to_col.size(), static_cast<std::size_t> (C.rows()));
  std::vector<char> used (C.cols(), 0);
  int count = 0;
  double sum = 0.0;
  for (int i = 0; i < C.rows(); ++i) {
    const int j = row_to_col[i];
    if (j < 0)
      continue;
    EXPECT_LT (j, C.cols());
    EXPECT_FALSE (used[j]) << "column " << j << " used twice";
    used[j] = 1;
    EXPECT_TRUE (std::isfinite (C (i, j)));
    ++count;
    sum += C (i, j);
  }
  return {count, sum};
}

Eigen::MatrixXd
randomCost (mesh::SplitMix64& rng, int M, int N, double inf_fraction, bool negative)
{
  Eigen::MatrixXd C (M, N);
  for (int i = 0; i < M; ++i)
    for (int j = 0; j < N; ++j) {
      // Coarse values (multiples of 1/8) also create ties.
      double c =
          rng.uniform() < 0.3 ? std::floor (8.0 * rng.uniform()) / 8.0 : rng.uniform();
      if (negative)
        c = 2.0 * c - 1.0;
      C (i, j) = rng.uniform() < inf_fraction ? kInf : c;
    }
  return C;
}

} // namespace

// === Assignment
// ======================================================================================

TEST (Assignment, DummyCostIsTheQuantileOfFiniteCosts)
{
  Eigen::MatrixXd C (2, 3);
  C << 4.0, 1.0, kInf, 3.0, 2.0, kInf;
  EXPECT_DOUBLE_EQ (assignmentDummyCost (C, 0.5), 2.5);
  EXPECT_DOUBLE_EQ (assignmentDummyCost (C, 0.0), 1.0);
  EXPECT_DOUBLE_EQ (assignmentDummyCost (C, 1.0), 4.0);
  EXPECT_DOUBLE_EQ (assignmentDummyCost (C, 1.0 / 3.0), 2.0);
  EXPECT_TRUE (std::isnan (assignmentDummyCost (C, 1.5)));
  EXPECT_EQ (assignmentDummyCost (Eigen::MatrixXd::Constant (2, 2, kInf), 0.5), kInf);
}

TEST (Assignment, MatchesBruteForceWithDummies)
{
  mesh::SplitMix64 rng (11);
  const double quantiles[] = {0.5, 0.1, 0.9, 0.0, 1.0};
  int cases = 0, with_unmatched = 0;
  for (int M = 1; M <= 7; ++M)
    for (int N = 1; N <= 7; ++N)
      for (int rep = 0; rep < 6; ++rep) {
        const double q = quantiles[rep % 5];
        const Eigen::MatrixXd C =
            randomCost (rng, M, N, rep >= 3 ? 0.25 : 0.0, rep % 2 == 1);
        AssignmentSettings settings;
        settings.dummy_quantile = q;
        std::vector<int> r2c;
        double total = 0.0;
        ASSERT_TRUE (solveAssignment (C, r2c, &total, settings));
        const auto [count, sum] = checkMatching (C, r2c);
        const double c0 = assignmentDummyCost (C, q);
        for (int i = 0; i < M; ++i) {
          if (r2c[i] >= 0) {
            EXPECT_LE (C (i, r2c[i]), c0);
          }
        }
        const BruteBest best = bruteForce (C, q);
        if (std::isfinite (c0)) {
          EXPECT_NEAR (total, sum + 0.5 * c0 * (M + N - 2 * count), 1e-12);
          EXPECT_NEAR (total, best.value, 1e-9)
              << M << "x" << N << " q=" << q << " rep " << rep;
        }
        ++cases;
        with_unmatched += count < std::min (M, N);
      }
  EXPECT_EQ (cases, 7 * 7 * 6);
  EXPECT_GT (with_unmatched, 50); // the dummies really are exercised
}

TEST (Assignment, MatchesBruteForceWithoutDummies)
{
  mesh::SplitMix64 rng (12);
  for (int M = 1; M <= 7; ++M)
    for (int N = 1; N <= 7; ++N)
      for (int rep = 0; rep < 5; ++rep) {
        const Eigen::MatrixXd C =
            randomCost (rng, M, N, rep >= 2 ? 0.35 : 0.0, rep % 2 == 0);
        AssignmentSettings settings;
        settings.dummy_quantile = -1.0;
        std::vector<int> r2c;
        double total = 0.0;
        ASSERT_TRUE (solveAssignment (C, r2c, &total, settings));
        const auto [count, sum] = checkMatching (C, r2c);
        const BruteBest best = bruteForce (C, -1.0);
        EXPECT_EQ (count, best.count) << M << "x" << N << " rep " << rep;
        EXPECT_NEAR (sum, best.value, 1e-9);
        EXPECT_NEAR (total, sum, 1e-12);
        if (rep < 2) { // nothing forbidden: min(M, N) pairs
          EXPECT_EQ (count, std::min (M, N));
        }
      }
}

TEST (Assignment, RowAboveDummyCostStaysUnmatched)
{
  // c_0 = median of the 16 costs = 3; row 3 costs 5..8, all above it. Column 3 stays
  // free, so without dummies row 3 would take it (cost 5); with dummies the pair is not
  // worth c_0.
  Eigen::MatrixXd C (4, 4);
  C << 1, 2, 3, 9, //
      2, 1, 3, 9,  //
      3, 2, 1, 9,  //
      6, 7, 8, 5;
  const double c0 = assignmentDummyCost (C, 0.5);
  ASSERT_DOUBLE_EQ (c0, 3.0);
  ASSERT_GT (C.row (3).minCoeff(), c0);
  std::vector<int> r2c;
  double total = 0.0;
  ASSERT_TRUE (solveAssignment (C, r2c, &total));
  EXPECT_EQ (r2c, (std::vector<int>{0, 1, 2, -1}));
  EXPECT_NEAR (total, 3.0 + 0.5 * c0 * (4 + 4 - 6), 1e-12);

  // Without dummies every row gets a column.
  AssignmentSettings none;
  none.dummy_quantile = -1.0;
  ASSERT_TRUE (solveAssignment (C, r2c, &total, none));
  EXPECT_EQ (r2c, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_DOUBLE_EQ (total, 8.0);

  // The charge is c_0 per pair, not 2 c_0: here c_0 = 1, and (0,0) alone (0 + 2 * c_0 /
  // 2 = 1) beats (0,1) + (1,0) (= 2) and the full diagonal (= 10).
  Eigen::MatrixXd D (2, 2);
  D << 0.0, 1.0, 1.0, 10.0;
  ASSERT_TRUE (solveAssignment (D, r2c, &total));
  EXPECT_EQ (r2c, (std::vector<int>{0, -1}));
  EXPECT_DOUBLE_EQ (total, 1.0);
}

TEST (Assignment, RectangularKnownAnswer)
{
  Eigen::MatrixXd C (2, 5);
  C << 7, 3, 9, 1, 8, //
      2, 6, 9, 1.5, 4;
  AssignmentSettings none;
  none.dummy_quantile = -1.0;
  std::vector<int> r2c;
  double total = 0.0;
  ASSERT_TRUE (solveAssignment (C, r2c, &total, none));
  EXPECT_EQ (r2c, (std::vector<int>{3, 0}));
  EXPECT_DOUBLE_EQ (total, 3.0);
  // Transposed: 5 rows, 2 columns.
  const Eigen::MatrixXd Ct = C.transpose();
  ASSERT_TRUE (solveAssignment (Ct, r2c, &total, none));
  EXPECT_EQ (r2c, (std::vector<int>{1, -1, -1, 0, -1}));
  EXPECT_DOUBLE_EQ (total, 3.0);
}

TEST (Assignment, InfiniteEntriesAreForbidden)
{
  Eigen::MatrixXd C (3, 3);
  C << kInf, 1.0, kInf, //
      kInf, 2.0, kInf,  //
      0.5, kInf, kInf;
  AssignmentSettings none;
  none.dummy_quantile = -1.0;
  std::vector<int> r2c;
  double total = 0.0;
  ASSERT_TRUE (solveAssignment (C, r2c, &total, none));
  EXPECT_EQ (r2c,
             (std::vector<int>{
                 1, -1, 0})); // column 2 is fully forbidden, rows 0/1 compete for 1
  EXPECT_DOUBLE_EQ (total, 1.5);

  ASSERT_TRUE (solveAssignment (Eigen::MatrixXd::Constant (3, 2, kInf), r2c, &total));
  EXPECT_EQ (r2c, (std::vector<int>{-1, -1, -1}));
  EXPECT_EQ (total, 0.0);
  ASSERT_TRUE (solveAssignment (Eigen::MatrixXd (0, 4), r2c, &total));
  EXPECT_TRUE (r2c.empty());
}

TEST (Assignment, InvalidInputFails)
{
  Eigen::MatrixXd C = Eigen::MatrixXd::Ones (3, 3);
  std::vector<int> r2c;
  double total = 0.0;
  std::string error;
  C (1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE (solveAssignment (C, r2c, &total, AssignmentSettings(), &error));
  EXPECT_NE (error.find ("NaN"), std::string::npos);
  EXPECT_EQ (r2c, (std::vector<int>{-1, -1, -1}));
  EXPECT_TRUE (std::isnan (total));
  C (1, 2) = -kInf;
  EXPECT_FALSE (solveAssignment (C, r2c, &total));
  C (1, 2) = 1.0;
  AssignmentSettings bad;
  bad.dummy_quantile = 1.5;
  EXPECT_FALSE (solveAssignment (C, r2c, &total, bad, &error));
}

TEST (Assignment, LargerRandomIsConsistentWithPermutationBruteForce)
{
  // 9 x 9 without dummies: all 362,880 permutations.
  mesh::SplitMix64 rng (5);
  Eigen::MatrixXd C = randomCost (rng, 9, 9, 0.0, false);
  std::vector<int> perm (9);
  std::iota (perm.begin(), perm.end(), 0);
  double best = kInf;
  do {
    double s = 0.0;
    for (int i = 0; i < 9; ++i)
      s += C (i, perm[i]);
    best = std::min (best, s);
  }
  while (std::next_permutation (perm.begin(), perm.end()));
  AssignmentSettings none;
  none.dummy_quantile = -1.0;
  std::vector<int> r2c;
  double total = 0.0;
  ASSERT_TRUE (solveAssignment (C, r2c, &total, none));
  EXPECT_NEAR (total, best, 1e-12);
}

TEST (Assignment, SparseDummySolverMatchesADenseReformulation)
{
  // Larger sparse matrices (the recognition case: a few finite candidates per column)
  // against an independent route: each row gets a private zero-cost "unmatched" column
  // and real entries become cost - c_0 (forbidden when >= c_0); the dense solver
  // without dummies then matches every row, and its cost is the dummy objective minus
  // the constant c_0 (M + N) / 2.
  mesh::SplitMix64 rng (21);
  for (int rep = 0; rep < 12; ++rep) {
    const int M = 20 + 7 * rep, N = 15 + 5 * (rep % 5);
    const Eigen::MatrixXd C = randomCost (rng, M, N, 0.6 + 0.03 * rep, rep % 2 == 1);
    const double q = 0.2 + 0.05 * rep;
    AssignmentSettings settings;
    settings.dummy_quantile = q;
    std::vector<int> r2c;
    double total = 0.0;
    ASSERT_TRUE (solveAssignment (C, r2c, &total, settings));
    checkMatching (C, r2c);
    const double c0 = assignmentDummyCost (C, q);
    // Sparse enough for solveAssignment's sparse solver (< K^2 / 8 pairs below c_0).
    const int K = std::max (M, N);
    ASSERT_LT (8 * (C.array() < c0).count(), K * K) << "rep " << rep;
    Eigen::MatrixXd augmented = Eigen::MatrixXd::Constant (M, N + M, kInf);
    for (int i = 0; i < M; ++i) {
      for (int j = 0; j < N; ++j)
        if (C (i, j) < c0)
          augmented (i, j) = C (i, j) - c0;
      augmented (i, N + i) = 0.0;
    }
    AssignmentSettings none;
    none.dummy_quantile = -1.0;
    std::vector<int> ref;
    double ref_total = 0.0;
    ASSERT_TRUE (solveAssignment (augmented, ref, &ref_total, none));
    EXPECT_NEAR (total, ref_total + 0.5 * c0 * (M + N), 1e-9) << M << "x" << N;
  }
}

TEST (Assignment, SmallSquareMatchesPermutationBruteForce)
{
  mesh::SplitMix64 rng (22);
  for (int K = 1; K <= 7; ++K)
    for (int rep = 0; rep < 10; ++rep) {
      const Eigen::Matrix<double, -1, -1, Eigen::RowMajor> C =
          randomCost (rng, K, K, 0.0, rep % 2 == 1);
      std::vector<int> perm (K), phi (K, -1);
      std::iota (perm.begin(), perm.end(), 0);
      double best = kInf;
      do {
        double s = 0.0;
        for (int i = 0; i < K; ++i)
          s += C (i, perm[i]);
        best = std::min (best, s);
      }
      while (std::next_permutation (perm.begin(), perm.end()));
      ASSERT_TRUE (solveSmallAssignment (C.data(), K, phi.data()));
      std::vector<int> sorted = phi;
      std::sort (sorted.begin(), sorted.end());
      std::iota (perm.begin(), perm.end(), 0);
      EXPECT_EQ (sorted, perm); // a permutation
      double s = 0.0;
      for (int i = 0; i < K; ++i)
        s += C (i, phi[i]);
      EXPECT_NEAR (s, best, 1e-12) << "K = " << K;
    }
  int phi[1] = {7};
  EXPECT_FALSE (solveSmallAssignment (nullptr, 0, phi));
  EXPECT_FALSE (solveSmallAssignment (nullptr, kMaxSmallAssignment + 1, phi));
  EXPECT_EQ (phi[0], 7);
}

// === One-to-one assignment rejector
// ==================================================================

TEST (OneToOneAssignmentRejector, RecoversThePermutationFromManyToManyCandidates)
{
  // 8 sources -> 8 targets by a known permutation at low cost; every source also has 3
  // distractors, some cheaper than the true pair individually (greedy would fail) but
  // not jointly.
  const std::vector<int> perm = {3, 0, 6, 1, 7, 2, 5, 4};
  pcl::Correspondences in;
  mesh::SplitMix64 rng (3);
  for (int i = 0; i < 8; ++i) {
    in.emplace_back (i, perm[i], static_cast<float> (1.0 + 0.1 * i));
    for (int d = 1; d <= 3; ++d)
      in.emplace_back (i, perm[(i + d) % 8], static_cast<float> (2.0 + rng.uniform()));
  }
  // Source 0's true target 3 is also wanted by source 7 at a lower cost than source
  // 0's... (1.0 vs 0.9)
  in.emplace_back (7, 3, 0.9f);
  in.emplace_back (2, 6, 5.0f); // duplicate pair: keeps 1.2
  in.emplace_back (1, 1, std::numeric_limits<float>::quiet_NaN()); // ignored
  CorrespondenceRejectorOneToOneAssignment rejector;
  rejector.setDummyQuantile (0.9);
  pcl::Correspondences out;
  rejector.getRemainingCorrespondences (in, out);
  ASSERT_EQ (out.size(), 8u);
  for (std::size_t k = 1; k < out.size(); ++k)
    EXPECT_LE (out[k - 1].distance, out[k].distance); // sorted by cost ascending
  for (const auto& c : out)
    EXPECT_EQ (c.index_match, perm[c.index_query]) << "source " << c.index_query;
  for (const auto& c : out) {
    if (c.index_query == 2) {
      EXPECT_FLOAT_EQ (c.distance, 1.2f);
    }
  }
  EXPECT_TRUE (std::isfinite (rejector.getDummyCost()));

  // Same through the PCL base-class path.
  rejector.setInputCorrespondences (pcl::make_shared<pcl::Correspondences> (in));
  pcl::Correspondences out2;
  rejector.getCorrespondences (out2);
  ASSERT_EQ (out2.size(), out.size());
  for (std::size_t k = 0; k < out.size(); ++k)
    EXPECT_EQ (out2[k].index_query, out[k].index_query);
}

TEST (OneToOneAssignmentRejector, AgreesWithSolveAssignmentAndDropsExpensivePairs)
{
  mesh::SplitMix64 rng (21);
  const int M = 12, N = 10;
  Eigen::MatrixXd C = randomCost (rng, M, N, 0.3, false);
  pcl::Correspondences in;
  for (int i = 0; i < M; ++i)
    for (int j = 0; j < N; ++j)
      if (std::isfinite (C (i, j)))
        in.emplace_back (
            10 * i, 100 + j, static_cast<float> (C (i, j))); // sparse index ranges
  // The rejector works in float (Correspondence::distance); compare on the same
  // float-rounded costs.
  for (int i = 0; i < M; ++i)
    for (int j = 0; j < N; ++j)
      if (std::isfinite (C (i, j)))
        C (i, j) = static_cast<float> (C (i, j));
  CorrespondenceRejectorOneToOneAssignment rejector;
  rejector.setDummyQuantile (0.2);
  pcl::Correspondences out;
  rejector.getRemainingCorrespondences (in, out);
  std::vector<int> r2c;
  double total = 0.0;
  AssignmentSettings settings;
  settings.dummy_quantile = 0.2;
  ASSERT_TRUE (solveAssignment (C, r2c, &total, settings));
  EXPECT_NEAR (rejector.getTotalCost(), total, 1e-12);
  const double c0 = assignmentDummyCost (C, 0.2);
  EXPECT_NEAR (rejector.getDummyCost(), c0, 1e-12);
  int matched = 0;
  for (int i = 0; i < M; ++i)
    matched += r2c[i] >= 0;
  EXPECT_EQ (out.size(), static_cast<std::size_t> (matched));
  EXPECT_LT (matched, std::min (M, N)); // the dummies removed some
  for (const auto& c : out)
    EXPECT_LE (c.distance, c0);

  // Invalid quantile: empty output.
  rejector.setDummyQuantile (2.0);
  rejector.getRemainingCorrespondences (in, out);
  EXPECT_TRUE (out.empty());
}

// === Kabsch
// ==========================================================================================

namespace {

Eigen::Matrix4d
groundTruthMotion ()
{
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd (0.7, Eigen::Vector3d (1.0, 2.0, 3.0).normalized())
          .toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Vector3d (0.3, -0.2, 0.5);
  return T;
}

double
rotationErrorRad (const Eigen::Matrix4d& a, const Eigen::Matrix4d& b)
{
  const Eigen::Matrix3d dR =
      a.topLeftCorner<3, 3>().transpose() * b.topLeftCorner<3, 3>();
  return std::acos (std::clamp ((dR.trace() - 1.0) / 2.0, -1.0, 1.0));
}

void
expectProperRotation (const Eigen::Matrix3d& R)
{
  EXPECT_NEAR (R.determinant(), 1.0, 1e-9);
  EXPECT_LT ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-9);
}

} // namespace

TEST (Kabsch, ProperRotationForGeneralPlanarAndReflectedInput)
{
  const Eigen::Matrix4d T = groundTruthMotion();
  const Eigen::Matrix3d Rgt = T.topLeftCorner<3, 3>();
  const Eigen::Vector3d tgt_t = T.topRightCorner<3, 1>();
  mesh::SplitMix64 rng (7);
  Eigen::Matrix3Xd P (3, 10);
  for (int k = 0; k < 10; ++k)
    P.col (k) = Eigen::Vector3d (rng.uniform(), rng.uniform(), rng.uniform());
  Eigen::Matrix3d R;
  Eigen::Vector3d t;

  // General position.
  Eigen::Matrix3Xd Q = (Rgt * P).colwise() + tgt_t;
  ASSERT_TRUE (estimateRigidKabsch (P, Q, R, t));
  expectProperRotation (R);
  EXPECT_LT ((R - Rgt).norm(), 1e-12);
  EXPECT_LT ((t - tgt_t).norm(), 1e-12);

  // Planar input (z = 0): rank-2 covariance, where an unfixed SVD can return a
  // reflection.
  Eigen::Matrix3Xd Pp = P;
  Pp.row (2).setZero();
  Q = (Rgt * Pp).colwise() + tgt_t;
  ASSERT_TRUE (estimateRigidKabsch (Pp, Q, R, t));
  expectProperRotation (R);
  EXPECT_LT ((R - Rgt).norm(), 1e-12);

  // Mirrored target: the best *rotation* is returned, never the reflection.
  Eigen::Matrix3Xd Qm = P;
  Qm.row (0) *= -1.0;
  ASSERT_TRUE (estimateRigidKabsch (P, Qm, R, t));
  expectProperRotation (R);

  // Collinear and coincident points are rejected.
  Eigen::Matrix3Xd L (3, 5);
  for (int k = 0; k < 5; ++k)
    L.col (k) = Eigen::Vector3d (1.0, 2.0, 3.0) * k;
  EXPECT_FALSE (estimateRigidKabsch (L, (Rgt * L).colwise() + tgt_t, R, t));
  EXPECT_TRUE (R.isIdentity());
  EXPECT_FALSE (estimateRigidKabsch (
      Eigen::Matrix3Xd::Ones (3, 4), Eigen::Matrix3Xd::Ones (3, 4), R, t));
  EXPECT_FALSE (estimateRigidKabsch (P.leftCols (2), Q.leftCols (2), R, t));
}

TEST (Kabsch, NormalsFixTheRotationOfACollinearSetAndKeepExactAnswersExact)
{
  const Eigen::Matrix4d T = groundTruthMotion();
  const Eigen::Matrix3d Rgt = T.topLeftCorner<3, 3>();
  const Eigen::Vector3d tgt_t = T.topRightCorner<3, 1>();
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  // Collinear points alone leave the rotation about their line free (rejected above);
  // two non-parallel normal pairs determine it.
  Eigen::Matrix3Xd L (3, 5), N (3, 5);
  for (int k = 0; k < 5; ++k) {
    L.col (k) = Eigen::Vector3d (1.0, 2.0, 3.0) * k;
    N.col (k) = Eigen::Vector3d (k % 2 == 0 ? 1.0 : 0.0, 1.0, -0.2 * k).normalized();
  }
  const Eigen::Matrix3Xd Lq = (Rgt * L).colwise() + tgt_t;
  ASSERT_TRUE (estimateRigidKabsch (L, Lq, R, t, N, Rgt * N, 0.5));
  expectProperRotation (R);
  EXPECT_LT ((R - Rgt).norm(), 1e-12);
  EXPECT_LT ((t - tgt_t).norm(), 1e-12);
  // Exact data stay exact for any lever.
  mesh::SplitMix64 rng (3);
  Eigen::Matrix3Xd P (3, 8), NP (3, 8);
  for (int k = 0; k < 8; ++k) {
    P.col (k) = Eigen::Vector3d (rng.uniform(), rng.uniform(), rng.uniform());
    NP.col (k) =
        Eigen::Vector3d (rng.normal(), rng.normal(), rng.normal()).normalized();
  }
  for (const double lever : {0.0, 0.1, 10.0}) {
    ASSERT_TRUE (estimateRigidKabsch (
        P, (Rgt * P).colwise() + tgt_t, R, t, NP, Rgt * NP, lever));
    EXPECT_LT ((R - Rgt).norm(), 1e-12) << lever;
    EXPECT_LT ((t - tgt_t).norm(), 1e-12) << lever;
  }
  // Normals for some points only are refused; a non-finite normal leaves its pair's
  // points in the fit (still exact here).
  EXPECT_FALSE (estimateRigidKabsch (
      P, (Rgt * P).colwise() + tgt_t, R, t, NP.leftCols (4), Rgt * NP, 1.0));
  Eigen::Matrix3Xd bad = NP;
  bad (0, 2) = std::numeric_limits<double>::quiet_NaN();
  ASSERT_TRUE (
      estimateRigidKabsch (P, (Rgt * P).colwise() + tgt_t, R, t, bad, Rgt * bad, 1.0));
  EXPECT_LT ((R - Rgt).norm(), 1e-12);
}

TEST (Kabsch, NormalsReduceTheRotationErrorOnAnElongatedNoisyPatch)
{
  // The bunny top2 / top3 situation: 8 keypoint pairs on a nearly flat strip 40 x 4
  // (units ~ mm) with 1 unit of position noise, normals with ~3 deg of noise. The
  // points barely fix the rotation about the strip's long axis; the normals do.
  const Eigen::Matrix4d T = groundTruthMotion();
  const Eigen::Matrix3d Rgt = T.topLeftCorner<3, 3>();
  mesh::SplitMix64 rng (11);
  double error_points = 0.0, error_normals = 0.0;
  const int trials = 300;
  for (int trial = 0; trial < trials; ++trial) {
    Eigen::Matrix3Xd P (3, 8), Q (3, 8), NP (3, 8), NQ (3, 8);
    for (int k = 0; k < 8; ++k) {
      P.col (k) = Eigen::Vector3d (40.0 * rng.uniform(), 4.0 * rng.uniform(), 0.0);
      NP.col (k) =
          Eigen::Vector3d (0.05 * rng.normal(), 0.05 * rng.normal(), 1.0).normalized();
      Q.col (k) =
          Rgt * P.col (k) + Eigen::Vector3d (rng.normal(), rng.normal(), rng.normal());
      NQ.col (k) = (Rgt * NP.col (k) +
                    0.05 * Eigen::Vector3d (rng.normal(), rng.normal(), rng.normal()))
                       .normalized();
    }
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
    ASSERT_TRUE (estimateRigidKabsch (P, Q, R, t));
    A.topLeftCorner<3, 3>() = R;
    error_points += rotationErrorRad (A, T);
    ASSERT_TRUE (estimateRigidKabsch (P, Q, R, t, NP, NQ, 12.0));
    expectProperRotation (R);
    A.topLeftCorner<3, 3>() = R;
    error_normals += rotationErrorRad (A, T);
  }
  error_points *= 180.0 / M_PI / trials;
  error_normals *= 180.0 / M_PI / trials;
  EXPECT_GT (error_points, 5.0); // the degenerate axis shows
  EXPECT_LT (error_normals, 0.5 * error_points)
      << "mean error " << error_normals << " vs " << error_points << " deg";
}

// === Rigid RANSAC
// ====================================================================================

namespace {

using CloudXYZ = pcl::PointCloud<pcl::PointXYZ>;

struct Scene {
  CloudXYZ::Ptr source = pcl::make_shared<CloudXYZ>();
  CloudXYZ::Ptr target = pcl::make_shared<CloudXYZ>();
  pcl::Correspondences correspondences;
  std::vector<int> correct; // positions of the correct correspondences in
                            // `correspondences`, ascending
  Eigen::Matrix4d motion = groundTruthMotion();
};

/// Quiets the expected PCL_WARNs of the many-trial tests.
struct QuietPcl {
  QuietPcl() : level (pcl::console::getVerbosityLevel())
  {
    pcl::console::setVerbosityLevel (pcl::console::L_ALWAYS);
  }
  ~QuietPcl() { pcl::console::setVerbosityLevel (level); }
  pcl::console::VERBOSITY_LEVEL level;
};

const mesh::TriangleMesh&
bumpySphere (std::uint64_t shape_seed)
{
  static const mesh::TriangleMesh a = mesh::makeBumpySphere (1.0, 3, 8, 0.25, 4);
  static const mesh::TriangleMesh b = mesh::makeBumpySphere (1.0, 3, 8, 0.25, 9);
  return shape_seed == 4 ? a : b;
}

std::vector<Eigen::Vector3d>
bumpyKeypoints (int count, std::uint64_t seed, std::uint64_t shape_seed = 4)
{
  const mesh::TriangleMesh& sphere = bumpySphere (shape_seed);
  std::vector<int> idx (sphere.numVertices());
  std::iota (idx.begin(), idx.end(), 0);
  mesh::SplitMix64 rng (seed);
  for (int k = static_cast<int> (idx.size()) - 1; k > 0; --k)
    std::swap (idx[k], idx[std::min (k, static_cast<int> (rng.uniform() * (k + 1)))]);
  std::vector<Eigen::Vector3d> out;
  for (int k = 0; k < count; ++k)
    out.push_back (sphere.vertices()[idx[k]]);
  return out;
}

pcl::PointXYZ
toPoint (const Eigen::Vector3d& p)
{
  return pcl::PointXYZ (static_cast<float> (p.x()),
                        static_cast<float> (p.y()),
                        static_cast<float> (p.z()));
}

/** `num_points` keypoints on a bumpy sphere, the target their moved copy (+ noise),
 * `num_corr` correspondences of which `inlier_fraction` are correct; wrong ones point
 * at a target keypoint at least `min_wrong` away from the right one. Costs are random,
 * so the PROSAC order mixes both kinds. With `crop`, only the source keypoints with x >
 * 0 exist in the target. */
Scene
makeScene (int num_points,
           int num_corr,
           double inlier_fraction,
           double noise,
           std::uint64_t seed,
           bool crop = false,
           double min_wrong = 0.1)
{
  Scene s;
  const std::vector<Eigen::Vector3d> pts = bumpyKeypoints (num_points, seed);
  mesh::SplitMix64 rng (seed * 7 + 1);
  const Eigen::Matrix3d R = s.motion.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = s.motion.topRightCorner<3, 1>();
  std::vector<int> twin (num_points, -1); // source -> target index
  std::vector<Eigen::Vector3d> moved;
  for (int i = 0; i < num_points; ++i) {
    s.source->push_back (toPoint (pts[i]));
    if (crop && !(pts[i].x() > 0.0))
      continue;
    Eigen::Vector3d q = R * pts[i] + t;
    for (int k = 0; k < 3; ++k)
      q[k] += noise * rng.normal();
    twin[i] = static_cast<int> (moved.size());
    moved.push_back (q);
    s.target->push_back (toPoint (q));
  }
  std::vector<int> with_twin;
  for (int i = 0; i < num_points; ++i)
    if (twin[i] >= 0)
      with_twin.push_back (i);
  const int n_correct = static_cast<int> (std::lround (inlier_fraction * num_corr));
  for (int k = 0; k < num_corr; ++k) {
    const bool correct = k < n_correct;
    int i, j;
    if (correct) {
      i = with_twin[k % with_twin.size()];
      j = twin[i];
    }
    else {
      i = static_cast<int> (rng.uniform() * num_points);
      const Eigen::Vector3d truth = R * pts[i] + t;
      do
        j = static_cast<int> (rng.uniform() * moved.size());
      while ((moved[j] - truth).norm() < min_wrong);
    }
    s.correspondences.emplace_back (i, j, static_cast<float> (rng.uniform()));
  }
  // Shuffle so that the correct ones are not a prefix of the input.
  std::vector<int> perm (num_corr);
  std::iota (perm.begin(), perm.end(), 0);
  for (int k = num_corr - 1; k > 0; --k)
    std::swap (perm[k], perm[std::min (k, static_cast<int> (rng.uniform() * (k + 1)))]);
  pcl::Correspondences shuffled;
  for (int k = 0; k < num_corr; ++k) {
    shuffled.push_back (s.correspondences[perm[k]]);
    if (perm[k] < n_correct)
      s.correct.push_back (k);
  }
  s.correspondences = shuffled;
  return s;
}

RigidRANSACSettings
defaultSettings ()
{
  RigidRANSACSettings settings;
  settings.inlier_threshold = 0.02;
  return settings;
}

void
expectExactRegistration (CorrespondenceRejectorRigidRANSAC& rejector, const Scene& s)
{
  pcl::Correspondences out;
  rejector.getRemainingCorrespondences (s.correspondences, out);
  ASSERT_TRUE (rejector.hasConverged()) << rejector.getResult().message;
  const Eigen::Matrix4d T = rejector.getBestTransformationDouble();
  EXPECT_LT ((T - s.motion).norm(), 1e-5);
  EXPECT_LT ((rejector.getBestTransformation().cast<double>() - s.motion).norm(), 1e-5);
  expectProperRotation (T.topLeftCorner<3, 3>());
  pcl::Indices inliers;
  rejector.getInliersIndices (inliers);
  EXPECT_EQ (std::vector<int> (inliers.begin(), inliers.end()), s.correct);
  ASSERT_EQ (out.size(), s.correct.size());
  for (std::size_t k = 0; k < out.size(); ++k)
    EXPECT_EQ (out[k].index_query, s.correspondences[s.correct[k]].index_query);
  EXPECT_LT (rejector.getResult().false_alarms,
             rejector.getSettings().max_false_alarms);
}

} // namespace

TEST (RigidRANSAC, ExhaustiveRecoversExactMotionWith40PercentInliers)
{
  const Scene s = makeScene (60, 60, 0.4, 0.0, 1);
  CorrespondenceRejectorRigidRANSAC rejector (defaultSettings());
  rejector.setInputSource (CloudXYZ::ConstPtr (s.source));
  rejector.setInputTarget (CloudXYZ::ConstPtr (s.target));
  expectExactRegistration (rejector, s);
  EXPECT_TRUE (rejector.getResult().exhaustive);
  EXPECT_EQ (rejector.getResult().samples, 60LL * 59 * 58 / 6);
}

TEST (RigidRANSAC, AdaptiveRecoversExactMotion)
{
  // 250 candidates (> exhaustive_limit): PROSAC, 40 % inliers.
  const Scene s = makeScene (200, 250, 0.4, 0.0, 2);
  CorrespondenceRejectorRigidRANSAC rejector (defaultSettings());
  rejector.setInputSource (s.source);
  rejector.setInputTarget (s.target);
  expectExactRegistration (rejector, s);
  EXPECT_FALSE (rejector.getResult().exhaustive);
  EXPECT_LT (rejector.getResult().samples, 10000); // the adaptive rule stopped early

  // Adaptive mode forced on a small set too.
  const Scene small = makeScene (60, 60, 0.4, 0.0, 3);
  RigidRANSACSettings settings = defaultSettings();
  settings.exhaustive_limit = 10;
  CorrespondenceRejectorRigidRANSAC adaptive (settings);
  adaptive.setInputSource (small.source);
  adaptive.setInputTarget (small.target);
  expectExactRegistration (adaptive, small);
  EXPECT_FALSE (adaptive.getResult().exhaustive);
}

TEST (RigidRANSAC, SameSeedSameResult)
{
  const Scene s = makeScene (200, 250, 0.3, 0.005, 4);
  RigidRANSACSettings settings = defaultSettings();
  settings.seed = 99;
  CorrespondenceRejectorRigidRANSAC a (settings), b (settings);
  for (auto* r : {&a, &b}) {
    r->setInputSource (s.source);
    r->setInputTarget (s.target);
  }
  pcl::Correspondences out_a, out_b;
  a.getRemainingCorrespondences (s.correspondences, out_a);
  b.getRemainingCorrespondences (s.correspondences, out_b);
  ASSERT_TRUE (a.hasConverged());
  EXPECT_EQ (a.getBestTransformationDouble(),
             b.getBestTransformationDouble()); // bitwise
  EXPECT_EQ (a.getResult().inliers, b.getResult().inliers);
  EXPECT_EQ (a.getResult().samples, b.getResult().samples);
  // Another seed still finds the motion (different sample path).
  settings.seed = 100;
  CorrespondenceRejectorRigidRANSAC c (settings);
  c.setInputSource (s.source);
  c.setInputTarget (s.target);
  pcl::Correspondences out_c;
  c.getRemainingCorrespondences (s.correspondences, out_c);
  ASSERT_TRUE (c.hasConverged());
  EXPECT_LT (rotationErrorRad (c.getBestTransformationDouble(), s.motion), 0.02);
}

TEST (RigidRANSAC, NoisyThirtyPercentInliersSucceed)
{
  // Noise sigma = 0.004 per axis on a unit-radius shape, tau = 0.02; 75 candidates, 30
  // % correct.
  int succeeded = 0;
  const int trials = 40;
  for (int trial = 0; trial < trials; ++trial) {
    const Scene s = makeScene (75, 75, 0.3, 0.004, 100 + trial);
    CorrespondenceRejectorRigidRANSAC rejector (defaultSettings());
    rejector.setInputSource (s.source);
    rejector.setInputTarget (s.target);
    pcl::Correspondences out;
    rejector.getRemainingCorrespondences (s.correspondences, out);
    if (!rejector.hasConverged())
      continue;
    ++succeeded;
    const Eigen::Matrix4d T = rejector.getBestTransformationDouble();
    expectProperRotation (T.topLeftCorner<3, 3>());
    EXPECT_LT (rotationErrorRad (T, s.motion), 0.01) << "trial " << trial;
    EXPECT_LT ((T.topRightCorner<3, 1>() - s.motion.topRightCorner<3, 1>()).norm(),
               0.01);
    // Inliers: most correct ones and no wrong one (wrong ones are >= 0.1 = 5 tau off).
    pcl::Indices inliers;
    rejector.getInliersIndices (inliers);
    for (const auto k : inliers)
      EXPECT_TRUE (std::binary_search (s.correct.begin(), s.correct.end(), k));
    EXPECT_GE (inliers.size(), s.correct.size() * 8 / 10);
  }
  EXPECT_EQ (succeeded, trials);
}

TEST (RigidRANSAC, CroppedMovedCopyRegistersExactly)
{
  // Target = the keypoints with x > 0 only, moved; correspondences of the others point
  // anywhere.
  const Scene s = makeScene (60, 60, 0.45, 0.0, 5, true);
  ASSERT_LT (s.target->size(), s.source->size());
  CorrespondenceRejectorRigidRANSAC rejector (defaultSettings());
  rejector.setInputSource (s.source);
  rejector.setInputTarget (s.target);
  expectExactRegistration (rejector, s);
}

namespace {

/// Runs `trials` no-overlap cases: two unrelated uniform clouds in the unit cube, `n`
/// random correspondences. Returns the failures; `chance_support` counts runs whose
/// best consensus had >= 4 inliers (so that only the chance-level test can reject
/// them).
int
runRandomTrials (int trials, int n, double tau, int* chance_support = nullptr)
{
  QuietPcl quiet;
  int failed = 0;
  for (int trial = 0; trial < trials; ++trial) {
    mesh::SplitMix64 rng (1000 + trial);
    auto src = pcl::make_shared<CloudXYZ>(), tgt = pcl::make_shared<CloudXYZ>();
    for (int k = 0; k < n; ++k) {
      src->push_back (
          toPoint (Eigen::Vector3d (rng.uniform(), rng.uniform(), rng.uniform())));
      tgt->push_back (
          toPoint (Eigen::Vector3d (rng.uniform(), rng.uniform(), rng.uniform())));
    }
    pcl::Correspondences corr;
    for (int k = 0; k < n; ++k)
      corr.emplace_back (
          k, static_cast<int> (rng.uniform() * n), static_cast<float> (rng.uniform()));
    RigidRANSACSettings settings = defaultSettings();
    settings.inlier_threshold = tau;
    CorrespondenceRejectorRigidRANSAC rejector (settings);
    rejector.setInputSource (src);
    rejector.setInputTarget (tgt);
    pcl::Correspondences out;
    rejector.getRemainingCorrespondences (corr, out);
    if (chance_support != nullptr && rejector.getResult().best_inlier_count >= 4)
      ++*chance_support;
    if (!rejector.hasConverged()) {
      ++failed;
      EXPECT_TRUE (out.empty());
      EXPECT_TRUE (rejector.getBestTransformation().isIdentity());
      pcl::Indices inliers;
      rejector.getInliersIndices (inliers);
      EXPECT_TRUE (inliers.empty());
      EXPECT_FALSE (rejector.getResult().message.empty());
    }
  }
  return failed;
}

} // namespace

TEST (RigidRANSAC, RandomCorrespondencesFail)
{
  // tau = 2 % of the cloud extent: chance consensus rarely exceeds the sample itself.
  EXPECT_GE (runRandomTrials (100, 75, 0.02), 99);
}

TEST (RigidRANSAC, RandomCorrespondencesFailOnTheChanceTestWithALooseThreshold)
{
  // tau = 10 % of the extent: random poses collect 4-8 chance inliers, so min_inliers
  // alone would accept almost every run; the a-contrario test must still reject >= 99
  // %.
  int chance_support = 0;
  EXPECT_GE (runRandomTrials (100, 75, 0.1, &chance_support), 99);
  EXPECT_GE (chance_support, 90);
}

TEST (RigidRANSAC, SmallCandidateSetSucceeds)
{
  // 13 candidates (the smallest Stuttgart view pairs), 7 correct, noise-free: registers
  // exactly.
  for (int trial = 0; trial < 10; ++trial) {
    const Scene s = makeScene (40, 13, 0.5, 0.0, 300 + trial);
    CorrespondenceRejectorRigidRANSAC rejector (defaultSettings());
    rejector.setInputSource (s.source);
    rejector.setInputTarget (s.target);
    expectExactRegistration (rejector, s);
  }
}

TEST (RigidRANSAC, DifferentShapesWithRandomCorrespondencesFail)
{
  // Keypoints of two different bumpy spheres (similar scale, no true correspondence).
  QuietPcl quiet;
  int failed = 0;
  const int trials = 100;
  for (int trial = 0; trial < trials; ++trial) {
    const std::vector<Eigen::Vector3d> a = bumpyKeypoints (75, 2000 + trial, 4);
    const std::vector<Eigen::Vector3d> b = bumpyKeypoints (75, 3000 + trial, 9);
    auto src = pcl::make_shared<CloudXYZ>(), tgt = pcl::make_shared<CloudXYZ>();
    for (int k = 0; k < 75; ++k) {
      src->push_back (toPoint (a[k]));
      tgt->push_back (toPoint (b[k]));
    }
    mesh::SplitMix64 rng (4000 + trial);
    pcl::Correspondences corr;
    for (int k = 0; k < 75; ++k)
      corr.emplace_back (
          k, static_cast<int> (rng.uniform() * 75), static_cast<float> (rng.uniform()));
    CorrespondenceRejectorRigidRANSAC rejector (defaultSettings());
    rejector.setInputSource (src);
    rejector.setInputTarget (tgt);
    pcl::Correspondences out;
    rejector.getRemainingCorrespondences (corr, out);
    failed += !rejector.hasConverged() && out.empty();
  }
  EXPECT_GE (failed, 99);
}

TEST (RigidRANSAC, DegenerateInputFailsWithoutCrash)
{
  const Scene s = makeScene (60, 60, 0.4, 0.0, 6);
  CorrespondenceRejectorRigidRANSAC rejector (defaultSettings());
  pcl::Correspondences out;

  // No clouds.
  rejector.getRemainingCorrespondences (s.correspondences, out);
  EXPECT_TRUE (out.empty());
  EXPECT_FALSE (rejector.hasConverged());

  rejector.setInputSource (s.source);
  rejector.setInputTarget (s.target);
  // Fewer than 3 correspondences (PCL's rejector would return them unchanged).
  const pcl::Correspondences two (s.correspondences.begin(),
                                  s.correspondences.begin() + 2);
  rejector.getRemainingCorrespondences (two, out);
  EXPECT_TRUE (out.empty());
  EXPECT_FALSE (rejector.hasConverged());
  EXPECT_NE (rejector.getResult().message.find ("at least 3"), std::string::npos);
  rejector.getRemainingCorrespondences (pcl::Correspondences(), out);
  EXPECT_TRUE (out.empty());

  // Out-of-range index.
  pcl::Correspondences bad = s.correspondences;
  bad[5].index_match = 100000;
  rejector.getRemainingCorrespondences (bad, out);
  EXPECT_TRUE (out.empty());
  EXPECT_FALSE (rejector.hasConverged());

  // Missing threshold.
  CorrespondenceRejectorRigidRANSAC unset;
  unset.setInputSource (s.source);
  unset.setInputTarget (s.target);
  unset.getRemainingCorrespondences (s.correspondences, out);
  EXPECT_TRUE (out.empty());
  EXPECT_NE (unset.getResult().message.find ("inlier_threshold"), std::string::npos);

  // Collinear keypoints: every sample fails the area check; no pose, no reflection.
  auto line_src = pcl::make_shared<CloudXYZ>(), line_tgt = pcl::make_shared<CloudXYZ>();
  pcl::Correspondences line_corr;
  for (int k = 0; k < 12; ++k) {
    const Eigen::Vector3d p (0.1 * k, 0.05 * k, -0.02 * k);
    line_src->push_back (toPoint (p));
    line_tgt->push_back (
        toPoint (s.motion.topLeftCorner<3, 3>() * p + s.motion.topRightCorner<3, 1>()));
    line_corr.emplace_back (k, k, 0.0f);
  }
  rejector.setInputSource (line_src);
  rejector.setInputTarget (line_tgt);
  rejector.getRemainingCorrespondences (line_corr, out);
  EXPECT_TRUE (out.empty());
  EXPECT_FALSE (rejector.hasConverged());
  EXPECT_TRUE (rejector.getBestTransformation().isIdentity());

  // Exactly 3 correct correspondences: consistent, but not evidence (min_inliers = 4).
  rejector.setInputSource (s.source);
  rejector.setInputTarget (s.target);
  const pcl::Correspondences three = {s.correspondences[s.correct[0]],
                                      s.correspondences[s.correct[1]],
                                      s.correspondences[s.correct[2]]};
  rejector.getRemainingCorrespondences (three, out);
  EXPECT_TRUE (out.empty());
  EXPECT_EQ (rejector.getResult().best_inlier_count, 3);
}

TEST (RigidRANSAC, NanDistancesAndNonFinitePointsAreTolerated)
{
  Scene s = makeScene (60, 60, 0.4, 0.0, 8);
  s.correspondences[s.correct[0]].distance = std::numeric_limits<float>::quiet_NaN();
  s.correspondences[s.correct[1]].distance = std::numeric_limits<float>::quiet_NaN();
  // A wrong correspondence whose source point is NaN: never an inlier, never sampled.
  int wrong = 0;
  while (std::binary_search (s.correct.begin(), s.correct.end(), wrong))
    ++wrong;
  s.source->points[s.correspondences[wrong].index_query].x =
      std::numeric_limits<float>::quiet_NaN();
  // Keep the correct pairs whose source is that same point out of the expectation.
  std::vector<int> expected;
  for (const int k : s.correct)
    if (s.correspondences[k].index_query != s.correspondences[wrong].index_query)
      expected.push_back (k);
  s.correct = expected;
  CorrespondenceRejectorRigidRANSAC rejector (defaultSettings());
  rejector.setInputSource (s.source);
  rejector.setInputTarget (s.target);
  expectExactRegistration (rejector, s);
}

TEST (RigidRANSAC, PoseIsTheLeastSquaresFitOfItsInliers)
{
  // Noisy inliers: the refinement stops either on a stable set or on a refit that would
  // lose inliers; both must hand out the least-squares pose of the inlier set, never
  // the bare triplet's. Checked against estimateRigidKabsch on the reported inliers.
  QuietPcl quiet;
  int checked = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const Scene s = makeScene (60, 60, 0.4, 0.006, seed);
    std::vector<Eigen::Vector3d> src, tgt;
    for (const auto& p : s.source->points)
      src.emplace_back (p.x, p.y, p.z);
    for (const auto& p : s.target->points)
      tgt.emplace_back (p.x, p.y, p.z);
    std::vector<std::pair<int, int>> pairs;
    for (const auto& c : s.correspondences)
      pairs.emplace_back (c.index_query, c.index_match);
    RigidRANSACResult result;
    if (!estimateRigidRANSAC (src, tgt, pairs, defaultSettings(), result))
      continue;
    Eigen::Matrix3Xd P (3, result.inliers.size()), Q (3, result.inliers.size());
    for (std::size_t k = 0; k < result.inliers.size(); ++k) {
      P.col (k) = src[pairs[result.inliers[k]].first];
      Q.col (k) = tgt[pairs[result.inliers[k]].second];
    }
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    ASSERT_TRUE (estimateRigidKabsch (P, Q, R, t));
    EXPECT_LT ((result.transformation.topLeftCorner<3, 3>() - R).norm(), 1e-9) << seed;
    EXPECT_LT ((result.transformation.topRightCorner<3, 1>() - t).norm(), 1e-9) << seed;
    double residual = 0.0;
    for (Eigen::Index k = 0; k < P.cols(); ++k)
      residual += (R * P.col (k) + t - Q.col (k)).norm();
    EXPECT_NEAR (result.residual_sum, residual, 1e-9) << seed;
    ++checked;
  }
  EXPECT_GE (checked, 18);
}

TEST (RigidRANSAC, NormalsJoinTheFinalFitThroughTheRejector)
{
  // PointNormal clouds on both sides + normal_lever > 0: the rejector's pose is the
  // engine's with normals, and differs from the positions-only pose (noisy normals)
  // while the inliers stay the same; with a lever of 0 the normals change nothing.
  const Scene s = makeScene (60, 60, 0.4, 0.006, 5);
  const Eigen::Matrix3d R = s.motion.topLeftCorner<3, 3>();
  mesh::SplitMix64 rng (17);
  auto src = pcl::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  auto tgt = pcl::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  std::vector<Eigen::Vector3d> sp, tp, sn, tn;
  for (const auto& p : s.source->points) {
    pcl::PointNormal q;
    q.getVector3fMap() = p.getVector3fMap();
    const Eigen::Vector3d n =
        Eigen::Vector3d (rng.normal(), rng.normal(), rng.normal()).normalized();
    q.getNormalVector3fMap() = n.cast<float>();
    src->push_back (q);
    sp.push_back (q.getVector3fMap().cast<double>());
    sn.push_back (q.getNormalVector3fMap().cast<double>());
  }
  // Target normals: the moved source normal of the point's twin is unknown here, so
  // give every target point a noisy normal; only consistency is tested.
  for (const auto& p : s.target->points) {
    pcl::PointNormal q;
    q.getVector3fMap() = p.getVector3fMap();
    const Eigen::Vector3d n =
        (R * Eigen::Vector3d (rng.normal(), rng.normal(), rng.normal())).normalized();
    q.getNormalVector3fMap() = n.cast<float>();
    tgt->push_back (q);
    tp.push_back (q.getVector3fMap().cast<double>());
    tn.push_back (q.getNormalVector3fMap().cast<double>());
  }
  std::vector<std::pair<int, int>> pairs;
  std::vector<int> order (s.correspondences.size());
  std::iota (order.begin(), order.end(), 0);
  std::stable_sort (order.begin(), order.end(), [&] (int a, int b) {
    return s.correspondences[a].distance < s.correspondences[b].distance;
  });
  for (const int k : order)
    pairs.emplace_back (s.correspondences[k].index_query,
                        s.correspondences[k].index_match);

  RigidRANSACSettings settings = defaultSettings();
  settings.normal_lever = 0.05;
  RigidRANSACResult with_normals, without;
  ASSERT_TRUE (estimateRigidRANSAC (sp, tp, pairs, settings, with_normals, sn, tn));
  ASSERT_TRUE (estimateRigidRANSAC (sp, tp, pairs, settings, without));
  EXPECT_GT ((with_normals.transformation - without.transformation).norm(), 1e-6);
  // They polish the pose only: same inliers, same acceptance statistics, also when some
  // normals are non-finite.
  EXPECT_EQ (with_normals.inliers, without.inliers);
  EXPECT_EQ (with_normals.false_alarms, without.false_alarms);
  {
    std::vector<Eigen::Vector3d> holes = sn;
    for (std::size_t k = 0; k < holes.size(); k += 3)
      holes[k].setConstant (std::numeric_limits<double>::quiet_NaN());
    RigidRANSACResult partial;
    ASSERT_TRUE (estimateRigidRANSAC (sp, tp, pairs, settings, partial, holes, tn));
    EXPECT_EQ (partial.inliers, without.inliers);
    expectProperRotation (partial.transformation.topLeftCorner<3, 3>());
  }

  CorrespondenceRejectorRigidRANSAC rejector (settings);
  rejector.setInputSource (pcl::PointCloud<pcl::PointNormal>::ConstPtr (src));
  rejector.setInputTarget (pcl::PointCloud<pcl::PointNormal>::ConstPtr (tgt));
  pcl::Correspondences out;
  rejector.getRemainingCorrespondences (s.correspondences, out);
  ASSERT_TRUE (rejector.hasConverged());
  EXPECT_LT (
      (rejector.getBestTransformationDouble() - with_normals.transformation).norm(),
      1e-9);
  expectProperRotation (rejector.getBestTransformationDouble().topLeftCorner<3, 3>());

  settings.normal_lever = 0.0;
  RigidRANSACResult lever_zero;
  ASSERT_TRUE (estimateRigidRANSAC (sp, tp, pairs, settings, lever_zero, sn, tn));
  EXPECT_EQ (lever_zero.transformation, without.transformation);

  // Normal counts that do not match the points fail with a message.
  RigidRANSACResult bad;
  EXPECT_FALSE (estimateRigidRANSAC (sp, tp, pairs, settings, bad, sn, {}));
  EXPECT_FALSE (bad.message.empty());
  sn.pop_back();
  EXPECT_FALSE (estimateRigidRANSAC (sp, tp, pairs, settings, bad, sn, tn));
  EXPECT_NE (bad.message.find ("one normal per point"), std::string::npos);
}

TEST (RigidRANSAC, PclInterfaces)
{
  const Scene s = makeScene (60, 60, 0.4, 0.0, 7);
  // PointNormal overload.
  auto src_n = pcl::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  for (const auto& p : s.source->points) {
    pcl::PointNormal q;
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    src_n->push_back (q);
  }
  CorrespondenceRejectorRigidRANSAC rejector (defaultSettings());
  rejector.setInputSource (pcl::PointCloud<pcl::PointNormal>::ConstPtr (src_n));
  rejector.setInputTarget (s.target);
  expectExactRegistration (rejector, s);

  // PCLPointCloud2 (the ICP path) + getCorrespondences (applyRejection).
  auto blob_src = pcl::make_shared<pcl::PCLPointCloud2>();
  auto blob_tgt = pcl::make_shared<pcl::PCLPointCloud2>();
  pcl::toPCLPointCloud2 (*s.source, *blob_src);
  pcl::toPCLPointCloud2 (*s.target, *blob_tgt);
  CorrespondenceRejectorRigidRANSAC icp_style (defaultSettings());
  EXPECT_TRUE (icp_style.requiresSourcePoints());
  EXPECT_TRUE (icp_style.requiresTargetPoints());
  icp_style.setSourcePoints (blob_src);
  icp_style.setTargetPoints (blob_tgt);
  icp_style.setInputCorrespondences (
      pcl::make_shared<pcl::Correspondences> (s.correspondences));
  pcl::Correspondences out;
  icp_style.getCorrespondences (out);
  ASSERT_TRUE (icp_style.hasConverged());
  EXPECT_EQ (out.size(), s.correct.size());
  EXPECT_EQ (icp_style.getClassName(), "CorrespondenceRejectorRigidRANSAC");
}
