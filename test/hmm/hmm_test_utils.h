#pragma once

// Test oracles for the circular HMM: brute-force path enumeration (small N, T), a
// log-domain forward-backward (log-sum-exp, no scaling), random models. Independent of
// the library's kernels: they share nothing but the model accessors.

#include <pcl_mchmm/hmm/circular_hmm.h>
#include <pcl_mchmm/hmm/random.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace pcl_mchmm {
namespace hmm {
namespace test {

inline double
logEmission (const CircularGaussianHMM& m, int j, const Eigen::VectorXd& o)
{
  long double s = 0.0L;
  for (int d = 0; d < m.dimension(); ++d) {
    const long double v = m.variances() (j, d);
    const long double diff = o (d) - m.means() (j, d);
    s += std::log (2.0L * 3.14159265358979323846264338327950288L * v) + diff * diff / v;
  }
  return static_cast<double> (-0.5L * s);
}

/** A random valid model: rows of A from uniforms + a diagonal boost, means in [-2, 2],
 * variances in [0.3, 1.5]. */
inline CircularGaussianHMM
randomModel (int n, int dim, std::uint64_t seed, double diagonal_boost = 1.0)
{
  std::mt19937_64 rng (seed);
  Eigen::MatrixXd A (n, n), mu (n, dim), var (n, dim);
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < n; ++k)
      A (j, k) = 0.05 + uniform01 (rng) + (j == k ? diagonal_boost : 0.0);
    A.row (j) /= A.row (j).sum();
    for (int d = 0; d < dim; ++d) {
      mu (j, d) = -2.0 + 4.0 * uniform01 (rng);
      var (j, d) = 0.3 + 1.2 * uniform01 (rng);
    }
  }
  CircularGaussianHMM m;
  m.setParameters (A, mu, var);
  return m;
}

/** Brute force over all N^T closed state paths (long double accumulation). */
struct BruteForce {
  double likelihood = 0.0;         ///< P_circ (not log)
  Eigen::MatrixXd gamma;           ///< N x T
  std::vector<Eigen::MatrixXd> xi; ///< T of N x N, xi[T-1] = wrap
  double best_log_score = -std::numeric_limits<double>::infinity();
  std::vector<int> best_path;
};

inline BruteForce
bruteForce (const CircularGaussianHMM& m, const Ring& ring)
{
  const int n = m.numStates();
  const int T = static_cast<int> (ring.cols());
  std::vector<std::vector<long double>> b (T, std::vector<long double> (n));
  std::vector<std::vector<double>> logb (T, std::vector<double> (n));
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < n; ++j) {
      logb[t][j] = logEmission (m, j, ring.col (t));
      b[t][j] = std::exp (static_cast<long double> (logb[t][j]));
    }
  std::vector<std::vector<long double>> gamma (T, std::vector<long double> (n, 0.0L));
  std::vector<std::vector<long double>> xi (T, std::vector<long double> (n * n, 0.0L));
  long double total = 0.0L;
  BruteForce out;
  std::vector<int> q (T, 0);
  long long count = 1;
  for (int t = 0; t < T; ++t)
    count *= n;
  for (long long c = 0; c < count; ++c) {
    long long x = c;
    for (int t = 0; t < T; ++t) {
      q[t] = static_cast<int> (x % n);
      x /= n;
    }
    long double w = 1.0L;
    double log_w = 0.0;
    for (int t = 0; t < T; ++t) {
      const int next = q[(t + 1) % T];
      w *= b[t][q[t]] * static_cast<long double> (m.transition() (q[t], next));
      log_w += logb[t][q[t]] + std::log (m.transition() (q[t], next));
    }
    total += w;
    for (int t = 0; t < T; ++t) {
      gamma[t][q[t]] += w;
      xi[t][q[t] * n + q[(t + 1) % T]] += w;
    }
    if (log_w > out.best_log_score) {
      out.best_log_score = log_w;
      out.best_path = q;
    }
  }
  out.likelihood = static_cast<double> (total);
  out.gamma.resize (n, T);
  out.xi.assign (T, Eigen::MatrixXd (n, n));
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < n; ++j) {
      out.gamma (j, t) = static_cast<double> (gamma[t][j] / total);
      for (int k = 0; k < n; ++k)
        out.xi[t](j, k) = static_cast<double> (xi[t][j * n + k] / total);
    }
  return out;
}

inline double
logSumExp (const std::vector<double>& v)
{
  const double m = *std::max_element (v.begin(), v.end());
  if (!std::isfinite (m))
    return m;
  double s = 0.0;
  for (double x : v)
    s += std::exp (x - m);
  return m + std::log (s);
}

/** Log-domain circular forward-backward (method.md §6.2, unscaled, log-sum-exp). */
struct LogDomainResult {
  double log_likelihood = 0.0;
  Eigen::MatrixXd gamma; ///< N x T
};

inline LogDomainResult
logDomainForwardBackward (const CircularGaussianHMM& m, const Ring& ring)
{
  const int n = m.numStates();
  const int T = static_cast<int> (ring.cols());
  const double ninf = -std::numeric_limits<double>::infinity();
  Eigen::MatrixXd ell (n, T);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < n; ++j)
      ell (j, t) = logEmission (m, j, ring.col (t));
  const Eigen::MatrixXd log_a = m.transition().array().log().matrix();
  // logF[t](i, j): start state i, state j at t.
  std::vector<Eigen::MatrixXd> logF (T, Eigen::MatrixXd::Constant (n, n, ninf));
  for (int i = 0; i < n; ++i)
    logF[0](i, i) = ell (i, 0);
  std::vector<double> terms (n);
  for (int t = 1; t < T; ++t)
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < n; ++k) {
        for (int j = 0; j < n; ++j)
          terms[j] = logF[t - 1](i, j) + log_a (j, k);
        logF[t](i, k) = logSumExp (terms) + ell (k, t);
      }
  std::vector<double> all;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      all.push_back (logF[T - 1](i, j) + log_a (j, i));
  LogDomainResult out;
  out.log_likelihood = logSumExp (all);
  // logG[t](j, i): from state j at t to the close into start state i.
  Eigen::MatrixXd logG = log_a, logG_prev (n, n);
  out.gamma.resize (n, T);
  for (int t = T - 1; t >= 0; --t) {
    if (t < T - 1) {
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          for (int k = 0; k < n; ++k)
            terms[k] = log_a (j, k) + ell (k, t + 1) + logG (k, i);
          logG_prev (j, i) = logSumExp (terms);
        }
      logG = logG_prev;
    }
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i)
        terms[i] = logF[t](i, j) + logG (j, i);
      out.gamma (j, t) = std::exp (logSumExp (terms) - out.log_likelihood);
    }
  }
  return out;
}

/** Maximum relative difference |a - b| / max(|b|, floor). */
inline double
maxRelativeError (const Eigen::MatrixXd& a,
                  const Eigen::MatrixXd& b,
                  double floor = 1e-300)
{
  return ((a - b).array().abs() / b.array().abs().max (floor)).maxCoeff();
}

inline Ring
cyclicShift (const Ring& ring, int s)
{
  const int T = static_cast<int> (ring.cols());
  Ring out (ring.rows(), T);
  for (int t = 0; t < T; ++t)
    out.col (t) = ring.col ((t + s) % T);
  return out;
}

} // namespace test
} // namespace hmm
} // namespace pcl_mchmm
