#include <pcl_mchmm/hmm/scores.h>
#include <pcl_mchmm/registration/assignment.h>

#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl_mchmm {
namespace hmm {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double
selfTerm (const ScoredKeypoint& k, bool normalized)
{
  if (k.has_self_term && k.self_term_normalized == normalized)
    return k.self_term;
  if (!k.model || !k.observations)
    return -kInf;
  return meanLogLikelihood (*k.model, *k.observations, normalized);
}

double
crossTerm (const ScoredKeypoint& model_of,
           const ScoredKeypoint& obs_of,
           bool normalized)
{
  if (!model_of.model || !obs_of.observations)
    return -kInf;
  return meanLogLikelihood (*model_of.model, *obs_of.observations, normalized);
}

ScoredKeypoint
bare (const CircularGaussianHMM& model, const MultiSequence& obs)
{
  ScoredKeypoint k;
  k.model = &model;
  k.observations = &obs;
  return k;
}

} // namespace

double
meanLogLikelihood (const CircularGaussianHMM& model_i,
                   const MultiSequence& obs_j,
                   bool normalized)
{
  Eigen::Index count = 0;
  for (const Ring& ring : obs_j)
    count += ring.cols();
  if (count == 0 || !model_i.isValid())
    return -kInf;
  const double l = model_i.logLikelihood (obs_j, normalized);
  if (!std::isfinite (l))
    return -kInf;
  return l / static_cast<double> (count);
}

ScoredKeypoint
makeScoredKeypoint (const CircularGaussianHMM& model,
                    const MultiSequence& observations,
                    bool normalized)
{
  ScoredKeypoint k = bare (model, observations);
  k.self_term = meanLogLikelihood (model, observations, normalized);
  k.self_term_normalized = normalized;
  k.has_self_term = true;
  return k;
}

double
OneSidedScore::operator() (const ScoredKeypoint& i, const ScoredKeypoint& j) const
{
  return crossTerm (i, j, normalized);
}

double
OneSidedScore::operator() (const CircularGaussianHMM& model_i,
                           const MultiSequence& obs_i,
                           const CircularGaussianHMM& model_j,
                           const MultiSequence& obs_j) const
{
  return (*this) (bare (model_i, obs_i), bare (model_j, obs_j));
}

double
SmythScore::operator() (const ScoredKeypoint& i, const ScoredKeypoint& j) const
{
  const double l_ij = crossTerm (i, j, normalized);
  const double l_ji = crossTerm (j, i, normalized);
  if (!std::isfinite (l_ij) || !std::isfinite (l_ji))
    return -kInf;
  return 0.5 * (l_ij + l_ji);
}

double
SmythScore::operator() (const CircularGaussianHMM& model_i,
                        const MultiSequence& obs_i,
                        const CircularGaussianHMM& model_j,
                        const MultiSequence& obs_j) const
{
  return (*this) (bare (model_i, obs_i), bare (model_j, obs_j));
}

double
JuangRabinerDistance::fromTerms (double l_ij, double l_ji, double l_ii, double l_jj)
{
  if (!std::isfinite (l_ij) || !std::isfinite (l_ji) || !std::isfinite (l_ii) ||
      !std::isfinite (l_jj))
    return kInf;
  return 0.5 * ((l_jj - l_ij) + (l_ii - l_ji));
}

double
JuangRabinerDistance::operator() (const ScoredKeypoint& i,
                                  const ScoredKeypoint& j) const
{
  return fromTerms (crossTerm (i, j, normalized),
                    crossTerm (j, i, normalized),
                    selfTerm (i, normalized),
                    selfTerm (j, normalized));
}

double
JuangRabinerDistance::operator() (const CircularGaussianHMM& model_i,
                                  const MultiSequence& obs_i,
                                  const CircularGaussianHMM& model_j,
                                  const MultiSequence& obs_j) const
{
  return (*this) (bare (model_i, obs_i), bare (model_j, obs_j));
}

Eigen::VectorXd
stationaryDistribution (const Eigen::MatrixXd& A)
{
  const Eigen::Index n = A.rows();
  if (n == 0 || A.cols() != n)
    return Eigen::VectorXd();
  // π (A - I) = 0 with Σ π = 1: solve (A - I)^T π = 0, the last equation replaced by
  // the normalisation.
  Eigen::MatrixXd M = A.transpose() - Eigen::MatrixXd::Identity (n, n);
  M.row (n - 1).setOnes();
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero (n);
  rhs (n - 1) = 1.0;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr (M);
  Eigen::VectorXd pi = Eigen::VectorXd::Constant (n, 1.0 / n);
  if (qr.rank() == n) {
    Eigen::VectorXd x = qr.solve (rhs);
    x = x.cwiseMax (0.0);
    const double s = x.sum();
    if (std::isfinite (s) && s > 0.0)
      pi = x / s;
  }
  return pi;
}

ModelSummary::ModelSummary (const CircularGaussianHMM& model)
{
  if (!model.isValid())
    return;
  valid_ = true;
  pi_ = stationaryDistribution (model.transition());
  transition_ = model.transition();
  // log 0 = -inf marks an impossible transition (only read where the other model's
  // matching transition is possible).
  log_transition_ = transition_.array().log().matrix();
  means_ = model.means();
  variances_ = model.variances();
  log_variances_ = variances_.array().log().matrix();
}

