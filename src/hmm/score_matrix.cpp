#include <pcl_mchmm/hmm/score_matrix.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace pcl_mchmm {
namespace hmm {

bool
parseScoreType (const std::string& name, ScoreType& type)
{
  if (name == "one-sided" || name == "onesided" || name == "one_sided")
    type = ScoreType::OneSided;
  else if (name == "smyth")
    type = ScoreType::Smyth;
  else if (name == "jr" || name == "juang-rabiner" || name == "juang_rabiner")
    type = ScoreType::JuangRabiner;
  else
    return false;
  return true;
}

std::string
toString (ScoreType type)
{
  switch (type) {
  case ScoreType::OneSided:
    return "one-sided";
  case ScoreType::Smyth:
    return "smyth";
  case ScoreType::JuangRabiner:
    return "jr";
  }
  return "?";
}

namespace {

bool
usable (const ScoredKeypoint& k)
{
  return k.model != nullptr && k.observations != nullptr && !k.observations->empty() &&
         k.model->isValid();
}

double
selfTerm (const ScoredKeypoint& k, bool normalized)
{
  if (k.has_self_term && k.self_term_normalized == normalized)
    return k.self_term;
  return meanLogLikelihood (*k.model, *k.observations, normalized);
}

} // namespace

bool
computeCostMatrix (const std::vector<ScoredKeypoint>& sources,
                   const std::vector<ScoredKeypoint>& targets,
                   const ScoreMatrixSettings& settings,
                   Eigen::MatrixXd& cost,
                   std::string* error)
{
  const int m = static_cast<int> (sources.size()),
            n = static_cast<int> (targets.size());
  const double inf = std::numeric_limits<double>::infinity();
  cost.setConstant (m, n, inf);
  if (settings.prefilter_top_k < 0) {
    if (error != nullptr)
      *error = "computeCostMatrix: prefilter_top_k must be >= 0";
    return false;
  }
  // Rings of one dimension have no likelihood under a model of another: keypoints
  // described with two observation sets (two presets) are an error, not a matrix of
  // +inf.
  int dim = 0;
  for (const auto* side : {&sources, &targets})
    for (const ScoredKeypoint& k : *side) {
      if (!usable (k))
        continue;
      if (dim == 0)
        dim = k.model->dimension();
      else if (k.model->dimension() != dim) {
        if (error != nullptr)
          *error = "computeCostMatrix: keypoints with " + std::to_string (dim) +
                   " and with " + std::to_string (k.model->dimension()) +
                   " observation rows: describe both sides with the same preset and "
                   "observations";
        return false;
      }
    }
  const bool symmetric = settings.type != ScoreType::OneSided;
  const bool normalized = settings.normalized;
  std::vector<double> self_source (m, 0.0), self_target (n, 0.0);
  if (settings.type == ScoreType::JuangRabiner) {
#pragma omp parallel for schedule(dynamic, 1)                                          \
    num_threads(std::max(1, settings.num_threads))
    for (int i = 0; i < m; ++i)
      if (usable (sources[i]))
        self_source[i] = selfTerm (sources[i], normalized);
#pragma omp parallel for schedule(dynamic, 1)                                          \
    num_threads(std::max(1, settings.num_threads))
    for (int j = 0; j < n; ++j)
      if (usable (targets[j]))
        self_target[j] = selfTerm (targets[j], normalized);
  }

  // The pre-filter's model-only terms, once per keypoint instead of once per pair.
  std::vector<ModelSummary> summary_source, summary_target;
  if (settings.prefilter_top_k > 0) {
    summary_source.resize (m);
    summary_target.resize (n);
#pragma omp parallel for schedule(static) num_threads(std::max(1, settings.num_threads))
    for (int i = 0; i < m; ++i)
      if (usable (sources[i]))
        summary_source[i] = ModelSummary (*sources[i].model);
#pragma omp parallel for schedule(static) num_threads(std::max(1, settings.num_threads))
    for (int j = 0; j < n; ++j)
      if (usable (targets[j]))
        summary_target[j] = ModelSummary (*targets[j].model);
  }

#pragma omp parallel for schedule(dynamic, 1)                                          \
    num_threads(std::max(1, settings.num_threads))
  for (int i = 0; i < m; ++i) {
    if (!usable (sources[i]))
      continue;
    std::vector<int> candidates;
    candidates.reserve (n);
    for (int j = 0; j < n; ++j)
      if (usable (targets[j]))
        candidates.push_back (j);
    if (settings.prefilter_top_k > 0 &&
        static_cast<int> (candidates.size()) > settings.prefilter_top_k) {
      // The k lowest modelDissimilarity values (ties by index, so the selection is
      // deterministic), visiting targets by increasing lower bound: once the bound
      // exceeds the k-th best value found, no later target can enter, so the state
      // matching runs only for the targets whose bound is competitive.
      const std::size_t k = static_cast<std::size_t> (settings.prefilter_top_k);
      std::vector<std::pair<double, int>> bound;
      bound.reserve (candidates.size());
      for (int j : candidates)
        bound.emplace_back (
            modelDissimilarityLowerBound (summary_source[i], summary_target[j]), j);
      std::sort (bound.begin(), bound.end());
      std::vector<std::pair<double, int>> best; // max-heap of (value, index)
      best.reserve (k + 1);
      for (const auto& [lower, j] : bound) {
        if (best.size() == k) {
          // The margin covers round-off between the bound and the value (both sum the
          // same KL terms in different orders).
          const double worst = best.front().first;
          if (lower > worst + 1e-9 * (1.0 + std::abs (worst)))
            break;
        }
        const std::pair<double, int> entry (
            modelDissimilarity (summary_source[i], summary_target[j]), j);
        if (best.size() < k) {
          best.push_back (entry);
          std::push_heap (best.begin(), best.end());
        }
        else if (entry < best.front()) {
          std::pop_heap (best.begin(), best.end());
          best.back() = entry;
          std::push_heap (best.begin(), best.end());
        }
      }
      candidates.clear();
      for (const auto& entry : best)
        candidates.push_back (entry.second);
      std::sort (candidates.begin(), candidates.end());
    }
    for (int j : candidates) {
      const double l_ij =
          meanLogLikelihood (*sources[i].model, *targets[j].observations, normalized);
      if (!symmetric) {
        cost (i, j) = -l_ij;
        continue;
      }
      const double l_ji =
          meanLogLikelihood (*targets[j].model, *sources[i].observations, normalized);
      if (settings.type == ScoreType::Smyth)
        cost (i, j) = -0.5 * (l_ij + l_ji);
      else
        cost (i, j) = JuangRabinerDistance::fromTerms (
            l_ij, l_ji, self_source[i], self_target[j]);
    }
  }
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j)
      if (std::isnan (cost (i, j)))
        cost (i, j) = inf;
  return true;
}

} // namespace hmm
} // namespace pcl_mchmm
