#pragma once

/** \file pairwise_registration.h
 * \brief One view pair, from descriptors to a rigid pose (method.md §7.2-7.3, §9.2):
 * cost matrix -> optimal one-to-one assignment (dummy cost) -> rigid RANSAC with the
 * a-contrario acceptance test -> least-squares refit on the inliers.
 *
 * The stages after the cost matrix do not care which descriptor produced it, so the
 * same code serves MC-HMM (probabilistic cost, registerSignaturesMCHMM) and PCL's
 * fixed-size descriptors such as FPFH and SHOT (L2 cost, l2CostMatrix +
 * registerKeypointsByCost): comparisons between descriptors then differ only in the
 * descriptor.
 *
 * Frames: "source" keypoints are moved onto "target" keypoints; the result maps source
 * coordinates to target coordinates (target ~ T * source).
 */

#include <pcl_mchmm/hmm/score_matrix.h>
#include <pcl_mchmm/point_types.h>
#include <pcl_mchmm/registration/assignment.h>
#include <pcl_mchmm/registration/rigid_ransac.h>

#include <pcl/correspondence.h>
#include <pcl/point_cloud.h>
#include <pcl/point_representation.h>

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace registration {

/** \brief Every setting of the pairwise stage (one struct, defaults documented in each
 * member's own struct). */
struct PairwiseRegistrationSettings {
  /// MC-HMM only: score type, normalisation, prefilter, threads (defaults of
  /// hmm::ScoreMatrixSettings: Juang-Rabiner, normalised, exact, 1 thread).
  hmm::ScoreMatrixSettings score;
  /// Dummy cost of the one-to-one assignment (default quantile 0.5 of the costs, the
  /// paper-style "leave unmatched when worse than the median").
  AssignmentSettings assignment;
  /// Rigid RANSAC; `ransac.inlier_threshold` (tau_in, mesh units) is REQUIRED > 0.
  RigidRANSACSettings ransac;
  /// 0 (default): the candidates are the one-to-one assignment only (the paper's
  /// bipartite matching). k > 0: after the assignment pairs, each source keypoint also
  /// proposes its k lowest-cost targets not already proposed (method.md §7.2's top-k
  /// alternative), appended in cost order so that PROSAC still tries the assignment
  /// first. This helps partial views, where a keypoint's true partner is often second
  /// or third. The a-contrario test measures its chance level on the candidates
  /// actually given, so the larger set does not make chance consensus easier to accept.
  /// Inliers are made one-to-one afterwards (the lower-cost pair wins) and the pose is
  /// refitted on them, so inlier counts still mean "matched keypoints".
  int top_k = 0;
};

/** \brief What the pairwise stage found; on failure `converged` is false, `inliers` is
 * empty and `transformation` the identity (a failed pair never hands out a pose). */
struct PairwiseRegistrationResult {
  bool converged = false;
  /// Target <- source motion [R t; 0 1].
  Eigen::Matrix4d transformation = Eigen::Matrix4d::Identity();
  /// Assignment output in PROSAC order (cost ascending): index_query = source keypoint,
  /// index_match = target keypoint, distance = cost.
  pcl::Correspondences candidates;
  /// The RANSAC inliers among `candidates` (same convention).
  pcl::Correspondences inliers;
  /// Full RANSAC diagnostics (NFA, chance probability, counts).
  RigidRANSACResult ransac;
  /// Why it failed (empty on success).
  std::string message;
};

/** \brief Assignment + RANSAC on a precomputed cost matrix (rows = source keypoints,
 * columns = target keypoints, lower = better, +inf = forbidden; NaN entries are treated
 * as forbidden). Optional keypoint normals (one per keypoint, both or neither) join
 * the final least-squares fit with the weight RigidRANSACSettings::normal_lever.
 * \return result.converged; false with result.message on size mismatch, an
 * invalid setting, too few candidates, or a RANSAC failure. */
bool
registerKeypointsByCost (const Eigen::MatrixXd& cost,
                         const std::vector<Eigen::Vector3d>& source_keypoints,
                         const std::vector<Eigen::Vector3d>& target_keypoints,
                         const PairwiseRegistrationSettings& settings,
                         PairwiseRegistrationResult& result,
                         const std::vector<Eigen::Vector3d>& source_normals = {},
                         const std::vector<Eigen::Vector3d>& target_normals = {});

/** \brief MC-HMM pair: the probabilistic cost matrix (CorrespondenceEstimationMCHMM
 * with settings.score), then registerKeypointsByCost. Signature k describes keypoint k;
 * invalid signatures never match. `cost_seconds` (optional) receives the wall time of
 * the cost matrix alone (the dominant cost of matching); the normals are those of
 * registerKeypointsByCost. */
bool
registerSignaturesMCHMM (
    const pcl::PointCloud<MCHMMSignature>::ConstPtr& source_signatures,
    const std::vector<Eigen::Vector3d>& source_keypoints,
    const pcl::PointCloud<MCHMMSignature>::ConstPtr& target_signatures,
    const std::vector<Eigen::Vector3d>& target_keypoints,
    const PairwiseRegistrationSettings& settings,
    PairwiseRegistrationResult& result,
    double* cost_seconds = nullptr,
    const std::vector<Eigen::Vector3d>& source_normals = {},
    const std::vector<Eigen::Vector3d>& target_normals = {});

/** \brief Euclidean (L2) cost matrix between two clouds of a fixed-size PCL descriptor
 * (FPFH, SHOT, ...) through its pcl::DefaultPointRepresentation. Descriptors with a
 * non-finite value (e.g. SHOT's NaN for an empty support) give +inf rows / columns. */
template <typename FeatureT>
Eigen::MatrixXd
l2CostMatrix (const pcl::PointCloud<FeatureT>& source,
              const pcl::PointCloud<FeatureT>& target)
{
  const pcl::DefaultPointRepresentation<FeatureT> representation;
  const int dims = representation.getNumberOfDimensions();
  auto toMatrix = [&] (const pcl::PointCloud<FeatureT>& cloud,
                       std::vector<bool>& valid) {
    Eigen::MatrixXf m (dims, static_cast<Eigen::Index> (cloud.size()));
    valid.assign (cloud.size(), true);
    for (std::size_t k = 0; k < cloud.size(); ++k) {
      float* column = m.col (k).data();
      representation.vectorize (cloud[k], column);
      valid[k] = m.col (k).allFinite();
    }
    return m;
  };
  std::vector<bool> source_valid, target_valid;
  const Eigen::MatrixXf s = toMatrix (source, source_valid);
  const Eigen::MatrixXf t = toMatrix (target, target_valid);
  Eigen::MatrixXd cost (s.cols(), t.cols());
  for (Eigen::Index i = 0; i < s.cols(); ++i)
    for (Eigen::Index j = 0; j < t.cols(); ++j)
      cost (i, j) = (source_valid[i] && target_valid[j])
                        ? static_cast<double> ((s.col (i) - t.col (j)).norm())
                        : std::numeric_limits<double>::infinity();
  return cost;
}

} // namespace registration
} // namespace pcl_mchmm