void
ModelSummary::emissionKL (const ModelSummary& a, const ModelSummary& b, double* kl)
{
  const int n = static_cast<int> (a.transition_.rows());
  const int dim = static_cast<int> (a.means_.cols());
  // KL of diagonal Gaussians = ½ Σ_d [v1/v2 + (μ2-μ1)²/v2 - 1 - log v1 + log v2]. The
  // ratio is a division (not v1 · (1/v2)) so that identical models give exactly 0.
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double s = 0.0;
      for (int d = 0; d < dim; ++d) {
        const double diff = b.means_ (j, d) - a.means_ (i, d);
        s += (a.variances_ (i, d) + diff * diff) / b.variances_ (j, d) - 1.0 -
             (a.log_variances_ (i, d) - b.log_variances_ (j, d));
      }
      kl[i * n + j] = 0.5 * s;
    }
}

double
ModelSummary::directedBound (const ModelSummary& a, const ModelSummary& b)
{
  constexpr int kSmall = registration::kMaxSmallAssignment;
  const int n = static_cast<int> (a.transition_.rows());
  // Row-major n x n work arrays on the stack for the usual state counts.
  double small_kl[kSmall * kSmall], small_cost[kSmall * kSmall] = {};
  int small_phi[kSmall];
  std::vector<double> large_kl, large_cost;
  std::vector<int> large_phi;
  double* emission_kl = small_kl;
  double* cost = small_cost;
  int* phi = small_phi;
  if (n > kSmall) {
    large_kl.resize (static_cast<std::size_t> (n) * n);
    large_cost.resize (static_cast<std::size_t> (n) * n);
    emission_kl = large_kl.data();
    cost = large_cost.data();
  }
  emissionKL (a, b, emission_kl);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      cost[i * n + j] = a.pi_ (i) * emission_kl[i * n + j];
  // State matching φ: a complete one-to-one assignment of a's states to b's minimising
  // Σ_i π^a_i KL(N^a_i ‖ N^b_φ(i)).
  if (n <= kSmall)
    registration::solveSmallAssignment (small_cost, n, small_phi);
  else {
    registration::AssignmentSettings complete;
    complete.dummy_quantile = -1.0;
    const Eigen::MatrixXd C =
        Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>> (cost, n, n);
    if (!registration::solveAssignment (C, large_phi, nullptr, complete))
      return kInf;
    phi = large_phi.data();
  }
  double total = 0.0;
  for (int i = 0; i < n; ++i) {
    double row_kl = 0.0;
    for (int k = 0; k < n; ++k) {
      const double p = a.transition_ (i, k);
      if (p <= 0.0)
        continue;
      const double log_q = b.log_transition_ (phi[i], phi[k]);
      if (log_q == -kInf)
        return kInf;
      row_kl += p * (a.log_transition_ (i, k) - log_q);
    }
    total += a.pi_ (i) * (row_kl + emission_kl[i * n + phi[i]]);
  }
  return total;
}

double
ModelSummary::directedLowerBound (const ModelSummary& a, const ModelSummary& b)
{
  constexpr int kSmall = registration::kMaxSmallAssignment;
  const int n = static_cast<int> (a.transition_.rows());
  double small_kl[kSmall * kSmall];
  std::vector<double> large_kl;
  double* kl = small_kl;
  if (n > kSmall) {
    large_kl.resize (static_cast<std::size_t> (n) * n);
    kl = large_kl.data();
  }
  emissionKL (a, b, kl);
  double total = 0.0;
  for (int i = 0; i < n; ++i)
    total += a.pi_ (i) * *std::min_element (kl + i * n, kl + (i + 1) * n);
  return total;
}

double
modelDissimilarityLowerBound (const ModelSummary& a, const ModelSummary& b)
{
  if (!a.valid_ || !b.valid_ || a.transition_.rows() != b.transition_.rows() ||
      a.means_.cols() != b.means_.cols())
    return kInf;
  return 0.5 * (ModelSummary::directedLowerBound (a, b) +
                ModelSummary::directedLowerBound (b, a));
}

double
modelDissimilarity (const ModelSummary& a, const ModelSummary& b)
{
  if (!a.valid_ || !b.valid_ || a.transition_.rows() != b.transition_.rows() ||
      a.means_.cols() != b.means_.cols())
    return kInf;
  const double ab = ModelSummary::directedBound (a, b);
  const double ba = ModelSummary::directedBound (b, a);
  if (!std::isfinite (ab) || !std::isfinite (ba))
    return kInf;
  return 0.5 * (ab + ba);
}

double
modelDissimilarity (const CircularGaussianHMM& a, const CircularGaussianHMM& b)
{
  return modelDissimilarity (ModelSummary (a), ModelSummary (b));
}

double
ModelDissimilarity::operator() (const ScoredKeypoint& i, const ScoredKeypoint& j) const
{
  if (!i.model || !j.model)
    return kInf;
  return modelDissimilarity (*i.model, *j.model);
}

} // namespace hmm
} // namespace pcl_mchmm
