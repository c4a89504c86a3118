#include <pcl_mchmm/hmm/circular_hmm.h>
#include <pcl_mchmm/hmm/random.h>

#include <Eigen/Core>

#include "forward_backward.h"

#include <cmath>
#include <limits>
#include <sstream>

namespace pcl_mchmm {
namespace hmm {

namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

bool
ringUsable (const Ring& ring, int dim)
{
  return ring.rows() == dim && ring.cols() > 0 && ring.allFinite();
}

/** Sum of log P over [begin, end), skipping empty rings; -inf on any invalid or
 * impossible ring. */
template <int N, int D>
double
logLikelihoodImpl (const CircularGaussianHMM& model,
                   const Ring* begin,
                   const Ring* end,
                   bool normalized)
{
  detail::ForwardBackwardKernel<N, D> kernel, second;
  kernel.setModel (model);
  second.setModel (model);
  double total = 0.0;
  int cached_length = -1;
  double cached_log_trace = 0.0;
  auto add = [&] (double l, int T) {
    if (!std::isfinite (l))
      return false;
    if (normalized) {
      if (T != cached_length) {
        cached_length = T;
        cached_log_trace = model.logTraceTransitionPower (T);
      }
      if (!std::isfinite (cached_log_trace))
        return false;
      l -= cached_log_trace;
    }
    total += l;
    return true;
  };
  for (const Ring* ring = begin; ring != end; ++ring) {
    if (ring->cols() == 0)
      continue;
    // Shape only: a non-finite observation makes every state's log-density NaN or
    // -inf at that step, which computeEmissions flags (forward then returns -inf), so
    // the scoring loop skips a separate finiteness pass over every ring of every pair.
    if (ring->rows() != model.dimension())
      return kNegInf;
    const int T = static_cast<int> (ring->cols());
    kernel.computeEmissions (*ring);
    // Rings of equal length (the usual case: all are resampled to the same count) go
    // through the forward pass two at a time; the sum keeps the ring order.
    const Ring* next = ring + 1;
    if (next != end && next->cols() == T && next->rows() == model.dimension()) {
      second.computeEmissions (*next);
      double l = 0.0, l_next = 0.0;
      kernel.forwardPair (second, T, l, l_next);
      if (!add (l, T) || !add (l_next, T))
        return kNegInf;
      ring = next;
      continue;
    }
    if (!add (kernel.forward (T, false), T))
      return kNegInf;
  }
  return total;
}

double
logLikelihoodDispatch (const CircularGaussianHMM& model,
                       const Ring* begin,
                       const Ring* end,
                       bool normalized)
{
  if (!model.isValid())
    return kNegInf;
  switch (detail::fixedKernelDimension (model)) {
  case 4:
    return logLikelihoodImpl<6, 4> (model, begin, end, normalized);
  case 5:
    return logLikelihoodImpl<6, 5> (model, begin, end, normalized);
  }
  return logLikelihoodImpl<Eigen::Dynamic, Eigen::Dynamic> (
      model, begin, end, normalized);
}

template <int N, int D>
bool
posteriorsImpl (const CircularGaussianHMM& model, const Ring& ring, RingPosteriors& out)
{
  detail::ForwardBackwardKernel<N, D> kernel;
  kernel.setModel (model);
  const int T = static_cast<int> (ring.cols());
  kernel.computeEmissions (ring);
  const double l = kernel.forward (T, true);
  if (!std::isfinite (l))
    return false;
  typename detail::ForwardBackwardKernel<N, D>::MatNN xi_accum (model.numStates(),
                                                                model.numStates());
  xi_accum.setZero();
  out.gamma.resize (model.numStates(), T);
  kernel.backward (T, out.gamma, xi_accum, &out.xi);
  out.log_likelihood = l;
  return true;
}

template <int N, int D>
bool
statisticsImpl (const CircularGaussianHMM& model,
                const std::vector<const Ring*>& rings,
                Eigen::Index total,
                SufficientStatistics& stats)
{
  detail::ForwardBackwardKernel<N, D> kernel;
  kernel.setModel (model);
  return detail::runEStep (kernel, rings, total, stats);
}

} // namespace

// === Constructors

CircularGaussianHMM::CircularGaussianHMM() = default;

CircularGaussianHMM::CircularGaussianHMM (int num_states, int dim)
{
  if (num_states < 1 || dim < 1)
    return;
  transition_ = Eigen::MatrixXd::Constant (num_states, num_states, 1.0 / num_states);
  means_ = Eigen::MatrixXd::Zero (num_states, dim);
  variances_ = Eigen::MatrixXd::Ones (num_states, dim);
}

// === Methods

bool
CircularGaussianHMM::setParameters (const Eigen::MatrixXd& A,
                                    const Eigen::MatrixXd& means,
                                    const Eigen::MatrixXd& variances,
                                    std::string* error)
{
  auto fail = [error] (const std::string& why) {
    if (error)
      *error = "CircularGaussianHMM::setParameters: " + why;
    return false;
  };
  const Eigen::Index n = A.rows();
  if (n < 1 || A.cols() != n)
    return fail ("the transition matrix must be square with at least one state");
  if (means.rows() != n || means.cols() < 1)
    return fail ("means must be N x D with N = transition().rows() and D >= 1");
  if (variances.rows() != n || variances.cols() != means.cols())
    return fail ("variances must have the shape of means (N x D)");
  if (!A.allFinite() || !means.allFinite() || !variances.allFinite())
    return fail ("parameters must be finite");
  if ((A.array() < 0.0).any())
    return fail ("transition probabilities must be >= 0");
  if (!(variances.array() > 0.0).all())
    return fail ("variances must be > 0");
  Eigen::MatrixXd A_normalised = A;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double s = A.row (j).sum();
    if (!(std::abs (s - 1.0) <= 1e-8)) {
      std::ostringstream os;
      os << "row " << j << " of the transition matrix sums to " << s << ", not 1";
      return fail (os.str());
    }
    A_normalised.row (j) /= s;
  }
  transition_ = A_normalised;
  means_ = means;
  variances_ = variances;
  return true;
}

