#pragma once

#include <pcl_mchmm/hmm/scores.h>

#include <string>
#include <vector>

namespace pcl_mchmm {
namespace hmm {

/** \brief Which probabilistic score ranks keypoint pairs (method.md §7.1). */
enum class ScoreType {
  OneSided, ///< similarity L̄(O_j | λ_i): the target's rings under the source's model
  Smyth,    ///< similarity ½ (L̄_ij + L̄_ji), Smyth 1997
  JuangRabiner ///< distance ½ [(L̄_jj − L̄_ij) + (L̄_ii − L̄_ji)], self-normalised
};

/** \brief Parses "one-sided" / "onesided", "smyth", "jr" / "juang-rabiner"; false on
 * anything else. */
bool
parseScoreType (const std::string& name, ScoreType& type);
std::string
toString (ScoreType type);

/** \brief How the cost matrix between two keypoint sets is computed. */
struct ScoreMatrixSettings {
  ScoreType type = ScoreType::JuangRabiner; ///< default: the self-normalised distance
                                            ///< (method.md §7.1)
  /// Divide each ring likelihood by tr(A^T) (default true, method.md §6.1). It changes
  /// a ranking only between keypoints with different numbers of valid rings: with
  /// equal counts the terms cancel in JR and are constant per source otherwise.
  bool normalized = true;
  /// Keep only the `prefilter_top_k` targets per source with the lowest model-only
  /// dissimilarity before the exact likelihoods (0 = exact for every pair, the
  /// default). Skipped pairs cost +inf.
  int prefilter_top_k = 0;
  int num_threads = 1; ///< OpenMP over sources; results do not depend on it
};

/** \brief Cost matrix (lower = more alike) between source keypoints (rows) and target
 * keypoints (columns): the distance itself for JuangRabiner, minus the similarity
 * otherwise.
 *
 * All three scores come from the same cross log-likelihoods L̄(O_j | λ_i) (and L̄(O_i |
 * λ_j) for the symmetric ones), so one pass evaluates exactly what the chosen score
 * needs. Invalid keypoints (null model) get +inf rows/columns.
 */
bool
computeCostMatrix (const std::vector<ScoredKeypoint>& sources,
                   const std::vector<ScoredKeypoint>& targets,
                   const ScoreMatrixSettings& settings,
                   Eigen::MatrixXd& cost,
                   std::string* error = nullptr);

} // namespace hmm
} // namespace pcl_mchmm
