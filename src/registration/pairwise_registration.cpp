#include <pcl_mchmm/registration/correspondence_estimation_mchmm.h>
#include <pcl_mchmm/registration/pairwise_registration.h>

#include <algorithm>
#include <chrono>
#include <numeric>
#include <sstream>

namespace pcl_mchmm {
namespace registration {

bool
registerKeypointsByCost (const Eigen::MatrixXd& cost,
                         const std::vector<Eigen::Vector3d>& source_keypoints,
                         const std::vector<Eigen::Vector3d>& target_keypoints,
                         const PairwiseRegistrationSettings& settings,
                         PairwiseRegistrationResult& result,
                         const std::vector<Eigen::Vector3d>& source_normals,
                         const std::vector<Eigen::Vector3d>& target_normals)
{
  result = PairwiseRegistrationResult();
  if (cost.rows() != static_cast<Eigen::Index> (source_keypoints.size()) ||
      cost.cols() != static_cast<Eigen::Index> (target_keypoints.size())) {
    std::ostringstream s;
    s << "cost matrix is " << cost.rows() << " x " << cost.cols() << " but there are "
      << source_keypoints.size() << " source and " << target_keypoints.size()
      << " target keypoints";
    result.message = s.str();
    return false;
  }
  // NaN (e.g. a degenerate descriptor) means "cannot compare": forbid the pair rather
  // than failing the whole assignment.
  Eigen::MatrixXd clean = cost;
  for (Eigen::Index i = 0; i < clean.rows(); ++i)
    for (Eigen::Index j = 0; j < clean.cols(); ++j)
      if (!std::isfinite (clean (i, j)))
        clean (i, j) = std::numeric_limits<double>::infinity();

  std::vector<int> row_to_col;
  std::string error;
  if (!solveAssignment (clean, row_to_col, nullptr, settings.assignment, &error)) {
    result.message = "assignment failed: " + error;
    return false;
  }
  for (int i = 0; i < static_cast<int> (row_to_col.size()); ++i)
    if (row_to_col[i] >= 0)
      result.candidates.emplace_back (
          i, row_to_col[i], static_cast<float> (clean (i, row_to_col[i])));
  // PROSAC order: cost ascending, ties by index (deterministic).
  std::stable_sort (result.candidates.begin(),
                    result.candidates.end(),
                    [] (const pcl::Correspondence& a, const pcl::Correspondence& b) {
                      return a.distance < b.distance;
                    });

  if (settings.top_k > 0) {
    // Each source's k best targets, after all assignment pairs (cost order among them).
    pcl::Correspondences extra;
    std::vector<int> order (clean.cols());
    for (Eigen::Index i = 0; i < clean.rows(); ++i) {
      std::iota (order.begin(), order.end(), 0);
      const int k = std::min<int> (settings.top_k, static_cast<int> (order.size()));
      std::partial_sort (
          order.begin(), order.begin() + k, order.end(), [&] (int a, int b) {
            return clean (i, a) < clean (i, b) ||
                   (clean (i, a) == clean (i, b) && a < b);
          });
      for (int r = 0; r < k; ++r) {
        const int j = order[r];
        if (!std::isfinite (clean (i, j)) || row_to_col[i] == j)
          continue;
        extra.emplace_back (static_cast<int> (i), j, static_cast<float> (clean (i, j)));
      }
    }
    std::stable_sort (extra.begin(),
                      extra.end(),
                      [] (const pcl::Correspondence& a, const pcl::Correspondence& b) {
                        return a.distance < b.distance;
                      });
    result.candidates.insert (result.candidates.end(), extra.begin(), extra.end());
  }

  std::vector<std::pair<int, int>> pairs;
  pairs.reserve (result.candidates.size());
  for (const auto& c : result.candidates)
    pairs.emplace_back (c.index_query, c.index_match);
  if (!estimateRigidRANSAC (source_keypoints,
                            target_keypoints,
                            pairs,
                            settings.ransac,
                            result.ransac,
                            source_normals,
                            target_normals)) {
    result.message = result.ransac.message;
    return false;
  }
  if (settings.top_k <= 0) {
    for (int k : result.ransac.inliers)
      result.inliers.push_back (result.candidates[k]);
    result.transformation = result.ransac.transformation;
    result.converged = true;
    return true;
  }
  // One-to-one inliers: candidates are in priority order, so the first pair of a
  // keypoint wins.
  std::vector<char> source_used (source_keypoints.size(), 0),
      target_used (target_keypoints.size(), 0);
  for (int k : result.ransac.inliers) {
    const auto& c = result.candidates[k];
    if (source_used[c.index_query] || target_used[c.index_match])
      continue;
    source_used[c.index_query] = target_used[c.index_match] = 1;
    result.inliers.push_back (c);
  }
  if (static_cast<int> (result.inliers.size()) <
      std::max (3, settings.ransac.min_inliers)) {
    std::ostringstream s;
    s << "only " << result.inliers.size() << " one-to-one inliers remain of "
      << result.ransac.inliers.size();
    result.message = s.str();
    result.inliers.clear();
    return false;
  }
  const Eigen::Index m = static_cast<Eigen::Index> (result.inliers.size());
  const bool oriented = !source_normals.empty();
  Eigen::Matrix3Xd src (3, m), tgt (3, m), src_n (3, oriented ? m : 0),
      tgt_n (3, oriented ? m : 0);
  for (Eigen::Index k = 0; k < m; ++k) {
    src.col (k) = source_keypoints[result.inliers[k].index_query];
    tgt.col (k) = target_keypoints[result.inliers[k].index_match];
    if (oriented) {
      src_n.col (k) = source_normals[result.inliers[k].index_query];
      tgt_n.col (k) = target_normals[result.inliers[k].index_match];
    }
  }
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
  if (!estimateRigidKabsch (src,
                            tgt,
                            rotation,
                            translation,
                            src_n,
                            tgt_n,
                            settings.ransac.normal_lever)) {
    result.message = "degenerate one-to-one inlier set";
    result.inliers.clear();
    return false;
  }
  result.transformation.setIdentity();
  result.transformation.topLeftCorner<3, 3>() = rotation;
  result.transformation.topRightCorner<3, 1>() = translation;
  result.converged = true;
  return true;
}

bool
registerSignaturesMCHMM (
    const pcl::PointCloud<MCHMMSignature>::ConstPtr& source_signatures,
    const std::vector<Eigen::Vector3d>& source_keypoints,
    const pcl::PointCloud<MCHMMSignature>::ConstPtr& target_signatures,
    const std::vector<Eigen::Vector3d>& target_keypoints,
    const PairwiseRegistrationSettings& settings,
    PairwiseRegistrationResult& result,
    double* cost_seconds,
    const std::vector<Eigen::Vector3d>& source_normals,
    const std::vector<Eigen::Vector3d>& target_normals)
{
  result = PairwiseRegistrationResult();
  if (!source_signatures || !target_signatures) {
    result.message = "source or target signatures are not set";
    return false;
  }
  if (source_signatures->size() != source_keypoints.size() ||
      target_signatures->size() != target_keypoints.size()) {
    result.message = "one signature per keypoint is required";
    return false;
  }
  const auto start = std::chrono::steady_clock::now();
  CorrespondenceEstimationMCHMM estimation;
  estimation.setScoreSettings (settings.score);
  estimation.setInputSource (source_signatures);
  estimation.setInputTarget (target_signatures);
  Eigen::MatrixXd cost;
  const bool ok = estimation.computeCostMatrix (cost);
  if (cost_seconds)
    *cost_seconds =
        std::chrono::duration<double> (std::chrono::steady_clock::now() - start)
            .count();
  if (!ok) {
    result.message = "MC-HMM cost matrix failed";
    return false;
  }
  return registerKeypointsByCost (cost,
                                  source_keypoints,
                                  target_keypoints,
                                  settings,
                                  result,
                                  source_normals,
                                  target_normals);
}

} // namespace registration
} // namespace pcl_mchmm
