// Scaled matrix forward-backward (method.md §6.2) against brute-force enumeration and a
// log-domain oracle; invariances of the circular likelihood; log tr(A^T); the
// normalised density.

#include <pcl_mchmm/hmm/circular_hmm.h>

#include <gtest/gtest.h>

#include <Eigen/Core>

#include "hmm/forward_backward.h" // the private kernel (src/hmm)
#include "hmm/hmm_test_utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

using namespace pcl_mchmm::hmm;
using namespace pcl_mchmm::hmm::test;

namespace {

Ring
randomRing (int dim, int T, std::uint64_t seed, double scale = 2.0)
{
  std::mt19937_64 rng (seed);
  Ring r (dim, T);
  for (int t = 0; t < T; ++t)
    for (int d = 0; d < dim; ++d)
      r (d, t) = scale * standardNormal (rng);
  return r;
}

/** The AVX2 kernels (emissions, forward, backward) of the fixed-size <6, D> kernel
 * against its portable code on one ring: likelihood, posteriors and the ξ sums. */
template <int D>
void
expectAvx2MatchesPortable (const CircularGaussianHMM& m, const Ring& ring)
{
  const int T = static_cast<int> (ring.cols());
  detail::ForwardBackwardKernel<6, D> portable, avx2;
  portable.setUseAvx2 (false);
  portable.setModel (m);
  avx2.setModel (m);
  portable.computeEmissions (ring);
  avx2.computeEmissions (ring);
  const double l_portable = portable.forward (T, true);
  const double l_avx2 = avx2.forward (T, true);
  ASSERT_TRUE (std::isfinite (l_portable));
  EXPECT_NEAR (l_avx2, l_portable, 1e-12 * std::abs (l_portable));
  // The stored F̃_t feed the backward pass: the posteriors agree as well.
  Eigen::MatrixXd g_portable (6, T), g_avx2 (6, T);
  Eigen::Matrix<double, 6, 6> xi_portable = Eigen::Matrix<double, 6, 6>::Zero(),
                              xi_avx2 = Eigen::Matrix<double, 6, 6>::Zero();
  portable.backward (T, g_portable, xi_portable, nullptr);
  avx2.backward (T, g_avx2, xi_avx2, nullptr);
  EXPECT_LT ((g_avx2 - g_portable).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT ((xi_avx2 - xi_portable).cwiseAbs().maxCoeff(),
             1e-12 * xi_portable.cwiseAbs().maxCoeff());
}

} // namespace

TEST (CircularForwardBackward, MatchesBruteForceEnumeration)
{
  int cases = 0;
  for (int n = 1; n <= 3; ++n)
    for (int T = 1; T <= 6; ++T)
      for (int dim : {1, 2}) {
        const CircularGaussianHMM m = randomModel (n, dim, 100 + 10 * n + T + dim, 0.5);
        const Ring ring = randomRing (dim, T, 7 * T + n + 3 * dim);
        const BruteForce bf = bruteForce (m, ring);
        RingPosteriors post;
        ASSERT_TRUE (computePosteriors (m, ring, post));
        const double ll_bf = std::log (bf.likelihood);
        EXPECT_NEAR (m.logLikelihood (ring), ll_bf, 1e-12 * std::abs (ll_bf) + 1e-14)
            << "n=" << n << " T=" << T;
        EXPECT_NEAR (post.log_likelihood, ll_bf, 1e-12 * std::abs (ll_bf) + 1e-14);
        EXPECT_LT (maxRelativeError (post.gamma, bf.gamma, 1e-3), 1e-12)
            << "n=" << n << " T=" << T;
        ASSERT_EQ (static_cast<int> (post.xi.size()), T);
        for (int t = 0; t < T; ++t) // includes the wrap-around term xi[T-1]
          EXPECT_LT (maxRelativeError (post.xi[t], bf.xi[t], 1e-3), 1e-12)
              << "n=" << n << " T=" << T << " t=" << t;
        ++cases;
      }
  EXPECT_EQ (cases, 36);
}

TEST (CircularForwardBackward, PosteriorConsistencyIdentities)
{
  const CircularGaussianHMM m = randomModel (6, 4, 11);
  const Ring ring = m.sample (1, 40, 5).front();
  RingPosteriors p;
  ASSERT_TRUE (computePosteriors (m, ring, p));
  const int T = 40;
  for (int t = 0; t < T; ++t) {
    EXPECT_NEAR (p.gamma.col (t).sum(), 1.0, 1e-13);
    // Σ_k ξ_t(j,k) = γ_t(j) (t = T included thanks to the wrap term), Σ_j ξ_t(j,k) =
    // γ_{t+1}(k)
    EXPECT_LT ((p.xi[t].rowwise().sum() - p.gamma.col (t)).cwiseAbs().maxCoeff(),
               1e-13);
    EXPECT_LT ((p.xi[t].colwise().sum().transpose() - p.gamma.col ((t + 1) % T))
                   .cwiseAbs()
                   .maxCoeff(),
               1e-13);
  }
}

TEST (CircularForwardBackward, LogDomainOracleOnLongRings)
{
  for (int T : {150, 2000}) {
    const CircularGaussianHMM m =
        randomModel (6, 4, 21 + T); // fixed-size (6, 4) kernel
    const Ring ring = m.sample (1, T, 99).front();
    const LogDomainResult oracle = logDomainForwardBackward (m, ring);
    RingPosteriors p;
    ASSERT_TRUE (computePosteriors (m, ring, p));
    EXPECT_NEAR (m.logLikelihood (ring),
                 oracle.log_likelihood,
                 1e-12 * std::abs (oracle.log_likelihood))
        << "T=" << T;
    EXPECT_NEAR (p.log_likelihood,
                 oracle.log_likelihood,
                 1e-12 * std::abs (oracle.log_likelihood));
    // The oracle's log F_t, log G_t carry an absolute rounding of ~eps·|log P| (|log P|
    // ~ 1e4 at T = 2000) that exp() turns into a relative error of γ; the scaled
    // version works on O(1) numbers.
    EXPECT_LT ((p.gamma - oracle.gamma).cwiseAbs().maxCoeff(), T < 1000 ? 1e-11 : 1e-9)
        << "T=" << T;
  }
  // The dynamic kernel (N = 3, D = 2) on a long ring with far-out observations (strong
  // underflow of b_t).
  const CircularGaussianHMM m = randomModel (3, 2, 5);
  const Ring ring = randomRing (2, 2000, 3, 8.0);
  const LogDomainResult oracle = logDomainForwardBackward (m, ring);
  EXPECT_NEAR (m.logLikelihood (ring),
               oracle.log_likelihood,
               1e-12 * std::abs (oracle.log_likelihood));
}

TEST (CircularForwardBackward, Avx2KernelsAgreeWithThePortableOnes)
{
  if (!detail::cpuHasAvx2Fma())
    GTEST_SKIP() << "this CPU has no AVX2 + FMA";
  int compared = 0;
  for (int seed = 0; seed < 6; ++seed)
    for (int T : {1, 2, 37, 150, 2000}) {
      // Emissions, forward and backward, for 4 features (a 4 x 4 transpose) and 5
      // (strided loads, the default's five rows). Sampled rings, and far-out
      // observations (strong emission underflow); T = 1, 2, 37, 150 also run the
      // scalar emission tail.
      SCOPED_TRACE ("seed " + std::to_string (seed) + " T " + std::to_string (T));
      const CircularGaussianHMM m4 = randomModel (6, 4, 300 + seed);
      expectAvx2MatchesPortable<4> (m4,
                                    seed % 2 == 0 ? m4.sample (1, T, 7 + seed).front()
                                                  : randomRing (4, T, seed, 8.0));
      const CircularGaussianHMM m5 = randomModel (6, 5, 400 + seed);
      expectAvx2MatchesPortable<5> (m5,
                                    seed % 2 == 0 ? m5.sample (1, T, 7 + seed).front()
                                                  : randomRing (5, T, seed, 8.0));
      ++compared;
    }
  EXPECT_EQ (compared, 30);
}

TEST (CircularForwardBackward, SixByFiveKernelAgreesWithTheLogDomainOracle)
{
  // N = 6, D = 5 (the default's five observation rows) runs the fixed-size kernel:
  // likelihood and posteriors against the log-domain oracle and the dynamic kernel
  // (its AVX2 code against its portable code: Avx2KernelsAgreeWithThePortableOnes).
  int compared = 0;
  for (int seed = 0; seed < 4; ++seed)
    for (int T : {1, 37, 150}) {
      const CircularGaussianHMM m = randomModel (6, 5, 500 + seed);
      const Ring ring = seed % 2 == 0 ? m.sample (1, T, 3 + seed).front()
                                      : randomRing (5, T, seed, 8.0);
      const LogDomainResult oracle = logDomainForwardBackward (m, ring);
      EXPECT_NEAR (m.logLikelihood (ring),
                   oracle.log_likelihood,
                   1e-12 * std::abs (oracle.log_likelihood))
          << "seed " << seed << " T " << T;
      RingPosteriors p;
      ASSERT_TRUE (computePosteriors (m, ring, p));
      // The oracle's absolute log rounding (~eps |log P|) becomes a relative error of
      // γ.
      EXPECT_LT ((p.gamma - oracle.gamma).cwiseAbs().maxCoeff(),
                 1e-14 * std::max (1.0, std::abs (oracle.log_likelihood)) + 1e-12);
      detail::ForwardBackwardKernel<Eigen::Dynamic, Eigen::Dynamic> dynamic;
      dynamic.setUseAvx2 (false);
      dynamic.setModel (m);
      dynamic.computeEmissions (ring);
      const double l_dynamic = dynamic.forward (T, false);
      EXPECT_NEAR (m.logLikelihood (ring), l_dynamic, 1e-12 * std::abs (l_dynamic));
      ++compared;
    }
  EXPECT_EQ (compared, 12);
}

TEST (CircularForwardBackward, PairedForwardIsBitIdenticalToTwoSingleOnes)
{
  // The AVX2 pair kernel and, where the CPU has it, the AVX-512 one against two
  // single-ring AVX2 passes, bit for bit.
  if (!detail::cpuHasAvx2Fma())
    GTEST_SKIP() << "this CPU has no AVX2 + FMA";
  std::vector<bool> widths = {false};
  if (detail::cpuHasAvx512())
    widths.push_back (true);
  else
    std::cout << "[ INFO     ] no AVX-512F: the AVX-512 pair kernel is not tested\n";
  int compared = 0;
  for (int seed = 0; seed < 4; ++seed)
    for (int T : {1, 2, 37, 150, 2000}) {
      const CircularGaussianHMM m = randomModel (6, 4, 500 + seed);
      const Ring r1 = m.sample (1, T, 11 + seed).front();
      const Ring r2 = seed % 2 == 0 ? m.sample (1, T, 31 + seed).front()
                                    : randomRing (4, T, seed, 8.0);
      detail::ForwardBackwardKernel<6, 4> a, b;
      a.setModel (m);
      b.setModel (m);
      a.computeEmissions (r1);
      const double single1 = a.forward (T, false);
      b.computeEmissions (r2);
      const double single2 = b.forward (T, false);
      ASSERT_TRUE (std::isfinite (single1) && std::isfinite (single2));
      for (const bool wide : widths) {
        a.setUseAvx512 (wide);
        b.setUseAvx512 (wide);
        double paired1 = 0.0, paired2 = 0.0;
        a.forwardPair (b, T, paired1, paired2);
        EXPECT_EQ (paired1, single1) << "seed " << seed << " T " << T << " " << wide;
        EXPECT_EQ (paired2, single2) << "seed " << seed << " T " << T << " " << wide;
        ++compared;
      }
    }
  EXPECT_EQ (compared, 20 * static_cast<int> (widths.size()));
  // Whole multi-ring likelihoods (paired internally) against ring-by-ring sums.
  const CircularGaussianHMM m = randomModel (6, 4, 9);
  MultiSequence rings = m.sample (5, 150, 3);
  rings.push_back (m.sample (1, 90, 4).front()); // an odd length at the end
  double by_ring = 0.0;
  for (const Ring& r : rings)
    by_ring += m.logLikelihood (r, true);
  EXPECT_NEAR (m.logLikelihood (rings, true), by_ring, 1e-12 * std::abs (by_ring));
}

TEST (CircularForwardBackward, VectorisedExpIsBitIdenticalToTheScalarOne)
{
  // The array versions (AVX-512, AVX2 and SSE2) against expNonPositive,
  // bit for bit, over [-800, 0] with the clamp boundary, 0 and -inf; an odd count
  // exercises every tail.
  std::vector<double> x;
  std::mt19937_64 rng (3);
  std::uniform_real_distribution<double> u (-800.0, 0.0);
  for (int i = 0; i < 10001; ++i)
    x.push_back (u (rng));
  for (double v : {0.0,
                   -0.0,
                   -1e-300,
                   -708.0,
                   -708.0000001,
                   -707.9999999,
                   -745.2,
                   -std::numeric_limits<double>::infinity()})
    x.push_back (v);
  const Eigen::Index n = static_cast<Eigen::Index> (x.size());
  auto expectScalarBits =
      [&] (const std::vector<double>& y, Eigen::Index done, const char* path) {
        for (Eigen::Index i = 0; i < done; ++i) {
          const double e = detail::expNonPositive (x[i]);
          EXPECT_EQ (std::memcmp (&e, &y[i], sizeof (double)), 0)
              << path << ": x = " << x[i];
        }
      };
  std::vector<double> y = x;
  detail::expNonPositiveArray (y.data(), n); // the dispatched path, every tail
  expectScalarBits (y, n, "dispatched");
  // Each vector width on its own (the dispatcher runs only the widest one).
  if (detail::cpuHasAvx2Fma()) {
    y = x;
    const Eigen::Index done = detail::expNonPositiveArrayAvx2 (y.data(), n);
    EXPECT_EQ (done, n - n % 4);
    expectScalarBits (y, done, "AVX2");
  }
  if (detail::cpuHasAvx512()) {
    y = x;
    const Eigen::Index done = detail::expNonPositiveArrayAvx512 (y.data(), n);
    EXPECT_EQ (done, n - n % 8);
    expectScalarBits (y, done, "AVX-512");
  }
}

TEST (CircularForwardBackward, SufficientStatisticsMatchPosteriors)
{
  const CircularGaussianHMM m = randomModel (6, 4, 8);
  const MultiSequence rings = m.sample (4, 30, 17);
  SufficientStatistics stats;
  ASSERT_TRUE (computeSufficientStatistics (m, rings, stats));
  Eigen::MatrixXd xi_sum = Eigen::MatrixXd::Zero (6, 6);
  Eigen::VectorXd gamma_sum = Eigen::VectorXd::Zero (6);
  Eigen::MatrixXd weighted = Eigen::MatrixXd::Zero (6, 4);
  double ll = 0.0;
  for (const Ring& r : rings) {
    RingPosteriors p;
    ASSERT_TRUE (computePosteriors (m, r, p));
    for (const auto& x : p.xi)
      xi_sum += x;
    gamma_sum += p.gamma.rowwise().sum();
    weighted += p.gamma * r.transpose();
    ll += p.log_likelihood;
  }
  EXPECT_NEAR (stats.log_likelihood, ll, 1e-12 * std::abs (ll));
  EXPECT_LT ((stats.transitions - xi_sum).cwiseAbs().maxCoeff(), 1e-11);
  EXPECT_LT ((stats.occupancy - gamma_sum).cwiseAbs().maxCoeff(), 1e-11);
  EXPECT_LT ((stats.weighted_sum - weighted).cwiseAbs().maxCoeff(), 1e-10);
  // Σ_k Ξ_jk = Γ_j: the wrap-around ξ_T closes the count.
  EXPECT_LT (
      (stats.transitions.rowwise().sum() - stats.occupancy).cwiseAbs().maxCoeff(),
      1e-11);
  EXPECT_NEAR (stats.occupancy.sum(), 120.0, 1e-11);
}

TEST (CircularLikelihood, CyclicShiftAndRingPermutationInvariance)
{
  for (auto [n, dim] : {std::pair<int, int>{6, 4}, std::pair<int, int>{3, 2}}) {
    const CircularGaussianHMM m = randomModel (n, dim, 31 + n);
    MultiSequence rings = m.sample (5, 150, 3);
    const double ll = m.logLikelihood (rings[0]);
    for (int s : {1, 17, 75, 149}) {
      EXPECT_NEAR (
          m.logLikelihood (cyclicShift (rings[0], s)), ll, 1e-10 * std::abs (ll));
      EXPECT_NEAR (m.logLikelihood (cyclicShift (rings[0], s), true),
                   m.logLikelihood (rings[0], true),
                   1e-10 * std::abs (ll));
    }
    const double total = m.logLikelihood (rings);
    MultiSequence permuted = {rings[3], rings[0], rings[4], rings[2], rings[1]};
    EXPECT_NEAR (m.logLikelihood (permuted), total, 1e-10 * std::abs (total));
    double sum = 0.0;
    for (const Ring& r : rings)
      sum += m.logLikelihood (r);
    EXPECT_NEAR (total, sum, 1e-12 * std::abs (total));
  }
}

TEST (CircularLikelihood, LogTraceTransitionPowerMatchesDirectPower)
{
  const CircularGaussianHMM m = randomModel (4, 1, 3, 3.0);
  Eigen::MatrixXd P = Eigen::MatrixXd::Identity (4, 4);
  for (int T = 1; T <= 40; ++T) {
    P = P * m.transition();
    EXPECT_NEAR (m.logTraceTransitionPower (T), std::log (P.trace()), 1e-13)
        << "T=" << T;
  }
  // A sticky chain: tr(A^150) ≈ 1 + 3·0.99^150-ish, clearly > 1.
  CircularGaussianHMM sticky;
  Eigen::MatrixXd A = Eigen::MatrixXd::Constant (4, 4, 0.01 / 3);
  A.diagonal().setConstant (0.99);
  ASSERT_TRUE (sticky.setParameters (
      A, Eigen::MatrixXd::Zero (4, 1), Eigen::MatrixXd::Ones (4, 1)));
  // eigenvalues: 1 and (0.99 - 0.01/3) three times
  const double lambda = 0.99 - 0.01 / 3.0;
  EXPECT_NEAR (sticky.logTraceTransitionPower (150),
               std::log (1.0 + 3.0 * std::pow (lambda, 150)),
               1e-12);
  // 17 squarings: the relative error of A^T grows like T·eps.
  EXPECT_NEAR (sticky.logTraceTransitionPower (100000),
               std::log (1.0 + 3.0 * std::pow (lambda, 100000)),
               1e-10);
  // A pure 2-cycle has tr(A^T) = 0 for odd T and 2 for even T.
  CircularGaussianHMM cycle;
  Eigen::MatrixXd C (2, 2);
  C << 0, 1, 1, 0;
  ASSERT_TRUE (cycle.setParameters (
      C, Eigen::MatrixXd::Zero (2, 1), Eigen::MatrixXd::Ones (2, 1)));
  EXPECT_EQ (cycle.logTraceTransitionPower (151),
             -std::numeric_limits<double>::infinity());
  EXPECT_NEAR (cycle.logTraceTransitionPower (150), std::log (2.0), 1e-15);
  // ... and such a chain gives an odd ring probability 0: -inf, not NaN.
  const Ring odd = Ring::Zero (1, 5);
  EXPECT_EQ (cycle.logLikelihood (odd), -std::numeric_limits<double>::infinity());
  EXPECT_EQ (cycle.logLikelihood (odd, true), -std::numeric_limits<double>::infinity());
}

TEST (CircularLikelihood, NormalisedDensityIntegratesToOne)
{
  // N = 3, D = 1, T = 2: ∫∫ P_circ(o1, o2) do1 do2 = tr(A²) ≠ 1, and P_norm = P_circ /
  // tr(A²) integrates to 1. Midpoint rule on [-12, 12]² (the Gaussian tails beyond are
  // < 1e-20).
  Eigen::MatrixXd A (3, 3);
  A << 0.9, 0.05, 0.05, 0.1, 0.8, 0.1, 0.02, 0.08, 0.9;
  Eigen::MatrixXd mu (3, 1), var (3, 1);
  mu << -2.0, 0.5, 2.5;
  var << 0.5, 1.0, 0.7;
  CircularGaussianHMM m;
  ASSERT_TRUE (m.setParameters (A, mu, var));
  const int grid = 300;
  const double lo = -12.0, h = 24.0 / grid;
  double raw = 0.0, normalised = 0.0;
  Ring ring (1, 2);
  for (int a = 0; a < grid; ++a)
    for (int b = 0; b < grid; ++b) {
      ring (0, 0) = lo + (a + 0.5) * h;
      ring (0, 1) = lo + (b + 0.5) * h;
      raw += std::exp (m.logLikelihood (ring)) * h * h;
      normalised += std::exp (m.logLikelihood (ring, true)) * h * h;
    }
  const double tr = (A * A).trace();
  EXPECT_GT (tr, 1.5); // the unnormalised density is far from normalised here
  EXPECT_NEAR (raw, tr, 1e-6);
  EXPECT_NEAR (normalised, 1.0, 1e-6);
}

TEST (CircularLikelihood, InvalidInputGivesMinusInfinityNotNaN)
{
  const CircularGaussianHMM m = randomModel (3, 2, 1);
  const double ninf = -std::numeric_limits<double>::infinity();
  EXPECT_EQ (m.logLikelihood (Ring (3, 10)),
             ninf); // wrong dimension (uninitialised content unused)
  EXPECT_EQ (m.logLikelihood (Ring (2, 0)), ninf);
  Ring bad = Ring::Zero (2, 5);
  bad (1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ (m.logLikelihood (bad), ninf);
  EXPECT_EQ (CircularGaussianHMM().logLikelihood (Ring::Zero (2, 5)), ninf);
  RingPosteriors p;
  EXPECT_FALSE (computePosteriors (m, bad, p));
  SufficientStatistics s;
  EXPECT_FALSE (computeSufficientStatistics (m, MultiSequence{bad}, s));
  // The fixed-size (6, 4) kernel, one bad value among valid rings: NaN and ±inf.
  const CircularGaussianHMM m6 = randomModel (6, 4, 2);
  for (double v : {std::numeric_limits<double>::quiet_NaN(),
                   std::numeric_limits<double>::infinity(),
                   -std::numeric_limits<double>::infinity()}) {
    MultiSequence rings = m6.sample (3, 40, 5);
    rings[1](2, 17) = v;
    EXPECT_EQ (m6.logLikelihood (rings), ninf) << v;
    EXPECT_EQ (m6.logLikelihood (rings[1], true), ninf) << v;
  }
  // Far-out observations underflow every emission: still finite (scaled), no NaN.
  const Ring far = Ring::Constant (2, 20, 1e3);
  EXPECT_TRUE (std::isfinite (m.logLikelihood (far)));
  EXPECT_TRUE (computePosteriors (m, far, p));
  EXPECT_TRUE (p.gamma.allFinite());
}

TEST (CircularGaussianHMM, SetParametersValidates)
{
  CircularGaussianHMM m (2, 1);
  ASSERT_TRUE (m.isValid());
  std::string error;
  Eigen::MatrixXd A (2, 2);
  A << 0.5, 0.5, 0.3, 0.6;
  EXPECT_FALSE (m.setParameters (
      A, Eigen::MatrixXd::Zero (2, 1), Eigen::MatrixXd::Ones (2, 1), &error));
  EXPECT_NE (error.find ("sums to"), std::string::npos);
  A << 0.5, 0.5, 0.4, 0.6;
  EXPECT_FALSE (m.setParameters (
      A, Eigen::MatrixXd::Zero (2, 1), Eigen::MatrixXd::Zero (2, 1), &error));
  EXPECT_FALSE (m.setParameters (
      A, Eigen::MatrixXd::Zero (3, 1), Eigen::MatrixXd::Ones (3, 1), &error));
  Eigen::MatrixXd mu = Eigen::MatrixXd::Zero (2, 1);
  mu (0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE (m.setParameters (A, mu, Eigen::MatrixXd::Ones (2, 1), &error));
  // The model is unchanged by the failures.
  EXPECT_DOUBLE_EQ (m.transition() (1, 0), 0.5);
  EXPECT_TRUE (m.setParameters (
      A, Eigen::MatrixXd::Zero (2, 1), Eigen::MatrixXd::Ones (2, 1), &error));
  EXPECT_DOUBLE_EQ (m.transition() (1, 0), 0.4);
  EXPECT_FALSE (CircularGaussianHMM().isValid());
}
