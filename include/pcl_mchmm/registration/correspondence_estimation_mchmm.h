#pragma once

#include <pcl_mchmm/hmm/score_matrix.h>
#include <pcl_mchmm/point_types.h>

#include <pcl/registration/correspondence_estimation.h>

namespace pcl_mchmm {
namespace registration {

/** \brief Correspondences between two sets of MC-HMM signatures by a probabilistic
 * score.
 *
 * Source = `setInputSource` (rows), target = `setInputTarget` (columns), optionally
 * restricted by `setIndicesSource` / `setIndicesTarget`. `Correspondence::distance` is
 * the score's cost, **lower is better**: the Juang-Rabiner distance itself, or minus
 * the one-sided / Smyth similarity (so it can be negative). `max_distance` compares
 * against that cost directly (it is not squared, unlike PCL's L2 estimator).
 *
 * Matching is brute force over all pairs, parallel over sources: the scores are
 * log-likelihoods of one keypoint's rings under another's model, not metrics, and do
 * not decompose per dimension, so neither FLANN nor nanoflann could prune with them.
 * `ScoreMatrixSettings::prefilter_top_k` keeps only the k targets with the lowest
 * model-only dissimilarity per source before the exact likelihoods.
 */
class CorrespondenceEstimationMCHMM
: public pcl::registration::
      CorrespondenceEstimationBase<MCHMMSignature, MCHMMSignature, float> {
public:
  using Base = pcl::registration::
      CorrespondenceEstimationBase<MCHMMSignature, MCHMMSignature, float>;
  using Ptr = pcl::shared_ptr<CorrespondenceEstimationMCHMM>;
  using ConstPtr = pcl::shared_ptr<const CorrespondenceEstimationMCHMM>;

  CorrespondenceEstimationMCHMM() { corr_name_ = "CorrespondenceEstimationMCHMM"; }

  /** \brief Score, normalisation, pre-filter and threads (defaults in
   * hmm::ScoreMatrixSettings). */
  void
  setScoreSettings (const hmm::ScoreMatrixSettings& settings)
  {
    settings_ = settings;
  }
  const hmm::ScoreMatrixSettings&
  getScoreSettings () const
  {
    return settings_;
  }
  void
  setScoreType (hmm::ScoreType type)
  {
    settings_.type = type;
  }
  void
  setNumberOfThreads (int threads)
  {
    settings_.num_threads = std::max (1, threads);
  }

  /** \brief For each source, its lowest-cost target (cost <= max_distance). */
  void
  determineCorrespondences (
      pcl::Correspondences& correspondences,
      double max_distance = std::numeric_limits<double>::max()) override;

  /** \brief Pairs that are each other's lowest-cost match. */
  void
  determineReciprocalCorrespondences (
      pcl::Correspondences& correspondences,
      double max_distance = std::numeric_limits<double>::max()) override;

  /** \brief The k lowest-cost targets of every source (many-to-many input for a
   * one-to-one assignment or a RANSAC over several hypotheses per keypoint), sorted by
   * cost. */
  void
  determineTopKCorrespondences (pcl::Correspondences& correspondences, int k);

  /** \brief The full cost matrix, rows = source indices in order, columns = target
   * indices in order. \return false (with PCL_ERROR) when an input is missing. */
  bool
  computeCostMatrix (Eigen::MatrixXd& cost);

  Base::Ptr
  clone () const override
  {
    return Base::Ptr (new CorrespondenceEstimationMCHMM (*this));
  }

private:
  /// The cost matrix together with the source / target indices its rows / columns stand
  /// for.
  bool
  computeCostMatrix (Eigen::MatrixXd& cost,
                     std::vector<int>& source_ids,
                     std::vector<int>& target_ids);

  /// Source and target indices actually used (all points when none were set).
  bool
  prepare (std::vector<int>& source_ids, std::vector<int>& target_ids);

  hmm::ScoreMatrixSettings settings_;
};

} // namespace registration
} // namespace pcl_mchmm
