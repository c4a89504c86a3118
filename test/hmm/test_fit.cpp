// Circular Baum-Welch (method.md §6.3): parameter recovery, monotonicity, degenerate
// input, determinism.

#include <pcl_mchmm/hmm/circular_hmm.h>
#include <pcl_mchmm/registration/assignment.h>

#include <gtest/gtest.h>

#include <Eigen/Core>

#include "hmm/hmm_test_utils.h"
#include "hmm/nearest_centers.h" // the private k-means kernel (src/hmm)

#include <algorithm>
#include <cmath>
#include <cstring>
#include <type_traits>
#include <vector>

using namespace pcl_mchmm::hmm;
using namespace pcl_mchmm::hmm::test;

namespace {

/** N = 6, D = 4, means 6-10 σ apart, a structured A (stay 0.6, next 0.25, the rest
 * spread). */
CircularGaussianHMM
separatedModel ()
{
  const int n = 6;
  Eigen::MatrixXd A = Eigen::MatrixXd::Constant (n, n, 0.15 / 4);
  for (int j = 0; j < n; ++j) {
    A (j, j) = 0.6;
    A (j, (j + 1) % n) = 0.25;
  }
  Eigen::MatrixXd mu (n, 4);
  mu << 0, 0, 0, 0, //
      6, 0, 0, 0,   //
      0, 6, 0, 0,   //
      0, 0, 6, 0,   //
      0, 0, 0, 6,   //
      6, 6, 6, 6;
  Eigen::MatrixXd var (n, 4);
  var << 1.0, 0.5, 1.0, 0.8, //
      0.6, 1.0, 0.9, 1.0,    //
      1.0, 0.7, 0.5, 1.0,    //
      0.9, 1.0, 1.0, 0.6,    //
      1.0, 0.8, 0.7, 1.0,    //
      0.5, 0.5, 1.0, 1.0;
  CircularGaussianHMM m;
  m.setParameters (A, mu, var);
  return m;
}

bool
bitIdentical (const CircularGaussianHMM& a, const CircularGaussianHMM& b)
{
  auto same = [] (const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) {
    return x.rows() == y.rows() && x.cols() == y.cols() &&
           std::memcmp (x.data(), y.data(), sizeof (double) * x.size()) == 0;
  };
  return same (a.transition(), b.transition()) && same (a.means(), b.means()) &&
         same (a.variances(), b.variances());
}

} // namespace

TEST (CircularBaumWelch, VectorisedKMeansStepIsBitIdenticalToTheScalarLoop)
{
#ifdef PCL_MCHMM_AVX2_DISPATCH
  if (!pcl_mchmm::hmm::detail::cpuHasAvx2Fma())
    GTEST_SKIP() << "this CPU has no AVX2";
  std::mt19937_64 rng (17);
  const auto check = [&rng] (auto dimension) {
    constexpr int D = decltype (dimension)::value;
    for (int k : {1, 2, 6}) {
      const int n = 203; // not a multiple of 4: the tail is the caller's
      std::vector<double> pts (D * n), centers (D * k);
      for (double& v : pts)
        v = std::round (4.0 * standardNormal (rng)) / 4.0; // coarse: many ties
      for (double& v : centers)
        v = std::round (4.0 * standardNormal (rng)) / 4.0;
      if (k == 6) // c5 = c0
        std::copy (centers.begin(), centers.begin() + D, centers.begin() + 5 * D);
      std::vector<int> best (n, -1);
      std::vector<double> best_d (n, -1.0);
      const Eigen::Index done = pcl_mchmm::hmm::detail::nearestCentersAvx2<D> (
          pts.data(), n, centers.data(), k, best.data(), best_d.data());
      EXPECT_EQ (done, 200);
      for (Eigen::Index i = 0; i < done; ++i) {
        int b = 0;
        double bd = 0.0;
        for (int c = 0; c < k; ++c) {
          double s = 0.0;
          for (int d = 0; d < D; ++d) {
            const double diff = pts[D * i + d] - centers[D * c + d];
            s += diff * diff;
          }
          if (c == 0 || s < bd) {
            bd = s;
            b = c;
          }
        }
        EXPECT_EQ (best[i], b) << "point " << i << " k " << k << " D " << D;
        EXPECT_EQ (best_d[i], bd); // bit for bit
      }
    }
  };
  check (std::integral_constant<int, 4>());
  check (std::integral_constant<int, 5>());
#else
  GTEST_SKIP() << "no AVX2 dispatch on this platform";
#endif
}