bool
CircularGaussianHMM::isValid() const
{
  return transition_.rows() >= 1 && transition_.cols() == transition_.rows() &&
         means_.rows() == transition_.rows() && means_.cols() >= 1 &&
         variances_.rows() == means_.rows() && variances_.cols() == means_.cols();
}

double
CircularGaussianHMM::logLikelihood (const Ring& ring, bool normalized) const
{
  if (ring.cols() == 0)
    return kNegInf;
  return logLikelihoodDispatch (*this, &ring, &ring + 1, normalized);
}

double
CircularGaussianHMM::logLikelihood (const MultiSequence& rings, bool normalized) const
{
  if (rings.empty())
    return isValid() ? 0.0 : kNegInf;
  return logLikelihoodDispatch (
      *this, rings.data(), rings.data() + rings.size(), normalized);
}

double
CircularGaussianHMM::logTraceTransitionPower (int T) const
{
  if (!isValid() || T < 1)
    return kNegInf;
  const Eigen::Index n = transition_.rows();
  // R = accumulated power, P = A^(2^k); each carries a log scale so that nothing under-
  // or overflows.
  Eigen::MatrixXd R = Eigen::MatrixXd::Identity (n, n);
  Eigen::MatrixXd P = transition_;
  Eigen::MatrixXd tmp (n, n);
  double log_r = 0.0;
  double log_p = 0.0;
  unsigned e = static_cast<unsigned> (T);
  while (e > 0) {
    if (e & 1u) {
      tmp.noalias() = R.lazyProduct (P);
      const double s = tmp.maxCoeff();
      if (!(s > 0.0))
        return kNegInf;
      R = tmp / s;
      log_r += log_p + std::log (s);
    }
    e >>= 1u;
    if (e > 0) {
      tmp.noalias() = P.lazyProduct (P);
      const double s = tmp.maxCoeff();
      if (!(s > 0.0))
        return kNegInf;
      P = tmp / s;
      log_p = 2.0 * log_p + std::log (s);
    }
  }
  const double tr = R.trace();
  if (!(tr > 0.0))
    return kNegInf;
  return log_r + std::log (tr);
}

double
CircularGaussianHMM::viterbi (const Ring& ring, std::vector<int>& path) const
{
  path.clear();
  if (!isValid() || !ringUsable (ring, dimension()))
    return kNegInf;
  const int n = numStates();
  const int dim = dimension();
  const int T = static_cast<int> (ring.cols());
  // Unscaled log emissions ℓ_t(j) and log A (log 0 = -inf is fine: no inf - inf arises
  // below).
  Eigen::MatrixXd ell (n, T);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < n; ++j) {
      double s = 0.0;
      for (int d = 0; d < dim; ++d) {
        const double diff = ring (d, t) - means_ (j, d);
        s += detail::kLog2Pi + std::log (variances_ (j, d)) +
             diff * diff / variances_ (j, d);
      }
      ell (j, t) = -0.5 * s;
    }
  const Eigen::MatrixXd log_a = transition_.array().log().matrix();
  Eigen::MatrixXi psi (n, T);
  Eigen::VectorXd delta (n), next (n);
  std::vector<int> candidate (T);
  double best = kNegInf;
  for (int i = 0; i < n; ++i) { // condition on q_1 = i
    delta.setConstant (kNegInf);
    delta (i) = ell (i, 0);
    for (int t = 1; t < T; ++t) {
      for (int k = 0; k < n; ++k) {
        double m = kNegInf;
        int arg = 0;
        for (int j = 0; j < n; ++j) {
          const double v = delta (j) + log_a (j, k);
          if (v > m) {
            m = v;
            arg = j;
          }
        }
        next (k) = m + ell (k, t);
        psi (k, t) = arg;
      }
      delta.swap (next);
    }
    double score = kNegInf;
    int last = i;
    for (int j = 0; j < n; ++j) {
      const double v = delta (j) + log_a (j, i);
      if (v > score) {
        score = v;
        last = j;
      }
    }
    if (score > best) {
      best = score;
      candidate[T - 1] = last;
      for (int t = T - 1; t > 0; --t)
        candidate[t - 1] = psi (candidate[t], t);
      path = candidate;
    }
  }
  if (path.empty())
    return kNegInf;
  return best;
}

