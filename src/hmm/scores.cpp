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

/** KL(N(μ1, diag v1) ‖ N(μ2, diag v2)). */
double
gaussianKL (const Eigen::MatrixXd& mu1,
            const Eigen::MatrixXd& var1,
            int i,
            const Eigen::MatrixXd& mu2,
            const Eigen::MatrixXd& var2,
            int j)
{
  double s = 0.0;
  for (Eigen::Index d = 0; d < mu1.cols(); ++d) {
    const double diff = mu2 (j, d) - mu1 (i, d);
    const double ratio = var1 (i, d) / var2 (j, d);
    s += ratio + diff * diff / var2 (j, d) - 1.0 - std::log (ratio);
  }
  return 0.5 * s;
}

/** One direction D(a‖b) of the state-matched bound. */
double
directedBound (const CircularGaussianHMM& a, const CircularGaussianHMM& b)
{
  const int n = a.numStates();
  const Eigen::VectorXd pi = stationaryDistribution (a.transition());
  Eigen::MatrixXd emission_kl (n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      emission_kl (i, j) =
          gaussianKL (a.means(), a.variances(), i, b.means(), b.variances(), j);
  Eigen::MatrixXd cost = pi.asDiagonal() * emission_kl;
  // State matching: a complete one-to-one assignment (no dummies) of a's states to b's.
  registration::AssignmentSettings complete;
  complete.dummy_quantile = -1.0;
  std::vector<int> phi;
  if (!registration::solveAssignment (cost, phi, nullptr, complete) ||
      std::find (phi.begin(), phi.end(), -1) != phi.end())
    return kInf;
  double total = 0.0;
  for (int i = 0; i < n; ++i) {
    double row_kl = 0.0;
    for (int k = 0; k < n; ++k) {
      const double p = a.transition() (i, k);
      if (p <= 0.0)
        continue;
      const double q = b.transition() (phi[i], phi[k]);
      if (q <= 0.0)
        return kInf;
      row_kl += p * std::log (p / q);
    }
    total += pi (i) * (row_kl + emission_kl (i, phi[i]));
  }
  return total;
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

double
modelDissimilarity (const CircularGaussianHMM& a, const CircularGaussianHMM& b)
{
  if (!a.isValid() || !b.isValid() || a.numStates() != b.numStates() ||
      a.dimension() != b.dimension())
    return kInf;
  const double ab = directedBound (a, b);
  const double ba = directedBound (b, a);
  if (!std::isfinite (ab) || !std::isfinite (ba))
    return kInf;
  return 0.5 * (ab + ba);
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