TEST (CircularBaumWelch, RecoversKnownModel)
{
  const CircularGaussianHMM truth = separatedModel();
  std::vector<std::vector<int>> states;
  const MultiSequence rings = truth.sample (15, 150, 2024, &states);
  HMMTrainingSettings settings;
  settings.seed = 7;
  CircularGaussianHMM fit;
  FitReport report;
  ASSERT_TRUE (fitCircularHMM (rings, settings, fit, &report)) << report.message;
  EXPECT_TRUE (report.converged) << report.message;
  ASSERT_TRUE (fit.isValid());

  // Match fitted states to true states (Hungarian on mean distances).
  Eigen::MatrixXd cost (6, 6);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      cost (i, j) = (truth.means().row (i) - fit.means().row (j)).norm();
  std::vector<int> phi;
  pcl_mchmm::registration::AssignmentSettings complete;
  complete.dummy_quantile = -1.0; // every state matched
  ASSERT_TRUE (pcl_mchmm::registration::solveAssignment (cost, phi, nullptr, complete));

  // Empirical statistics of the hidden truth (what a fully-informed estimator would
  // return).
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero (6, 4);
  Eigen::VectorXd count = Eigen::VectorXd::Zero (6);
  Eigen::MatrixXd pairs = Eigen::MatrixXd::Zero (6, 6);
  for (std::size_t r = 0; r < rings.size(); ++r)
    for (int t = 0; t < 150; ++t) {
      const int q = states[r][t];
      sum.row (q) += rings[r].col (t).transpose();
      count (q) += 1.0;
      pairs (q, states[r][(t + 1) % 150]) += 1.0;
    }
  for (int i = 0; i < 6; ++i) {
    ASSERT_GT (count (i), 100);
    for (int d = 0; d < 4; ++d) {
      const double sigma = std::sqrt (truth.variances() (i, d));
      const double fitted = fit.means() (phi[i], d);
      // EM's own error (against the state-informed estimate): within 0.1 σ.
      EXPECT_NEAR (fitted, sum (i, d) / count (i), 0.1 * sigma)
          << "state " << i << " dim " << d;
      // Against the generating value: within 0.1 σ or 4 standard errors of a mean of
      // count(i) samples, whichever is larger (0.1 σ alone is ~2 standard errors here,
      // i.e. luck of the seed).
      EXPECT_NEAR (fitted,
                   truth.means() (i, d),
                   std::max (0.1 * sigma, 4.0 * sigma / std::sqrt (count (i))));
    }
    for (int k = 0; k < 6; ++k) {
      const double fitted = fit.transition() (phi[i], phi[k]);
      const double empirical = pairs (i, k) / count (i);
      EXPECT_NEAR (fitted, empirical, 0.05) << i << "->" << k;
      const double p = truth.transition() (i, k);
      EXPECT_NEAR (
          fitted, p, std::max (0.05, 4.0 * std::sqrt (p * (1 - p) / count (i))))
          << i << "->" << k;
    }
  }
  // The fitted model explains the data at least as well as the truth (it is the ML
  // estimate).
  EXPECT_GE (report.log_likelihood, truth.logLikelihood (rings) - 1e-6);
  EXPECT_NEAR (report.log_likelihood,
               fit.logLikelihood (rings),
               1e-9 * std::abs (report.log_likelihood));
}

TEST (CircularBaumWelch, LikelihoodNeverDecreases)
{
  // Overlapping states so that EM takes many iterations, on both the fixed (6, 4) and
  // dynamic kernels.
  for (auto [n, dim] : {std::pair<int, int>{6, 4}, std::pair<int, int>{3, 2}}) {
    const CircularGaussianHMM truth = randomModel (n, dim, 99 + n, 0.5);
    const MultiSequence rings = truth.sample (10, 100, 5);
    HMMTrainingSettings settings;
    settings.num_states = n;
    settings.restarts = 1;
    settings.tolerance = 0.0; // run all iterations
    settings.max_iterations = 60;
    CircularGaussianHMM fit;
    FitReport report;
    ASSERT_TRUE (fitCircularHMM (rings, settings, fit, &report)) << report.message;
    ASSERT_EQ (report.log_likelihood_trace.size(), 61u);
    const double scale = std::abs (report.log_likelihood);
    for (std::size_t i = 1; i < report.log_likelihood_trace.size(); ++i)
      EXPECT_GE (report.log_likelihood_trace[i],
                 report.log_likelihood_trace[i - 1] - 1e-9 * scale)
          << "iteration " << i;
    EXPECT_LE (report.max_decrease, 1e-9 * scale);
    EXPECT_GT (report.log_likelihood_trace.back(), report.log_likelihood_trace.front());
  }
}

TEST (CircularBaumWelch, DeterministicBitIdentical)
{
  for (auto [n, dim] : {std::pair<int, int>{6, 4}, std::pair<int, int>{3, 2}}) {
    const CircularGaussianHMM truth = randomModel (n, dim, 3);
    const MultiSequence rings = truth.sample (8, 60, 11);
    HMMTrainingSettings settings;
    settings.num_states = n;
    settings.seed = 12345;
    CircularGaussianHMM a, b;
    FitReport ra, rb;
    ASSERT_TRUE (fitCircularHMM (rings, settings, a, &ra));
    ASSERT_TRUE (fitCircularHMM (rings, settings, b, &rb));
    EXPECT_TRUE (bitIdentical (a, b));
    EXPECT_EQ (std::memcmp (&ra.log_likelihood, &rb.log_likelihood, sizeof (double)),
               0);
    EXPECT_EQ (ra.iterations, rb.iterations);
    // A different seed is allowed to (and here does) take a different path through
    // k-means++.
    settings.seed = 54321;
    CircularGaussianHMM c;
    ASSERT_TRUE (fitCircularHMM (rings, settings, c));
    EXPECT_TRUE (c.isValid());
  }
}

