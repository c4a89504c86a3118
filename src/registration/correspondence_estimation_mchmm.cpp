#include <pcl_mchmm/registration/correspondence_estimation_mchmm.h>

#include <algorithm>
#include <numeric>

namespace pcl_mchmm {
namespace registration {

bool
CorrespondenceEstimationMCHMM::prepare (std::vector<int>& source_ids,
                                        std::vector<int>& target_ids)
{
  if (!input_ || !target_) {
    PCL_ERROR ("[pcl_mchmm::%s::compute] Source or target signatures are not set.\n",
               getClassName().c_str());
    return false;
  }
  auto fill =
      [] (const pcl::IndicesPtr& indices, std::size_t size, std::vector<int>& ids) {
        ids.clear();
        if (indices)
          ids.assign (indices->begin(), indices->end());
        else {
          ids.resize (size);
          std::iota (ids.begin(), ids.end(), 0);
        }
      };
  fill (indices_, input_->size(), source_ids);
  fill (target_indices_, target_->size(), target_ids);
  for (int id : source_ids)
    if (id < 0 || static_cast<std::size_t> (id) >= input_->size()) {
      PCL_ERROR ("[pcl_mchmm::%s::compute] Source index %d out of range.\n",
                 getClassName().c_str(),
                 id);
      return false;
    }
  for (int id : target_ids)
    if (id < 0 || static_cast<std::size_t> (id) >= target_->size()) {
      PCL_ERROR ("[pcl_mchmm::%s::compute] Target index %d out of range.\n",
                 getClassName().c_str(),
                 id);
      return false;
    }
  return true;
}

bool
CorrespondenceEstimationMCHMM::computeCostMatrix (Eigen::MatrixXd& cost)
{
  std::vector<int> source_ids, target_ids;
  return computeCostMatrix (cost, source_ids, target_ids);
}

bool
CorrespondenceEstimationMCHMM::computeCostMatrix (Eigen::MatrixXd& cost,
                                                  std::vector<int>& source_ids,
                                                  std::vector<int>& target_ids)
{
  if (!prepare (source_ids, target_ids))
    return false;
  auto unpack = [] (const pcl::PointCloud<MCHMMSignature>& cloud,
                    const std::vector<int>& ids,
                    std::vector<hmm::CircularGaussianHMM>& models,
                    std::vector<hmm::MultiSequence>& observations,
                    std::vector<hmm::ScoredKeypoint>& keys,
                    bool normalized) {
    models.resize (ids.size());
    observations.resize (ids.size());
    keys.assign (ids.size(), hmm::ScoredKeypoint());
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const MCHMMSignature& s = cloud[ids[k]];
      if (!fromSignature (s, models[k], observations[k]))
        continue;
      keys[k].model = &models[k];
      keys[k].observations = &observations[k];
      keys[k].self_term = s.self_score[normalized ? 1 : 0];
      keys[k].self_term_normalized = normalized;
      keys[k].has_self_term = true;
    }
  };
  std::vector<hmm::CircularGaussianHMM> source_models, target_models;
  std::vector<hmm::MultiSequence> source_obs, target_obs;
  std::vector<hmm::ScoredKeypoint> sources, targets;
  unpack (
      *input_, source_ids, source_models, source_obs, sources, settings_.normalized);
  unpack (
      *target_, target_ids, target_models, target_obs, targets, settings_.normalized);
  std::string error;
  if (!hmm::computeCostMatrix (sources, targets, settings_, cost, &error)) {
    PCL_ERROR ("[pcl_mchmm::%s::computeCostMatrix] %s\n",
               getClassName().c_str(),
               error.c_str());
    return false;
  }
  return true;
}

void
CorrespondenceEstimationMCHMM::determineCorrespondences (
    pcl::Correspondences& correspondences, double max_distance)
{
  correspondences.clear();
  std::vector<int> source_ids, target_ids;
  Eigen::MatrixXd cost;
  if (!computeCostMatrix (cost, source_ids, target_ids))
    return;
  for (Eigen::Index i = 0; i < cost.rows(); ++i) {
    Eigen::Index best;
    const double c = cost.row (i).minCoeff (&best);
    if (std::isfinite (c) && c <= max_distance)
      correspondences.emplace_back (
          source_ids[i], target_ids[best], static_cast<float> (c));
  }
}

void
CorrespondenceEstimationMCHMM::determineReciprocalCorrespondences (
    pcl::Correspondences& correspondences, double max_distance)
{
  correspondences.clear();
  std::vector<int> source_ids, target_ids;
  Eigen::MatrixXd cost;
  if (!computeCostMatrix (cost, source_ids, target_ids))
    return;
  for (Eigen::Index i = 0; i < cost.rows(); ++i) {
    Eigen::Index best_j, best_i;
    const double c = cost.row (i).minCoeff (&best_j);
    if (!std::isfinite (c) || c > max_distance)
      continue;
    cost.col (best_j).minCoeff (&best_i);
    if (best_i == i)
      correspondences.emplace_back (
          source_ids[i], target_ids[best_j], static_cast<float> (c));
  }
}

void
CorrespondenceEstimationMCHMM::determineTopKCorrespondences (
    pcl::Correspondences& correspondences, int k)
{
  correspondences.clear();
  std::vector<int> source_ids, target_ids;
  Eigen::MatrixXd cost;
  if (k < 1 || !computeCostMatrix (cost, source_ids, target_ids))
    return;
  std::vector<int> order (cost.cols());
  for (Eigen::Index i = 0; i < cost.rows(); ++i) {
    std::iota (order.begin(), order.end(), 0);
    const int kk = std::min<int> (k, static_cast<int> (order.size()));
    std::partial_sort (
        order.begin(), order.begin() + kk, order.end(), [&] (int a, int b) {
          return cost (i, a) < cost (i, b) || (cost (i, a) == cost (i, b) && a < b);
        });
    for (int r = 0; r < kk; ++r)
      if (std::isfinite (cost (i, order[r])))
        correspondences.emplace_back (source_ids[i],
                                      target_ids[order[r]],
                                      static_cast<float> (cost (i, order[r])));
  }
  std::stable_sort (correspondences.begin(),
                    correspondences.end(),
                    [] (const pcl::Correspondence& a, const pcl::Correspondence& b) {
                      return a.distance < b.distance;
                    });
}

} // namespace registration
} // namespace pcl_mchmm
