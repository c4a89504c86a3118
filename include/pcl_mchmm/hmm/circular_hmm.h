#pragma once

/** \file circular_hmm.h
 * \brief The circular Gaussian HMM of MC-HMM (Castellani, Cristani, Murino, TPAMI
 * 2011), method.md §6.
 *
 * A keypoint is described by K closed sequences ("rings") of D-dimensional
 * observations. Each ring is a closed chain: the last state transits back to the first
 * (a(q_T, q_1)), there is no initial-state distribution, and the likelihood of one ring
 * is P_circ(O|λ) = tr(Π_t B_t A) (paper Eq. 3). Rings are i.i.d., so the log-likelihood
 * of a keypoint is the sum over its rings.
 *
 * Everything here is Eigen-only and single-threaded inside one model, with a fixed
 * summation order, so that the same data and seed give bit-identical models whatever
 * the thread count of the caller.
 */

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace hmm {

/** \brief One closed (circular) sequence: D x T, one column per sample, sample T
 * followed by sample 1. */
using Ring = Eigen::MatrixXd;
/** \brief The K rings of one keypoint. Lengths may differ; the rings are treated as
 * i.i.d. */
using MultiSequence = std::vector<Ring>;

/** \brief Settings of circular Baum-Welch training (method.md §6.3 and the §12
 * parameter file). */
struct HMMTrainingSettings {
  /** Number of hidden states N. Default 6 (the paper). */
  int num_states = 6;
  /** Maximum number of EM iterations (M-steps) per restart. Default 100. */
  int max_iterations = 100;
  /** Minimum number of EM iterations per restart, whatever the LL gain. Default 3. */
  int min_iterations = 3;
  /** Convergence threshold on the LL gain of one iteration, in nats per observation
   * (gain divided by Σ_r T_r). Default 1e-6. */
  double tolerance = 1e-6;
  /** Number of EM runs from different k-means seeds; the run with the highest final LL
   * is kept. Default 3. */
  int restarts = 3;
  /** Number of k-means++ / Lloyd runs per EM restart; the one with the lowest inertia
   * initialises EM. Default 10. */
  int kmeans_restarts = 10;
  /** Maximum Lloyd iterations per k-means run. Default 100. */
  int kmeans_max_iterations = 100;
  /** Pseudo-count ε_A added to every expected transition count in the M-step
   * (dimensionless, in expected transitions). Default 1e-3. */
  double transition_pseudo_count = 1e-3;
  /** Floor a_min applied to every transition probability after the M-step (rows are
   * renormalised afterwards). It keeps log tr(A^T) finite and bounds the scaling loss
   * of the forward pass. Default 1e-6. */
  double transition_floor = 1e-6;
  /** Relative variance floor ρ: σ²_jd >= ρ·Var_d, with Var_d the data variance of
   * feature d. Default 1e-2. */
  double variance_floor_ratio = 1e-2;
  /** Absolute variance floor, in squared feature units: σ²_jd >= this. Default 1e-6. */
  double variance_floor_absolute = 1e-6;
  /** A state whose expected occupancy Γ_j falls below empty_state_fraction·(Σ_r T_r)/N
   * is re-seeded at the worst-explained observation. Default 1e-3. */
  double empty_state_fraction = 1e-3;
  /** Seed of all randomness (k-means++). The caller combines mesh id / keypoint id into
   * it. Default 0. */
  std::uint64_t seed = 0;
  /** Optional override of the per-feature data variance Var_d used by the variance
   * floor (size D), e.g. the variance of the feature over a whole mesh or data set.
   * Empty (default): the variance of the training observations themselves. */
  Eigen::VectorXd data_variance;

  /** \brief Checks every field's range (iterations and restarts >= 1, finite
   * non-negative tolerance and pseudo-counts, ...). fitCircularHMM calls it, and so
   * does MCHMMSettings::validate before any keypoint is described, so a bad setting is
   * one clear error instead of a NaN signature per keypoint. \return false with the
   * reason in `error`. */
  bool
  validate (std::string* error = nullptr) const;
};

/** \brief Circular HMM with N states, D-dimensional diagonal-covariance Gaussian
 * emissions and a row-stochastic transition matrix A. There is NO initial distribution
 * (the chain is closed). */
class CircularGaussianHMM {
public:
  // === Constructors
  /** \brief An empty (invalid) model: numStates() == 0. */
  CircularGaussianHMM();
  /** \brief A valid default model: uniform A, zero means, unit variances. */
  CircularGaussianHMM (int num_states, int dim);

  // === Accessors
  int
  numStates () const
  {
    return static_cast<int> (transition_.rows());
  }
  int
  dimension () const
  {
    return static_cast<int> (means_.cols());
  }
  /** \brief N x N, row-stochastic: a_jk = P(q_{t+1} = k | q_t = j). */
  const Eigen::MatrixXd&
  transition () const
  {
    return transition_;
  }
  /** \brief N x D state means. */
  const Eigen::MatrixXd&
  means () const
  {
    return means_;
  }
  /** \brief N x D diagonal covariances. */
  const Eigen::MatrixXd&
  variances () const
  {
    return variances_;
  }

  /** \brief Sets all parameters after validation: N >= 1, D >= 1, consistent shapes,
   * all finite, A >= 0 with rows summing to 1 within 1e-8 (rows are then renormalised
   * exactly), variances > 0. On failure the model is unchanged, false is returned and
   * *error (if given) says why. */
  bool
  setParameters (const Eigen::MatrixXd& A,
                 const Eigen::MatrixXd& means,
                 const Eigen::MatrixXd& variances,
                 std::string* error = nullptr);

  /** \brief True when the model has N >= 1 states and valid parameters. */
  bool
  isValid () const;

  // === Methods
  /** \brief log P_circ(O|λ) = log tr(Π_t B_t A) of one ring (scaled matrix forward
   * pass, method.md §6.2). With normalized = true, log tr(A^T) is subtracted, which
   * makes it a proper density over closed sequences of length T (method.md §6.1).
   *  Returns -infinity for an invalid model, a ring of the wrong dimension, an empty
   * ring, non-finite observations or a ring that has probability 0 under the model;
   * never NaN. */
  double
  logLikelihood (const Ring& ring, bool normalized = false) const;

  /** \brief Σ_r log P_circ(O^r|λ) over the rings (the rings are i.i.d.). Same error
   * convention. */
  double
  logLikelihood (const MultiSequence& rings, bool normalized = false) const;

  /** \brief log tr(A^T), by repeated squaring with a log scale factor (O(N³ log T)).
   * -infinity when the trace is 0 (e.g. a periodic chain), or for an invalid model or T
   * < 1. */
  double
  logTraceTransitionPower (int T) const;

  /** \brief Exact circular Viterbi (method.md §6.4): max over closed state paths of
   *  log[b_{q1}(o1) a_{q1q2} ... b_{qT}(oT) a_{qT q1}]. Fills path (length T, 0-based
   * states; ties are broken towards the lowest state index). Returns -infinity (and an
   * empty path) on invalid input. */
  double
  viterbi (const Ring& ring, std::vector<int>& path) const;

  /** \brief Exact sampler of the closed chain (method.md §6.3): P(q_1 = i) = (A^T)_ii /
   * tr(A^T), then P(q_t = k | q_{t-1} = j, q_1 = i) ∝ a_jk (A^{T-t+1})_ki, o_t ~
   * N(μ_{q_t}, Σ_{q_t}). Uses a std::mt19937_64 seeded with `seed` and
   * platform-independent uniform/normal transforms, so the output is identical on every
   * platform. Returns an empty vector for an invalid model, num_rings < 1, length < 1,
   * or a chain with tr(A^T) = 0. */
  MultiSequence
  sample (int num_rings,
          int length,
          std::uint64_t seed,
          std::vector<std::vector<int>>* states = nullptr) const;

private:
  // === Members
  Eigen::MatrixXd transition_; ///< N x N
  Eigen::MatrixXd means_;      ///< N x D
  Eigen::MatrixXd variances_;  ///< N x D
};

/** \brief Outcome of fitCircularHMM. */
struct FitReport {
  /** Final log-likelihood (unnormalised, Eq. 3) of the returned model on the training
   * rings, in nats. */
  double log_likelihood = 0.0;
  /** EM iterations (M-steps) of the restart that was kept. */
  int iterations = 0;
  /** Index (0-based) of the restart that was kept. */
  int restart_used = -1;
  /** True when the kept restart met the tolerance before max_iterations. */
  bool converged = false;
  /** Total number of state re-seedings (empty states) over all restarts. */
  int reseeded_states = 0;
  /** Largest LL decrease between consecutive EM iterations over all restarts (nats, >=
   * 0). EM is monotone up to round-off; variance flooring and re-seeding can break that
   * slightly. */
  double max_decrease = 0.0;
  /** LL after each iteration of the kept restart (entry 0 = the k-means
   * initialisation). */
  std::vector<double> log_likelihood_trace;
  /** Human-readable summary or the reason of a failure. */
  std::string message;
};

/** \brief Trains a circular HMM by circular Baum-Welch (method.md §6.3): z-scored
 * k-means++ initialisation, EM with pseudo-counts, transition and variance floors,
 * empty-state re-seeding, several restarts.
 *
 * Returns false (and report->message) on invalid input: no rings, non-finite
 * observations, rings of different dimensions, fewer observations than states, or
 * invalid settings; the model is then left unchanged. Empty rings (0 columns) are
 * ignored. Degenerate data (e.g. constant observations) gives a valid floored model,
 * never NaN. */
bool
fitCircularHMM (const MultiSequence& rings,
                const HMMTrainingSettings& settings,
                CircularGaussianHMM& model,
                FitReport* report = nullptr);

/** \brief Posteriors of one ring, for tests and diagnostics. */
struct RingPosteriors {
  /** N x T: γ_t(j) = P(q_t = j | O). */
  Eigen::MatrixXd gamma;
  /** T matrices N x N: xi[t](j,k) = P(q_t = j, q_{t+1} = k | O), with the last one the
   * wrap-around transition P(q_T = j, q_1 = k | O). */
  std::vector<Eigen::MatrixXd> xi;
  /** log P_circ(O|λ) (unnormalised). */
  double log_likelihood = 0.0;
};

/** \brief Scaled matrix forward-backward (method.md §6.2 ii) on one ring. False on
 * invalid input or a ring of probability 0. */
bool
computePosteriors (const CircularGaussianHMM& model,
                   const Ring& ring,
                   RingPosteriors& out);

/** \brief Sufficient statistics of one E-step over a MultiSequence (the EM building
 * block; exposed for benchmarks and diagnostics). */
struct SufficientStatistics {
  /** N x Σ_r T_r: γ of every observation, rings concatenated in order. */
  Eigen::MatrixXd gamma;
  /** N: Γ_j = Σ_{r,t} γ^r_t(j). */
  Eigen::VectorXd occupancy;
  /** N x N: Ξ_jk = Σ_{r,t=1..T} ξ^r_t(j,k), wrap-around term included, so Σ_k Ξ_jk =
   * Γ_j. */
  Eigen::MatrixXd transitions;
  /** N x D: Σ_{r,t} γ^r_t(j) o^r_t. */
  Eigen::MatrixXd weighted_sum;
  /** Σ_r log P_circ(O^r|λ). */
  double log_likelihood = 0.0;
};

/** \brief One E-step: forward-backward on every non-empty ring and accumulation of the
 * statistics. False on invalid input (model, dimensions, non-finite values) or a ring
 * of probability 0. */
bool
computeSufficientStatistics (const CircularGaussianHMM& model,
                             const MultiSequence& rings,
                             SufficientStatistics& stats);

} // namespace hmm
} // namespace pcl_mchmm
