#pragma once

#include <pcl_mchmm/hmm/circular_hmm.h>

namespace pcl_mchmm {

/// Sizes the registered signature type holds: the paper's N = 6 states, up to D = 5
/// features (the default descriptor's 5 rows; the paper and v1 presets have 4), up to
/// K = 15 rings of T = 150 samples.
constexpr int MCHMM_NUM_STATES = 6;
constexpr int MCHMM_MAX_FEATURE_DIM = 5;
constexpr int MCHMM_MAX_RINGS = 15;
constexpr int MCHMM_RING_SAMPLES = 150;
constexpr int MCHMM_OBSERVATION_FLOATS =
    MCHMM_MAX_RINGS * MCHMM_RING_SAMPLES * MCHMM_MAX_FEATURE_DIM;

/** \brief A self-contained MC-HMM signature: the keypoint's circular HMM *and* its
 * observations.
 * Probabilistic matching evaluates keypoint j's observations under keypoint i's model
 * (method.md §7), so a signature that holds only the model (96 floats) could not be
 * matched without a companion file. This one holds both: 45 KB per keypoint (75
 * keypoints: 3.4 MB), saved to and loaded from PCD without loss. A circular HMM has no
 * initial-state distribution, so there is none here.
 * Plain floats, like pcl::SHOT352 (trivially copyable, no alignment padding).
 * Registered with PCL in `pcl_mchmm/point_types.h`. The D = num_features values per
 * state and per sample are packed at the front of their arrays (stride D, not
 * MCHMM_MAX_FEATURE_DIM); the rest is NaN. An invalid keypoint has every field NaN and
 * `num_rings` = `num_features` = 0.
 */
struct MCHMMSignature {
  float transition[MCHMM_NUM_STATES *
                   MCHMM_NUM_STATES]; ///< row-major A(i, j), rows sum to 1
  float mean[MCHMM_NUM_STATES * MCHMM_MAX_FEATURE_DIM]; ///< mu(j, d) at j D + d
  float variance[MCHMM_NUM_STATES *
                 MCHMM_MAX_FEATURE_DIM]; ///< diagonal sigma^2(j, d) at j D + d
  /// Mean log-likelihood per observation of the keypoint's own rings under its own
  /// model, unnormalised and tr(A^T)-normalised (the self terms of the Juang-Rabiner
  /// distance, cached).
  float self_score[2];
  float num_rings;    ///< valid rings stored (0 = invalid keypoint)
  float num_features; ///< D, the observation rows (1..MCHMM_MAX_FEATURE_DIM)
  /// Ring-major, then sample, then feature, at (r T + t) D + d (the D observation rows
  /// of the describing settings, by default [si, slope, pdir, nd, dsi]); rings past
  /// num_rings are NaN.
  float observations[MCHMM_OBSERVATION_FLOATS];

  static constexpr int
  descriptorSize ()
  {
    return MCHMM_NUM_STATES * MCHMM_NUM_STATES +
           2 * MCHMM_NUM_STATES * MCHMM_MAX_FEATURE_DIM + 4 + MCHMM_OBSERVATION_FLOATS;
  }
};
static_assert (sizeof (MCHMMSignature) ==
                   sizeof (float) * MCHMMSignature::descriptorSize(),
               "MCHMMSignature must be packed floats");

/** \brief Fills a signature from a model and its observations (rings of T =
 * MCHMM_RING_SAMPLES samples, at most MCHMM_MAX_RINGS, N = 6, D <= 5). The self scores
 * are computed from the float-rounded copy, so a signature scores the same whether it
 * was just computed or loaded from disk. \return false (signature set invalid) when the
 * sizes do not fit. */
bool
toSignature (const hmm::CircularGaussianHMM& model,
             const hmm::MultiSequence& observations,
             MCHMMSignature& signature);

/** \brief Marks a signature invalid: NaN everywhere, num_rings = num_features = 0. */
void
setInvalid (MCHMMSignature& signature);

/** \brief True when the signature holds a model (1..MCHMM_MAX_FEATURE_DIM features)
 * and at least one ring. */
bool
isValid (const MCHMMSignature& signature);

/** \brief Rebuilds the model and observations (in double precision) from a signature.
 */
bool
fromSignature (const MCHMMSignature& signature,
               hmm::CircularGaussianHMM& model,
               hmm::MultiSequence& observations);

} // namespace pcl_mchmm
