// The exact circular sampler (method.md §6.3) and the exact circular Viterbi (§6.4).

#include <pcl_mchmm/hmm/circular_hmm.h>

#include <gtest/gtest.h>

#include <Eigen/Core>

#include "hmm/hmm_test_utils.h"

#include <cmath>
#include <cstring>
#include <map>

using namespace pcl_mchmm::hmm;
using namespace pcl_mchmm::hmm::test;

namespace {

CircularGaussianHMM
stickyThreeStateModel ()
{
  Eigen::MatrixXd A (3, 3);
  A << 0.80, 0.15, 0.05, 0.10, 0.30, 0.60, 0.50, 0.05, 0.45;
  Eigen::MatrixXd mu (3, 1), var (3, 1);
  mu << -3, 0, 3;
  var << 1, 1, 1;
  CircularGaussianHMM m;
  m.setParameters (A, mu, var);
  return m;
}

} // namespace

TEST (CircularSampler, FirstStateMarginalAndPairFrequencies)
{
  const CircularGaussianHMM m = stickyThreeStateModel();
  const int T = 5, K = 40000;
  std::vector<std::vector<int>> states;
  const MultiSequence rings = m.sample (K, T, 1234, &states);
  ASSERT_EQ (static_cast<int> (rings.size()), K);
  ASSERT_EQ (static_cast<int> (states.size()), K);
  Eigen::MatrixXd AT = Eigen::MatrixXd::Identity (3, 3), AT1 = AT;
  for (int t = 0; t < T; ++t)
    AT = AT * m.transition();
  for (int t = 0; t < T - 1; ++t)
    AT1 = AT1 * m.transition();
  const double tr = AT.trace();
  // q_1 marginal: (A^T)_ii / tr(A^T). Pearson chi-square, 2 dof; 16.3 is the 0.9997
  // quantile.
  Eigen::VectorXd counts = Eigen::VectorXd::Zero (3);
  for (const auto& q : states)
    counts (q[0]) += 1.0;
  double chi2 = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double expected = K * AT (i, i) / tr;
    chi2 += (counts (i) - expected) * (counts (i) - expected) / expected;
  }
  EXPECT_LT (chi2, 16.3);
  // Pair (q_t, q_{t+1 mod T}) frequencies over all t incl. the wrap: a_jk (A^{T-1})_kj
  // / tr(A^T).
  Eigen::MatrixXd pairs = Eigen::MatrixXd::Zero (3, 3);
  for (const auto& q : states)
    for (int t = 0; t < T; ++t)
      pairs (q[t], q[(t + 1) % T]) += 1.0;
  pairs /= static_cast<double> (K) * T;
  for (int j = 0; j < 3; ++j)
    for (int k = 0; k < 3; ++k) {
      const double expected = m.transition() (j, k) * AT1 (k, j) / tr;
      // binomial-ish standard error of a frequency from K*T (correlated) pairs: use 5
      // sigma of K samples
      EXPECT_NEAR (
          pairs (j, k), expected, 5.0 * std::sqrt (expected * (1 - expected) / K))
          << j << "," << k;
    }
}

TEST (CircularSampler, ExactPathDistribution)
{
  // N = 2, T = 3: P(q) = Π_t a(q_t, q_{t+1 mod T}) / tr(A^3) for all 8 closed paths.
  Eigen::MatrixXd A (2, 2);
  A << 0.7, 0.3, 0.4, 0.6;
  CircularGaussianHMM m;
  ASSERT_TRUE (
      m.setParameters (A, Eigen::MatrixXd::Zero (2, 1), Eigen::MatrixXd::Ones (2, 1)));
  const int K = 80000;
  std::vector<std::vector<int>> states;
  m.sample (K, 3, 77, &states);
  std::map<int, double> freq;
  for (const auto& q : states)
    freq[q[0] * 4 + q[1] * 2 + q[2]] += 1.0;
  const double tr = (A * A * A).trace();
  double chi2 = 0.0;
  for (int c = 0; c < 8; ++c) {
    const int q0 = c / 4, q1 = (c / 2) % 2, q2 = c % 2;
    const double p = A (q0, q1) * A (q1, q2) * A (q2, q0) / tr;
    chi2 += (freq[c] - K * p) * (freq[c] - K * p) / (K * p);
  }
  EXPECT_LT (chi2, 26.0); // 7 dof, 0.9995 quantile
}