TEST (CircularBaumWelch, DegenerateDataGivesValidFlooredModel)
{
  HMMTrainingSettings settings;
  // 1. Every observation identical.
  MultiSequence constant (3, Ring::Constant (4, 50, 0.25));
  CircularGaussianHMM m;
  FitReport report;
  ASSERT_TRUE (fitCircularHMM (constant, settings, m, &report)) << report.message;
  ASSERT_TRUE (m.isValid());
  EXPECT_TRUE (m.transition().allFinite() && m.means().allFinite() &&
               m.variances().allFinite());
  EXPECT_TRUE (std::isfinite (report.log_likelihood));
  EXPECT_GE (m.variances().minCoeff(), settings.variance_floor_absolute);
  EXPECT_LT ((m.means().array() - 0.25).abs().maxCoeff(), 1e-12);
  EXPECT_LT ((m.transition().rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-12);
  // 2. One feature constant, the others varying: the floor of that feature is the
  // absolute one.
  const CircularGaussianHMM truth = randomModel (6, 4, 9);
  MultiSequence rings = truth.sample (5, 80, 3);
  for (Ring& r : rings)
    r.row (2).setConstant (-1.0);
  ASSERT_TRUE (fitCircularHMM (rings, settings, m, &report)) << report.message;
  EXPECT_TRUE (m.variances().allFinite());
  EXPECT_NEAR (
      m.variances().col (2).maxCoeff(), settings.variance_floor_absolute, 1e-18);
  // 3. Only two distinct values (fewer than the states) in a single ring.
  Ring two (4, 30);
  for (int t = 0; t < 30; ++t)
    two.col (t).setConstant (t % 2 ? 1.0 : -1.0);
  ASSERT_TRUE (fitCircularHMM (MultiSequence{two}, settings, m, &report))
      << report.message;
  EXPECT_TRUE (m.isValid());
  EXPECT_TRUE (std::isfinite (m.logLikelihood (two)));
  // 4. The data-variance override sets the floor.
  settings.data_variance = Eigen::VectorXd::Constant (4, 100.0);
  ASSERT_TRUE (fitCircularHMM (constant, settings, m, &report));
  EXPECT_NEAR (m.variances().minCoeff(), 1.0, 1e-12); // ρ·Var = 1e-2·100
  // 5. Rings of different lengths and an empty ring (ignored).
  settings = HMMTrainingSettings();
  MultiSequence mixed = truth.sample (3, 40, 8);
  mixed.push_back (truth.sample (1, 7, 9).front());
  mixed.push_back (Ring (4, 0));
  ASSERT_TRUE (fitCircularHMM (mixed, settings, m, &report)) << report.message;
  EXPECT_TRUE (std::isfinite (report.log_likelihood));
}

TEST (CircularBaumWelch, InvalidInputIsRejectedWithAMessage)
{
  const CircularGaussianHMM truth = randomModel (6, 4, 1);
  const CircularGaussianHMM before = randomModel (2, 1, 2);
  HMMTrainingSettings settings;
  auto rejected = [&] (const MultiSequence& rings,
                       const HMMTrainingSettings& s,
                       const std::string& expected) {
    CircularGaussianHMM m = before;
    FitReport report;
    const bool ok = fitCircularHMM (rings, s, m, &report);
    EXPECT_FALSE (ok) << expected;
    EXPECT_NE (report.message.find (expected), std::string::npos) << report.message;
    EXPECT_TRUE (bitIdentical (m, before)) << "model changed on failure";
    return !ok;
  };
  rejected ({}, settings, "no rings");
  rejected ({Ring (4, 0), Ring (4, 0)}, settings, "empty");
  MultiSequence nan = truth.sample (3, 20, 1);
  nan[1](2, 5) = std::numeric_limits<double>::quiet_NaN();
  rejected (nan, settings, "NaN");
  MultiSequence inf = truth.sample (3, 20, 1);
  inf[2](0, 0) = std::numeric_limits<double>::infinity();
  rejected (inf, settings, "NaN or Inf");
  MultiSequence mismatch = truth.sample (2, 20, 1);
  mismatch.push_back (Ring::Zero (3, 20));
  rejected (mismatch, settings, "dimension");
  rejected ({Ring::Zero (4, 5)}, settings, "too few observations");
  HMMTrainingSettings bad = settings;
  bad.num_states = 0;
  rejected (truth.sample (2, 20, 1), bad, "num_states");
  bad = settings;
  bad.variance_floor_absolute = 0.0;
  rejected (truth.sample (2, 20, 1), bad, "variance_floor_absolute");
  bad = settings;
  bad.data_variance = Eigen::VectorXd::Ones (3);
  rejected (truth.sample (2, 20, 1), bad, "data_variance");
  // Without a report pointer: still false, no crash.
  CircularGaussianHMM m;
  EXPECT_FALSE (fitCircularHMM ({}, settings, m));
}
