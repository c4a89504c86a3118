#pragma once

/** \file scores.h
 * \brief HMM-to-HMM correspondence scores (method.md §7.1), as small functor types.
 *
 * A keypoint is a (model λ_i, observations O_i) pair, passed as a ScoredKeypoint which
 * can also cache its self term L̄_ii. With L(O|λ) = Σ_r log P(O^r|λ) (optionally
 * tr(A^T)-normalised, method.md §6.1) and |O| the number of observations:
 *
 *   L̄_ij = L(O_j | λ_i) / |O_j|        (keypoint j's rings under keypoint i's model,
 * per observation)
 *
 * Each functor documents whether it is a SIMILARITY (higher = more alike,
 * kHigherIsMoreAlike = true) or a DISTANCE (lower = more alike, kHigherIsMoreAlike =
 * false).
 *
 * Why these are not KD-tree metrics: a score needs a full forward pass of one
 * keypoint's rings under the other keypoint's model; there is no per-dimension
 * accumulation that could bound it (nanoflann's accum_dist), and JR is not a metric (no
 * triangle inequality). Use modelDissimilarity() as a cheap model-only pre-filter, then
 * the exact scores on the survivors.
 *
 * Non-finite conventions (never NaN): an impossible or invalid likelihood term makes a
 * similarity -infinity and a distance +infinity.
 */

#include <pcl_mchmm/hmm/circular_hmm.h>

namespace pcl_mchmm {
namespace hmm {

/** \brief L̄_ij = L(O_j | λ_i) / |O_j| (empty rings are ignored). -infinity when O_j has
 * no observation, when the dimensions differ or the model is invalid. */
double
meanLogLikelihood (const CircularGaussianHMM& model_i,
                   const MultiSequence& obs_j,
                   bool normalized = true);

/** \brief One keypoint as seen by the scores: non-owning pointers to its model and
 * rings, plus an optional cached self term L̄_ii (so a matcher computes it once per
 * keypoint instead of once per pair). */
struct ScoredKeypoint {
  const CircularGaussianHMM* model = nullptr;
  const MultiSequence* observations = nullptr;
  /** L̄_ii, valid when has_self_term is true and computed with `self_term_normalized`.
   */
  double self_term = 0.0;
  bool self_term_normalized = true;
  bool has_self_term = false;
};

/** \brief A ScoredKeypoint with its self term L̄_ii computed (normalised or not). The
 * model and observations must outlive the returned value. */
ScoredKeypoint
makeScoredKeypoint (const CircularGaussianHMM& model,
                    const MultiSequence& observations,
                    bool normalized = true);

/** \brief SIMILARITY S¹_ij = L̄_ij: keypoint j's rings under keypoint i's model (TOSCA
 * "likelihood ordering"; not symmetric). */
struct OneSidedScore {
  static constexpr bool kHigherIsMoreAlike = true;
  /** Subtract log tr(A^T) per ring (method.md §6.1). Default true. */
  bool normalized = true;

  double
  operator() (const ScoredKeypoint& i, const ScoredKeypoint& j) const;
  double
  operator() (const CircularGaussianHMM& model_i,
              const MultiSequence& obs_i,
              const CircularGaussianHMM& model_j,
              const MultiSequence& obs_j) const;
};

/** \brief SIMILARITY S^Smyth_ij = ½ (L̄_ij + L̄_ji) (Smyth 1997, length-normalised and
 * symmetric). */
struct SmythScore {
  static constexpr bool kHigherIsMoreAlike = true;
  /** Subtract log tr(A^T) per ring. Default true. */
  bool normalized = true;

  double
  operator() (const ScoredKeypoint& i, const ScoredKeypoint& j) const;
  double
  operator() (const CircularGaussianHMM& model_i,
              const MultiSequence& obs_i,
              const CircularGaussianHMM& model_j,
              const MultiSequence& obs_j) const;
};

/** \brief DISTANCE D^JR_ij = ½ [(L̄_jj - L̄_ij) + (L̄_ii - L̄_ji)] (Juang-Rabiner 1985,
 * symmetrised, on the observed rings). D(i,i) = 0; >= 0 in expectation but can be
 * slightly negative on finite samples. */
struct JuangRabinerDistance {
  static constexpr bool kHigherIsMoreAlike = false;
  /** Subtract log tr(A^T) per ring. Default true. */
  bool normalized = true;

