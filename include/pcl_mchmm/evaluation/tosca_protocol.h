#pragma once

/** \file tosca_protocol.h
 * \brief The paper's TOSCA point-to-point matching protocol (Castellani et al. 2011,
 * §4.1; method.md §8), for MC-HMM and the baselines of descriptor_engines.h.
 *
 * Per class: the keypoints are the MC-HMM saliency keypoints of pose 0 (the reference),
 * and their correspondents on the other poses are the same vertex indices. Every
 * descriptor describes the same keypoints with the same support radius d_K (5% of the
 * reference's bounding-box diagonal, or MCHMMSettings::support_radius); each reference
 * keypoint ranks all test keypoints by the descriptor's cost (ranking.h), and
 * precision(P), the fraction whose true correspondent ranks within the first P, is
 * averaged over the test poses. The noise experiment ranks the reference against
 * seeded noisy copies of itself instead.
 *
 * Research harness, not public API: these headers are not installed.
 */

#include <pcl_mchmm/evaluation/descriptor_engines.h>

#include <nlohmann/json.hpp>

#include <iosfwd>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace pcl_mchmm {
namespace evaluation {

/** \brief The protocol's adjustments to any MC-HMM preset: d_K is 5% of the reference
 * pose's *axis-aligned* bounding-box diagonal, as in the paper, and so is the
 * detector's scale; rounding ties are resolved as when the README's figures were
 * measured (break_rounding_ties off). */
void
applyToscaDescriptorDefaults (features::MCHMMSettings& settings);

/** \brief Settings of one protocol run (mchmm_eval_tosca's flags). */
struct ToscaSettings {
  ToscaSettings() { applyToscaDescriptorDefaults (descriptor); }

  /// The TOSCA folder holding CLASS<k>.off (REQUIRED; mchmm_eval_tosca: the data
  /// folder's tosca/).
  std::string data_dir;
  /// Classes to evaluate (ignored by the noise experiment).
  std::vector<std::string> classes = {"cat", "centaur", "david", "dog"};
  /// Descriptors (allDescriptorNames), each ranked on the same keypoints.
  std::vector<std::string> descriptors = {"mchmm"};
  /// Non-empty: the noise experiment instead, `noise_class`0 against seeded noisy
  /// copies, one per sigma (TOSCA units, as text: the result keys are "sigma<text>").
  std::vector<std::string> noise_levels;
  /// Class of the noise experiment (default david).
  std::string noise_class = "david";
  /// GSI: lambda of C = atanh(R)^2 - lambda/(N-3) (default 3).
  double gsi_lambda = 3.0;
  /// > 0: every descriptor but MC-HMM describes a Taubin-smoothed copy of each mesh,
  /// smoothing length in ring spacings (the rule of smoothing_scale; default 0 = none).
  double baseline_smoothing = 0.0;
  /// Support radius per descriptor in units of d_K (default: all at d_K).
  RadiusScales radius_scales;
  /// > 0: every descriptor's costs are ranked after CSLS with this k (cslsCost; default
  /// 0 = off, since it changes the protocol).
  int csls_k = 0;
  /// MC-HMM settings (the defaults with applyToscaDescriptorDefaults); its
  /// support_radius (0: support_ratio of the reference's box diagonal) is d_K, and its
  /// thread count every engine's.
  features::MCHMMSettings descriptor;
  /// MC-HMM's primary ranking.
  hmm::ScoreMatrixSettings score;

  bool
  noiseMode () const
  {
    return !noise_levels.empty();
  }
};

/** \brief One class (or noise level) for one descriptor: mean precision curve per
 * variant. */
struct ClassResult {
  int keypoints = 0, valid_reference = 0, tests = 0;
  /// d_K of the class (mesh units).
  double support_radius = 0.0;
  /// Mean precision(P), P = 1..keypoints, per ranking variant.
  std::map<std::string, std::vector<double>> curves;
  /// Mirror-twin diagnostic (TOSCA mode only; -1 = not computed): keypoints with a
  /// twin, and rank-1 misses of the primary ranking (valid reference keypoints whose
  /// true correspondent is not ranked first), summed over the test poses, and how
  /// many of them rank the twin first.
  int keypoints_with_mirror_twin = -1;
  int rank1_misses = 0, rank1_misses_to_mirror_twin = 0;
  /// Wall time of the cost matrices (all score variants) of this class's test poses.
  double match_seconds = 0.0;
};

/** \brief What the protocol found for one descriptor. */
struct DescriptorRun {
  std::unique_ptr<DescriptorEngine> engine;
  /// Per class, or per noise level ("sigma<s>"), in `order`.
  std::map<std::string, ClassResult> results;
  std::vector<std::string> order;
  /// Noise experiment: one entry per level (sigma, descriptor, score, classes, mean,
  /// ablation).
  nlohmann::json noise_levels = nlohmann::json::array();
  double describe_seconds = 0.0, match_seconds = 0.0;
  std::size_t described = 0;
};

/** \brief Pose files of a class, sorted by pose number: "david0.off", "david1.off",
 * "david6.off", ... (empty when the folder cannot be read). */
std::vector<std::pair<int, std::string>>
poseFiles (const std::string& dir, const std::string& cls);

/** \brief Runs the protocol: every descriptor of `settings` over every class (or
 * noise level).
 * \param[out] runs one per descriptor, in the order of settings.descriptors
 * \param[out] error why it failed (missing poses, an unreadable mesh, poses that do
 * not share vertex indexing, a descriptor that cannot prepare a mesh)
 * \param[in] log progress messages (null: none)
 * \return false on failure */
bool
runToscaProtocol (const ToscaSettings& settings,
                  std::vector<DescriptorRun>& runs,
                  std::string* error = nullptr,
                  std::ostream* log = nullptr);

/** \brief A class's figures for ranking `variant`: keypoints,
 * valid_reference_keypoints, support_radius, p1, p5, p15 (clamped to the curve's
 * length), match_seconds and the curve. */
nlohmann::json
classJson (const ClassResult& result, const std::string& variant);

/** \brief classJson plus the mirror-twin diagnostic when it was computed. */
nlohmann::json
classJsonWithTwins (const ClassResult& result, const std::string& variant);

/** \brief The result JSON of one descriptor: descriptor, score, normalized, settings,
 * classes (primary ranking), mean, ablation (every variant, mean over the classes),
 * noise_levels (noise experiment) and seconds. */
nlohmann::json
resultJson (const DescriptorRun& run, const ToscaSettings& settings);

/** \brief The combined markdown table of several descriptors (P@1 / P@5 / P@15 per
 * class, or P@1 / P@15 per noise level, their means and the describe time). */
std::string
markdownTable (const std::vector<DescriptorRun>& runs, bool noise_mode);

} // namespace evaluation
} // namespace pcl_mchmm
