// Circular Baum-Welch training (method.md §6.3): k-means++ initialisation on z-scored
// features, EM with the wrap-around transition, pseudo-counts, floors, empty-state
// re-seeding, and restarts.

#include <pcl_mchmm/hmm/circular_hmm.h>
#include <pcl_mchmm/hmm/random.h>

#include <Eigen/Core>

#include "forward_backward.h"
#include "nearest_centers.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace pcl_mchmm {
namespace hmm {

namespace {

/** The training data, validated once: non-empty rings, concatenated observations and
 * data statistics. */
struct TrainingData {
  std::vector<const Ring*> rings;
  std::vector<Eigen::Index> offsets; ///< column of ring r's first observation in `all`
  Eigen::MatrixXd all;               ///< D x Σ T_r, rings concatenated
  Eigen::VectorXd mean;              ///< D
  Eigen::VectorXd variance; ///< D, population variance of the training observations
  Eigen::VectorXd variance_floor; ///< D, σ²_floor,d
  Eigen::Index total = 0;
  int dim = 0;
};

} // namespace

bool
HMMTrainingSettings::validate (std::string* error) const
{
  const HMMTrainingSettings& s = *this;
  std::string why;
  auto finite_nonneg = [] (double v) { return std::isfinite (v) && v >= 0.0; };
  if (s.num_states < 1)
    why = "num_states must be >= 1";
  else if (s.max_iterations < 1 || s.min_iterations < 0)
    why = "max_iterations must be >= 1 and min_iterations >= 0";
  else if (!finite_nonneg (s.tolerance))
    why = "tolerance must be finite and >= 0";
  else if (s.restarts < 1 || s.kmeans_restarts < 1 || s.kmeans_max_iterations < 1)
    why = "restarts, kmeans_restarts and kmeans_max_iterations must be >= 1";
  else if (!finite_nonneg (s.transition_pseudo_count))
    why = "transition_pseudo_count must be finite and >= 0";
  else if (!finite_nonneg (s.transition_floor) ||
           s.transition_floor * s.num_states >= 1.0)
    why = "transition_floor must be in [0, 1/num_states)";
  else if (!finite_nonneg (s.variance_floor_ratio))
    why = "variance_floor_ratio must be finite and >= 0";
  else if (!(std::isfinite (s.variance_floor_absolute) &&
             s.variance_floor_absolute > 0.0))
    why = "variance_floor_absolute must be finite and > 0";
  else if (!finite_nonneg (s.empty_state_fraction))
    why = "empty_state_fraction must be finite and >= 0";
  else
    return true;
  if (error != nullptr)
    *error = why;
  return false;
}

namespace {

bool
prepareData (const MultiSequence& rings,
             const HMMTrainingSettings& settings,
             TrainingData& data,
             std::string& why)
{
  if (rings.empty()) {
    why = "no rings";
    return false;
  }
  int dim = -1;
  for (std::size_t r = 0; r < rings.size(); ++r) {
    const Ring& ring = rings[r];
    if (ring.cols() == 0)
      continue;
    if (dim < 0)
      dim = static_cast<int> (ring.rows());
    if (ring.rows() != dim || dim < 1) {
      std::ostringstream os;
      os << "ring " << r << " has dimension " << ring.rows() << ", expected " << dim;
      why = os.str();
      return false;
    }
    if (!ring.allFinite()) {
      std::ostringstream os;
      os << "ring " << r << " contains NaN or Inf";
      why = os.str();
      return false;
    }
    data.rings.push_back (&ring);
    data.offsets.push_back (data.total);
    data.total += ring.cols();
  }
  if (data.rings.empty()) {
    why = "all rings are empty";
    return false;
  }
  if (data.total < settings.num_states) {
    std::ostringstream os;
    os << "too few observations: " << data.total
       << " < num_states = " << settings.num_states;
    why = os.str();
    return false;
  }
  data.dim = dim;
  data.all.resize (dim, data.total);
  for (std::size_t r = 0; r < data.rings.size(); ++r)
    data.all.middleCols (data.offsets[r], data.rings[r]->cols()) = *data.rings[r];
  // Two-pass mean / variance in a fixed order.
  data.mean = Eigen::VectorXd::Zero (dim);
  for (Eigen::Index t = 0; t < data.total; ++t)
    data.mean += data.all.col (t);
  data.mean /= static_cast<double> (data.total);
  data.variance = Eigen::VectorXd::Zero (dim);
  for (Eigen::Index t = 0; t < data.total; ++t)
    data.variance += (data.all.col (t) - data.mean).array().square().matrix();
  data.variance /= static_cast<double> (data.total);
  Eigen::VectorXd floor_source = data.variance;
  if (settings.data_variance.size() > 0) {
    if (settings.data_variance.size() != dim || !settings.data_variance.allFinite() ||
        (settings.data_variance.array() < 0.0).any()) {
      why = "data_variance must be empty or have D finite, non-negative entries";
      return false;
    }
    floor_source = settings.data_variance;
  }
  data.variance_floor = (settings.variance_floor_ratio * floor_source.array())
                            .max (settings.variance_floor_absolute);
  return true;
}

// === k-means++ (on z-scored data)
// ---------------------------------------------------------------------

struct KMeansResult {
  std::vector<int> labels;
  double inertia = std::numeric_limits<double>::infinity();
};

/** kDim > 0: compile-time dimension (unrolled); kDim == 0: run-time `dim`. */
template <int kDim>
inline double
squaredDistance (const double* a, const double* b, int dim)
{
  const int n = kDim > 0 ? kDim : dim;
  double s = 0.0;
  for (int d = 0; d < n; ++d) {
    const double diff = a[d] - b[d];
    s += diff * diff;
  }
  return s;
}

/** Draws an index with probability ∝ w (w >= 0, total > 0), by a fixed-order cumulative
 * sum. */
Eigen::Index
drawWeighted (const std::vector<double>& w, double total, std::mt19937_64& rng)
{
  const double u = uniform01 (rng) * total;
  double cum = 0.0;
  Eigen::Index last_positive = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (w[i] > 0.0)
      last_positive = static_cast<Eigen::Index> (i);
    cum += w[i];
    if (u < cum)
      return static_cast<Eigen::Index> (i);
  }
  return last_positive;
}

template <int kDim>
KMeansResult
kmeansOnce (const Eigen::MatrixXd& z, int k, int max_iterations, std::mt19937_64& rng)
{
  const int dim = static_cast<int> (z.rows());
  const Eigen::Index n = z.cols();
  const double* pts = z.data();
  std::vector<double> centers (static_cast<std::size_t> (k) * dim);
  std::vector<double> dist2 (n);
  // Seeding: first center uniform, then ∝ squared distance to the nearest chosen
  // center.
  Eigen::Index first =
      static_cast<Eigen::Index> (uniformIndex (rng, static_cast<std::uint64_t> (n)));
  std::copy (pts + first * dim, pts + (first + 1) * dim, centers.begin());
  for (Eigen::Index i = 0; i < n; ++i)
    dist2[i] = squaredDistance<kDim> (pts + i * dim, centers.data(), dim);
  for (int c = 1; c < k; ++c) {
    double total = 0.0;
    for (Eigen::Index i = 0; i < n; ++i)
      total += dist2[i];
    const Eigen::Index pick = total > 0.0 ? drawWeighted (dist2, total, rng)
                                          : static_cast<Eigen::Index> (uniformIndex (
                                                rng, static_cast<std::uint64_t> (n)));
    double* center = centers.data() + static_cast<std::size_t> (c) * dim;
    std::copy (pts + pick * dim, pts + (pick + 1) * dim, center);
    for (Eigen::Index i = 0; i < n; ++i)
      dist2[i] =
          std::min (dist2[i], squaredDistance<kDim> (pts + i * dim, center, dim));
  }
  // Lloyd iterations.
  KMeansResult result;
  result.labels.assign (n, -1);
  std::vector<double> sums (centers.size());
  std::vector<Eigen::Index> counts (k);
  std::vector<int> nearest_label (n);
  std::vector<double> nearest_d (n);
  const bool avx2 = detail::cpuHasAvx2Fma();
  for (int it = 0; it < max_iterations; ++it) {
    Eigen::Index done = 0;
#ifdef PCL_MCHMM_AVX2_DISPATCH
    if constexpr (kDim == 4 || kDim == 5)
      if (avx2)
        done = detail::nearestCentersAvx2<kDim> (
            pts, n, centers.data(), k, nearest_label.data(), nearest_d.data());
#endif
    for (Eigen::Index i = done; i < n; ++i) {
      int best = 0;
      double best_d = squaredDistance<kDim> (pts + i * dim, centers.data(), dim);
      for (int c = 1; c < k; ++c) {
        const double d =
            squaredDistance<kDim> (pts + i * dim, centers.data() + c * dim, dim);
        if (d < best_d) {
          best_d = d;
          best = c;
        }
      }
      nearest_label[i] = best;
      nearest_d[i] = best_d;
    }
    const bool changed = nearest_label != result.labels;
    result.labels.swap (nearest_label);
    if (!changed)
      break;
    // (The last pass's labels stay in result.labels; nearest_label holds the previous
    // ones and is overwritten by the next pass.)
    std::fill (sums.begin(), sums.end(), 0.0);
    std::fill (counts.begin(), counts.end(), 0);
    for (Eigen::Index i = 0; i < n; ++i) {
      const int c = result.labels[i];
      ++counts[c];
      for (int d = 0; d < dim; ++d)
        sums[c * dim + d] += pts[i * dim + d];
    }
    for (int c = 0; c < k; ++c)
      if (counts[c] > 0) // an empty cluster keeps its center
        for (int d = 0; d < dim; ++d)
          centers[c * dim + d] = sums[c * dim + d] / static_cast<double> (counts[c]);
  }
  // Inertia of the last pass, summed in point order: only the last pass's is used, so
  // the sequential sum (a chain of dependent additions) runs once, not every pass.
  result.inertia = 0.0;
  for (Eigen::Index i = 0; i < n; ++i)
    result.inertia += nearest_d[i];
  return result;
}

/** Initial model from a labelling: cluster means / floored variances, A from label
 * transitions (wrap included) with +1 Laplace smoothing. Empty clusters get the global
 * mean and variance. */
CircularGaussianHMM
modelFromLabels (const TrainingData& data,
                 const std::vector<int>& labels,
                 int n,
                 const HMMTrainingSettings& settings)
{
  const int dim = data.dim;
  Eigen::MatrixXd means = Eigen::MatrixXd::Zero (n, dim);
  Eigen::MatrixXd vars = Eigen::MatrixXd::Zero (n, dim);
  Eigen::VectorXd counts = Eigen::VectorXd::Zero (n);
  for (Eigen::Index t = 0; t < data.total; ++t) {
    means.row (labels[t]) += data.all.col (t).transpose();
    counts (labels[t]) += 1.0;
  }
  for (int j = 0; j < n; ++j)
    if (counts (j) > 0.0)
      means.row (j) /= counts (j);
    else
      means.row (j) = data.mean.transpose();
  for (Eigen::Index t = 0; t < data.total; ++t)
    vars.row (labels[t]) += (data.all.col (t).transpose() - means.row (labels[t]))
                                .array()
                                .square()
                                .matrix();
  for (int j = 0; j < n; ++j) {
    if (counts (j) > 0.0)
      vars.row (j) /= counts (j);
    else
      vars.row (j) = data.variance.transpose();
    vars.row (j) = vars.row (j).cwiseMax (data.variance_floor.transpose());
  }
  Eigen::MatrixXd A = Eigen::MatrixXd::Ones (n, n); // +1 Laplace
  for (std::size_t r = 0; r < data.rings.size(); ++r) {
    const Eigen::Index off = data.offsets[r];
    const Eigen::Index T = data.rings[r]->cols();
    for (Eigen::Index t = 0; t < T; ++t)
      A (labels[off + t], labels[off + (t + 1) % T]) += 1.0;
  }
  for (int j = 0; j < n; ++j) {
    A.row (j) /= A.row (j).sum();
    A.row (j) = A.row (j).cwiseMax (settings.transition_floor);
    A.row (j) /= A.row (j).sum();
  }
  CircularGaussianHMM model;
  model.setParameters (A, means, vars);
  return model;
}

// === EM
// ------------------------------------------------------------------------------------------------

struct RunResult {
  CircularGaussianHMM model;
  double log_likelihood = -std::numeric_limits<double>::infinity();
  int iterations = 0;
  bool converged = false;
  int reseeded = 0;
  double max_decrease = 0.0;
  std::vector<double> trace;
  bool ok = false;
  std::string message;
};

/** M-step (method.md §6.3). Returns the number of re-seeded states; `reseed_budget[j]`
 * limits re-seeding to once per state and restart, so that degenerate data cannot
 * re-seed forever. */
int
mStep (const TrainingData& data,
       const SufficientStatistics& stats,
       const HMMTrainingSettings& settings,
       std::vector<int>& reseed_budget,
       CircularGaussianHMM& model)
{
  const int n = static_cast<int> (stats.occupancy.size());
  const int dim = data.dim;
  const double eps = settings.transition_pseudo_count;
  Eigen::MatrixXd A (n, n);
  for (int j = 0; j < n; ++j) {
    double row = 0.0;
    for (int k = 0; k < n; ++k) {
      A (j, k) = stats.transitions (j, k) + eps;
      row += A (j, k);
    }
    if (row > 0.0)
      A.row (j) /= row;
    else
      A.row (j).setConstant (1.0 / n);
    A.row (j) = A.row (j).cwiseMax (settings.transition_floor);
    A.row (j) /= A.row (j).sum();
  }
  const double empty_threshold =
      settings.empty_state_fraction * static_cast<double> (data.total) / n;
  Eigen::MatrixXd means (n, dim);
  std::vector<bool> empty (n, false);
  for (int j = 0; j < n; ++j) {
    const double g = stats.occupancy (j);
    if (!(g > 0.0) || g < empty_threshold)
      empty[j] = true;
    means.row (j) = g > 0.0 ? (stats.weighted_sum.row (j) / g).eval()
                            : model.means().row (j).eval();
  }
  // Second pass: S2_jd = Σ γ (o - μ_j)².
  Eigen::MatrixXd s2 = Eigen::MatrixXd::Zero (n, dim);
  for (Eigen::Index t = 0; t < data.total; ++t)
    for (int d = 0; d < dim; ++d) {
      const double o = data.all (d, t);
      for (int j = 0; j < n; ++j) {
        const double diff = o - means (j, d);
        s2 (j, d) += stats.gamma (j, t) * diff * diff;
      }
    }
  Eigen::MatrixXd vars (n, dim);
  for (int j = 0; j < n; ++j)
    for (int d = 0; d < dim; ++d) {
      const double g = stats.occupancy (j);
      const double v = g > 0.0 ? s2 (j, d) / g : data.variance (d);
      vars (j, d) = std::max (v, data.variance_floor (d));
    }
  // Re-seed empty states at the worst-explained observations (lowest max_j γ), one
  // distinct observation per state.
  int reseeded = 0;
  std::vector<Eigen::Index> used;
  for (int j = 0; j < n; ++j) {
    if (!empty[j] || reseed_budget[j] <= 0)
      continue;
    Eigen::Index worst = -1;
    double worst_value = std::numeric_limits<double>::infinity();
    for (Eigen::Index t = 0; t < data.total; ++t) {
      const double v = stats.gamma.col (t).maxCoeff();
      if (v < worst_value && std::find (used.begin(), used.end(), t) == used.end()) {
        worst_value = v;
        worst = t;
      }
    }
    if (worst < 0)
      break;
    used.push_back (worst);
    means.row (j) = data.all.col (worst).transpose();
    vars.row (j) = data.variance.transpose().cwiseMax (data.variance_floor.transpose());
    --reseed_budget[j];
    ++reseeded;
  }
  model.setParameters (A, means, vars);
  return reseeded;
}

template <int N, int D>
RunResult
runEM (const TrainingData& data,
       const HMMTrainingSettings& settings,
       CircularGaussianHMM init)
{
  RunResult run;
  detail::ForwardBackwardKernel<N, D> kernel;
  SufficientStatistics stats;
  CircularGaussianHMM model = std::move (init);
  kernel.setModel (model);
  if (!detail::runEStep (kernel, data.rings, data.total, stats)) {
    run.message = "the initial model gives probability 0 to a ring";
    return run;
  }
  double previous = stats.log_likelihood;
  run.trace.push_back (previous);
  run.model = model;
  run.log_likelihood = previous;
  run.ok = true;
  std::vector<int> reseed_budget (model.numStates(), 1);
  for (int it = 1; it <= settings.max_iterations; ++it) {
    const int reseeded = mStep (data, stats, settings, reseed_budget, model);
    run.reseeded += reseeded;
    kernel.setModel (model);
    if (!detail::runEStep (kernel, data.rings, data.total, stats)) {
      run.message = "EM stopped: a re-estimated model gives probability 0 to a ring";
      break;
    }
    const double ll = stats.log_likelihood;
    run.trace.push_back (ll);
    run.iterations = it;
    if (reseeded == 0)
      run.max_decrease = std::max (run.max_decrease, previous - ll);
    if (ll > run.log_likelihood) {
      run.log_likelihood = ll;
      run.model = model;
    }
    if (reseeded == 0 && it >= settings.min_iterations &&
        (ll - previous) / static_cast<double> (data.total) < settings.tolerance) {
      run.converged = true;
      break;
    }
    previous = ll;
  }
  return run;
}

template <int N, int D>
bool
fitImpl (const TrainingData& data,
         const HMMTrainingSettings& settings,
         CircularGaussianHMM& model,
         FitReport& report)
{
  const int n = settings.num_states;
  // z-scored copy for k-means only (a constant feature maps to 0).
  Eigen::MatrixXd z (data.dim, data.total);
  for (int d = 0; d < data.dim; ++d) {
    const double sd = std::sqrt (data.variance (d));
    const double inv = sd > 0.0 ? 1.0 / sd : 1.0;
    z.row (d) = (data.all.row (d).array() - data.mean (d)) * inv;
  }
  RunResult best;
  int best_restart = -1;
  report.reseeded_states = 0;
  report.max_decrease = 0.0;
  for (int r = 0; r < settings.restarts; ++r) {
    std::mt19937_64 rng (deriveSeed (settings.seed, static_cast<std::uint64_t> (r)));
    KMeansResult clustering;
    for (int k = 0; k < settings.kmeans_restarts; ++k) {
      KMeansResult candidate =
          data.dim == 4   ? kmeansOnce<4> (z, n, settings.kmeans_max_iterations, rng)
          : data.dim == 5 ? kmeansOnce<5> (z, n, settings.kmeans_max_iterations, rng)
                          : kmeansOnce<0> (z, n, settings.kmeans_max_iterations, rng);
      if (candidate.inertia < clustering.inertia)
        clustering = std::move (candidate);
    }
    RunResult run = runEM<N, D> (
        data, settings, modelFromLabels (data, clustering.labels, n, settings));
    report.reseeded_states += run.reseeded;
    report.max_decrease = std::max (report.max_decrease, run.max_decrease);
    if (run.ok && (best_restart < 0 || run.log_likelihood > best.log_likelihood)) {
      best = std::move (run);
      best_restart = r;
    }
  }
  if (best_restart < 0) {
    report.message = "fitCircularHMM: every restart failed";
    return false;
  }
  model = best.model;
  report.log_likelihood = best.log_likelihood;
  report.iterations = best.iterations;
  report.restart_used = best_restart;
  report.converged = best.converged;
  report.log_likelihood_trace = std::move (best.trace);
  std::ostringstream os;
  os << "fitCircularHMM: LL " << best.log_likelihood << " ("
     << best.log_likelihood / data.total << " nats/obs) after " << best.iterations
     << " iterations of restart " << best_restart
     << (best.converged ? ", converged" : ", not converged");
  if (!best.message.empty())
    os << "; " << best.message;
  report.message = os.str();
  return true;
}

} // namespace

bool
fitCircularHMM (const MultiSequence& rings,
                const HMMTrainingSettings& settings,
                CircularGaussianHMM& model,
                FitReport* report)
{
  FitReport local;
  FitReport& rep = report ? *report : local;
  rep = FitReport();
  std::string why;
  if (!settings.validate (&why)) {
    rep.message = "fitCircularHMM: invalid settings: " + why;
    return false;
  }
  TrainingData data;
  if (!prepareData (rings, settings, data, why)) {
    rep.message = "fitCircularHMM: invalid input: " + why;
    return false;
  }
  switch (detail::fixedKernelDimension (settings.num_states, data.dim)) {
  case 4:
    return fitImpl<6, 4> (data, settings, model, rep);
  case 5:
    return fitImpl<6, 5> (data, settings, model, rep);
  }
  return fitImpl<Eigen::Dynamic, Eigen::Dynamic> (data, settings, model, rep);
}

} // namespace hmm
} // namespace pcl_mchmm