  /** Uses the cached self terms of i and j when present (and computed with the same
   * `normalized`). */
  double
  operator() (const ScoredKeypoint& i, const ScoredKeypoint& j) const;
  double
  operator() (const CircularGaussianHMM& model_i,
              const MultiSequence& obs_i,
              const CircularGaussianHMM& model_j,
              const MultiSequence& obs_j) const;
  /** From precomputed terms L̄_ij, L̄_ji, L̄_ii, L̄_jj. */
  static double
  fromTerms (double l_ij, double l_ji, double l_ii, double l_jj);
};

/** \brief Cheap model-only DISTANCE (no sequences), the pre-filter of method.md §7.1
 * item 5: D(a‖b) = Σ_i π^a_i [KL(a_i· ‖ b_φ(i)φ(·)) + KL(N^a_i ‖ N^b_φ(i))], π^a the
 * stationary distribution of A^a, φ the Hungarian state matching minimising Σ_i π^a_i
 * KL(N^a_i ‖ N^b_φ(i)) (the emission part; the transition part is not separable),
 * returned symmetrised: ½ [D(a‖b) + D(b‖a)]. Zero for identical models, invariant to
 * state permutations of either model (up to round-off and exact matching ties).
 * +infinity for invalid models or different N or D. */
double
modelDissimilarity (const CircularGaussianHMM& a, const CircularGaussianHMM& b);

/** \brief What modelDissimilarity needs of one model, computed once: its stationary
 * distribution, log-variances and log-transitions. A pre-filter over M x N keypoint
 * pairs then does no linear solve, no logarithm and no allocation per pair (for N <=
 * registration::kMaxSmallAssignment states). */
class ModelSummary {
public:
  ModelSummary() = default;
  explicit ModelSummary (const CircularGaussianHMM& model);

  /** False for a summary of an invalid model (its dissimilarity to anything is +inf).
   */
  bool
  isValid () const
  {
    return valid_;
  }

private:
  friend double
  modelDissimilarity (const ModelSummary& a, const ModelSummary& b);
  friend double
  modelDissimilarityLowerBound (const ModelSummary& a, const ModelSummary& b);
  /** One direction D(a‖b) of the state-matched bound. */
  static double
  directedBound (const ModelSummary& a, const ModelSummary& b);
  /** Σ_i π^a_i min_j KL(N^a_i ‖ N^b_j) <= D(a‖b): the state matching relaxed to
   * row minima and the transition term (a KL, >= 0) dropped. */
  static double
  directedLowerBound (const ModelSummary& a, const ModelSummary& b);
  /** KL(N^a_i ‖ N^b_j) into kl[i n + j] (row-major n x n). */
  static void
  emissionKL (const ModelSummary& a, const ModelSummary& b, double* kl);

  bool valid_ = false;
  Eigen::VectorXd pi_;
  Eigen::MatrixXd transition_, log_transition_, means_, variances_, log_variances_;
};

/** \brief modelDissimilarity on precomputed summaries (same value up to round-off). */
double
modelDissimilarity (const ModelSummary& a, const ModelSummary& b);

/** \brief A lower bound of modelDissimilarity(a, b) at about half its cost (no state
 * matching, no transition term), so that a top-k selection by modelDissimilarity can
 * skip the pairs whose bound already exceeds the k-th best value. +inf when either
 * summary is invalid. */
double
modelDissimilarityLowerBound (const ModelSummary& a, const ModelSummary& b);

/** \brief DISTANCE functor wrapper of modelDissimilarity on the keypoints' models. */
struct ModelDissimilarity {
  static constexpr bool kHigherIsMoreAlike = false;
  double
  operator() (const ScoredKeypoint& i, const ScoredKeypoint& j) const;
};

/** \brief Stationary distribution π (π A = π, Σ π = 1) of a row-stochastic matrix, by a
 * rank-revealing linear solve; negative round-off is clamped. Uniform when the solve
 * fails. */
Eigen::VectorXd
stationaryDistribution (const Eigen::MatrixXd& A);

} // namespace hmm
} // namespace pcl_mchmm
