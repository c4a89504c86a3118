#include <pcl_mchmm/features/mchmm_signature.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl_mchmm {

namespace {

constexpr int N = MCHMM_NUM_STATES;
constexpr int T = MCHMM_RING_SAMPLES;

} // namespace

void
setInvalid (MCHMMSignature& signature)
{
  float* data = reinterpret_cast<float*> (&signature);
  std::fill (data,
             data + MCHMMSignature::descriptorSize(),
             std::numeric_limits<float>::quiet_NaN());
  signature.num_rings = 0.f;
  signature.num_features = 0.f;
}

bool
isValid (const MCHMMSignature& signature)
{
  // num_rings comes from a file too: a NaN, an infinity or 1e30 must not reach the
  // int cast in fromSignature (undefined behaviour, then a huge resize).
  const float rings = signature.num_rings, features = signature.num_features;
  return rings >= 1.f && rings <= static_cast<float> (MCHMM_MAX_RINGS) &&
         rings == std::floor (rings) && features >= 1.f &&
         features <= static_cast<float> (MCHMM_MAX_FEATURE_DIM) &&
         features == std::floor (features) && std::isfinite (signature.transition[0]);
}

bool
fromSignature (const MCHMMSignature& signature,
               hmm::CircularGaussianHMM& model,
               hmm::MultiSequence& observations)
{
  observations.clear();
  if (!isValid (signature))
    return false;
  const int D = static_cast<int> (signature.num_features); // in range: isValid
  Eigen::MatrixXd A (N, N), mu (N, D), var (N, D);
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j)
      A (i, j) = signature.transition[i * N + j];
    for (int d = 0; d < D; ++d) {
      mu (i, d) = signature.mean[i * D + d];
      var (i, d) = signature.variance[i * D + d];
    }
  }
  // Rows were normalised in double before rounding; renormalise so the float rounding
  // does not leave a row sum of 1 +- 1e-7 that a strict validator would reject.
  for (int i = 0; i < N; ++i)
    A.row (i) /= A.row (i).sum();
  if (!model.setParameters (A, mu, var))
    return false;
  const int rings = static_cast<int> (signature.num_rings); // in range: isValid
  const float* first = signature.observations;
  if (!std::all_of (
          first, first + rings * T * D, [] (float v) { return std::isfinite (v); }) ||
      !std::isfinite (signature.self_score[0]) ||
      !std::isfinite (signature.self_score[1]))
    return false;
  observations.resize (rings, hmm::Ring (D, T));
  for (int r = 0; r < rings; ++r)
    for (int t = 0; t < T; ++t)
      for (int d = 0; d < D; ++d)
        observations[r](d, t) = signature.observations[(r * T + t) * D + d];
  return true;
}

bool
toSignature (const hmm::CircularGaussianHMM& model,
             const hmm::MultiSequence& observations,
             MCHMMSignature& signature)
{
  setInvalid (signature);
  const int D = model.dimension();
  if (!model.isValid() || model.numStates() != N || D < 1 ||
      D > MCHMM_MAX_FEATURE_DIM || observations.empty() ||
      static_cast<int> (observations.size()) > MCHMM_MAX_RINGS)
    return false;
  for (const auto& ring : observations)
    if (ring.rows() != D || ring.cols() != T)
      return false;
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j)
      signature.transition[i * N + j] = static_cast<float> (model.transition() (i, j));
    for (int d = 0; d < D; ++d) {
      signature.mean[i * D + d] = static_cast<float> (model.means() (i, d));
      signature.variance[i * D + d] = static_cast<float> (model.variances() (i, d));
    }
  }
  for (std::size_t r = 0; r < observations.size(); ++r)
    for (int t = 0; t < T; ++t)
      for (int d = 0; d < D; ++d)
        signature.observations[(r * T + t) * D + d] =
            static_cast<float> (observations[r](d, t));
  signature.num_rings = static_cast<float> (observations.size());
  signature.num_features = static_cast<float> (D);
  // Placeholders until the scores below exist (fromSignature rejects non-finite ones).
  signature.self_score[0] = signature.self_score[1] = 0.f;
  // Self scores from the rounded copy: identical whether the signature comes from
  // memory or from disk.
  hmm::CircularGaussianHMM rounded;
  hmm::MultiSequence rounded_obs;
  if (!fromSignature (signature, rounded, rounded_obs)) {
    setInvalid (signature);
    return false;
  }
  const double count = static_cast<double> (observations.size()) * T;
  signature.self_score[0] =
      static_cast<float> (rounded.logLikelihood (rounded_obs, false) / count);
  signature.self_score[1] =
      static_cast<float> (rounded.logLikelihood (rounded_obs, true) / count);
  return true;
}

} // namespace pcl_mchmm