TEST (CircularSampler, EmissionsAndDeterminism)
{
  const CircularGaussianHMM m = randomModel (3, 2, 4);
  std::vector<std::vector<int>> states;
  const MultiSequence a = m.sample (50, 200, 5, &states);
  const MultiSequence b = m.sample (50, 200, 5);
  for (int r = 0; r < 50; ++r)
    ASSERT_EQ (0,
               std::memcmp (a[r].data(), b[r].data(), sizeof (double) * a[r].size()));
  // Per-state sample mean / variance of the emissions.
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero (3, 2), sq = sum;
  Eigen::VectorXd cnt = Eigen::VectorXd::Zero (3);
  for (int r = 0; r < 50; ++r)
    for (int t = 0; t < 200; ++t) {
      const int q = states[r][t];
      sum.row (q) += a[r].col (t).transpose();
      sq.row (q) += a[r].col (t).transpose().array().square().matrix();
      cnt (q) += 1.0;
    }
  for (int j = 0; j < 3; ++j) {
    ASSERT_GT (cnt (j), 500);
    for (int d = 0; d < 2; ++d) {
      const double mean = sum (j, d) / cnt (j);
      const double var = sq (j, d) / cnt (j) - mean * mean;
      const double s = std::sqrt (m.variances() (j, d));
      EXPECT_NEAR (mean, m.means() (j, d), 5 * s / std::sqrt (cnt (j)));
      EXPECT_NEAR (var,
                   m.variances() (j, d),
                   5 * m.variances() (j, d) * std::sqrt (2.0 / cnt (j)));
    }
  }
  EXPECT_TRUE (m.sample (0, 10, 1).empty());
  EXPECT_TRUE (CircularGaussianHMM().sample (2, 10, 1).empty());
}

TEST (CircularViterbi, EqualsBruteForceMaximum)
{
  for (int n = 1; n <= 3; ++n)
    for (int T = 1; T <= 6; ++T) {
      const CircularGaussianHMM m = randomModel (n, 2, 500 + 7 * n + T, 0.3);
      const Ring ring = m.sample (1, T, 900 + T).front();
      const BruteForce bf = bruteForce (m, ring);
      std::vector<int> path;
      const double score = m.viterbi (ring, path);
      EXPECT_NEAR (score, bf.best_log_score, 1e-12 * std::abs (bf.best_log_score))
          << "n=" << n << " T=" << T;
      EXPECT_EQ (path, bf.best_path) << "n=" << n << " T=" << T;
    }
}

TEST (CircularViterbi, CyclicShiftInvariance)
{
  const CircularGaussianHMM m = randomModel (6, 4, 42);
  const Ring ring = m.sample (1, 150, 8).front();
  std::vector<int> path;
  const double score = m.viterbi (ring, path);
  ASSERT_EQ (path.size(), 150u);
  for (int s : {1, 33, 149}) {
    std::vector<int> shifted_path;
    const double shifted = m.viterbi (cyclicShift (ring, s), shifted_path);
    EXPECT_NEAR (shifted, score, 1e-10 * std::abs (score));
    for (int t = 0; t < 150; ++t)
      EXPECT_EQ (shifted_path[t], path[(t + s) % 150]);
  }
  // The Viterbi path is a lower bound of the likelihood (one term of the sum).
  EXPECT_LE (score, m.logLikelihood (ring));
  Ring bad = ring;
  bad (0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ (m.viterbi (bad, path), -std::numeric_limits<double>::infinity());
  EXPECT_TRUE (path.empty());
}