MultiSequence
CircularGaussianHMM::sample (int num_rings,
                             int length,
                             std::uint64_t seed,
                             std::vector<std::vector<int>>* states) const
{
  if (states)
    states->clear();
  if (!isValid() || num_rings < 1 || length < 1)
    return {};
  const int n = numStates();
  const int dim = dimension();
  const int T = length;
  // power[m] = A^m, m = 0..T. A is row-stochastic, so every power stays in [0, 1]: no
  // scaling needed.
  std::vector<Eigen::MatrixXd> power (T + 1);
  power[0] = Eigen::MatrixXd::Identity (n, n);
  for (int m = 1; m <= T; ++m)
    power[m] = power[m - 1].lazyProduct (transition_);
  const Eigen::VectorXd first_weights = power[T].diagonal();
  if (!(first_weights.sum() > 0.0))
    return {};
  const Eigen::MatrixXd stddev = variances_.array().sqrt().matrix();

  std::mt19937_64 rng (seed);
  Eigen::VectorXd weights (n);
  auto draw = [&rng] (const Eigen::VectorXd& w) {
    const double total = w.sum();
    const double u = uniform01 (rng) * total;
    double cum = 0.0;
    int last_positive = 0;
    for (Eigen::Index k = 0; k < w.size(); ++k) {
      if (w (k) > 0.0)
        last_positive = static_cast<int> (k);
      cum += w (k);
      if (u < cum)
        return static_cast<int> (k);
    }
    return last_positive; // round-off: u landed on the total
  };

  MultiSequence rings (num_rings, Ring (dim, T));
  if (states)
    states->assign (num_rings, std::vector<int> (T));
  std::vector<int> q (T);
  for (int r = 0; r < num_rings; ++r) {
    q[0] = draw (first_weights);
    const int i = q[0];
    for (int t = 1; t < T; ++t) {
      // P(q_t = k | q_{t-1} = j, q_1 = i) ∝ a_jk (A^{T-t})_{k i} (0-based t; the
      // closing a(q_T, q_1) is inside the power).
      const int j = q[t - 1];
      for (int k = 0; k < n; ++k)
        weights (k) = transition_ (j, k) * power[T - t](k, i);
      if (!(weights.sum() > 0.0))
        return {};
      q[t] = draw (weights);
    }
    for (int t = 0; t < T; ++t)
      for (int d = 0; d < dim; ++d)
        rings[r](d, t) = means_ (q[t], d) + stddev (q[t], d) * standardNormal (rng);
    if (states)
      (*states)[r] = q;
  }
  return rings;
}

bool
computePosteriors (const CircularGaussianHMM& model,
                   const Ring& ring,
                   RingPosteriors& out)
{
  if (!model.isValid() || !ringUsable (ring, model.dimension()))
    return false;
  switch (detail::fixedKernelDimension (model)) {
  case 4:
    return posteriorsImpl<6, 4> (model, ring, out);
  case 5:
    return posteriorsImpl<6, 5> (model, ring, out);
  }
  return posteriorsImpl<Eigen::Dynamic, Eigen::Dynamic> (model, ring, out);
}

bool
computeSufficientStatistics (const CircularGaussianHMM& model,
                             const MultiSequence& rings,
                             SufficientStatistics& stats)
{
  if (!model.isValid())
    return false;
  std::vector<const Ring*> usable;
  Eigen::Index total = 0;
  for (const Ring& ring : rings) {
    if (ring.cols() == 0)
      continue;
    if (!ringUsable (ring, model.dimension()))
      return false;
    usable.push_back (&ring);
    total += ring.cols();
  }
  if (usable.empty())
    return false;
  switch (detail::fixedKernelDimension (model)) {
  case 4:
    return statisticsImpl<6, 4> (model, usable, total, stats);
  case 5:
    return statisticsImpl<6, 5> (model, usable, total, stats);
  }
  return statisticsImpl<Eigen::Dynamic, Eigen::Dynamic> (model, usable, total, stats);
}

} // namespace hmm
} // namespace pcl_mchmm
