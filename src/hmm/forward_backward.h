#pragma once

// Private header of the hmm area: the scaled matrix forward-backward kernel (method.md
// §6.2 ii), templated on the number of states N and the dimension D so that the default
// N = 6, D = 4 runs on fixed-size Eigen types (unrolled, vectorised, no heap
// allocation), while other sizes use the Eigen::Dynamic instantiation. All work buffers
// live in the kernel object and are reused across rings and EM iterations; the inner
// loops never allocate (dynamic temporaries are preallocated and written with
// noalias()). Products are forced to Eigen's coefficient-based (lazy) kernel: for large
// dynamic N the blocked GEMM picks its blocking from the thread count, which would make
// the summation order, hence the bits, depend on OpenMP settings.

#include <pcl_mchmm/hmm/circular_hmm.h>

#include <Eigen/Core>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

namespace pcl_mchmm {
namespace hmm {
namespace detail {

constexpr double kLog2Pi = 1.8378770664093454835606594728112;

/** exp(x) for x <= 0 (including -inf), pure IEEE arithmetic, so the result does not
 * depend on the platform's libm: Cody-Waite reduction x = n ln2 + r, |r| <= ln2/2,
 * round-to-nearest by the 1.5·2^52 shift, Taylor polynomial of degree 13 (truncation <
 * 5e-18 relative), 2^n built in the exponent bits. Accuracy: a few ulp. Returns exactly
 * 0 for x < -708 (exp < 3.3e-308, at most a subnormal that cannot matter next to the
 * column maximum 1). expNonPositiveArray() runs the same operations in the same order
 *  two lanes at a time with SSE2 (the x86-64 baseline; Eigen's packet exp needs SSE4.1
 * for a fast floor and GCC does not vectorise the scalar version), so both paths give
 * bit-identical results. */
namespace exp_constants {
constexpr double kLog2e = 1.4426950408889634074;
constexpr double kLn2Hi =
    6.93147180369123816490e-01; // 32 significant bits: n·kLn2Hi is exact
constexpr double kLn2Lo = 1.90821492927058770002e-10;
constexpr double kShift = 6755399441055744.0; // 1.5·2^52
constexpr std::uint64_t kShiftBits = 0x4338000000000000ULL;
constexpr double kMin = -708.0;
constexpr double kCoefficients[14] = {1.0 / 6227020800.0,
                                      1.0 / 479001600.0,
                                      1.0 / 39916800.0,
                                      1.0 / 3628800.0,
                                      1.0 / 362880.0,
                                      1.0 / 40320.0,
                                      1.0 / 5040.0,
                                      1.0 / 720.0,
                                      1.0 / 120.0,
                                      1.0 / 24.0,
                                      1.0 / 6.0,
                                      0.5,
                                      1.0,
                                      1.0};
} // namespace exp_constants

inline double
expNonPositive (double x)
{
  using namespace exp_constants;
  const double xc = x < kMin ? kMin : x;
  const double kf =
      xc * kLog2e + kShift; // n = round(x·log2 e) sits in the low mantissa bits
  const double n = kf - kShift;
  const double r = (xc - n * kLn2Hi) - n * kLn2Lo;
  double p = kCoefficients[0];
  for (int i = 1; i < 14; ++i)
    p = p * r + kCoefficients[i];
  std::uint64_t kf_bits;
  std::memcpy (&kf_bits, &kf, sizeof (double));
  const std::uint64_t scale_bits = (kf_bits - kShiftBits + 1023u)
                                   << 52; // (n + 1023) << 52
  double scale;
  std::memcpy (&scale, &scale_bits, sizeof (double));
  const double result = p * scale;
  return x >= kMin ? result : 0.0;
}

/** In place b[i] = expNonPositive(b[i]), i < count. */
inline void
expNonPositiveArray (double* b, Eigen::Index count)
{
  Eigen::Index i = 0;
#if defined(__SSE2__)
  using namespace exp_constants;
  const __m128d min = _mm_set1_pd (kMin), log2e = _mm_set1_pd (kLog2e),
                shift = _mm_set1_pd (kShift);
  const __m128d ln2_hi = _mm_set1_pd (kLn2Hi), ln2_lo = _mm_set1_pd (kLn2Lo);
  const __m128i shift_bits = _mm_set1_epi64x (static_cast<long long> (kShiftBits));
  const __m128i bias = _mm_set1_epi64x (1023);
  for (; i + 2 <= count; i += 2) {
    const __m128d x = _mm_loadu_pd (b + i);
    const __m128d xc = _mm_max_pd (x, min); // x < kMin ? kMin : x (x is never NaN here)
    const __m128d kf = _mm_add_pd (_mm_mul_pd (xc, log2e), shift);
    const __m128d n = _mm_sub_pd (kf, shift);
    const __m128d r =
        _mm_sub_pd (_mm_sub_pd (xc, _mm_mul_pd (n, ln2_hi)), _mm_mul_pd (n, ln2_lo));
    __m128d p = _mm_set1_pd (kCoefficients[0]);
    for (int c = 1; c < 14; ++c)
      p = _mm_add_pd (_mm_mul_pd (p, r), _mm_set1_pd (kCoefficients[c]));
    const __m128i e = _mm_slli_epi64 (
        _mm_add_epi64 (_mm_sub_epi64 (_mm_castpd_si128 (kf), shift_bits), bias), 52);
    const __m128d result = _mm_mul_pd (p, _mm_castsi128_pd (e));
    _mm_storeu_pd (b + i, _mm_and_pd (result, _mm_cmpge_pd (x, min)));
  }
#endif
  for (; i < count; ++i)
    b[i] = expNonPositive (b[i]);
}

/** Accumulates Σ log c_t without one log per step: multiplies the factors into a
 * mantissa and flushes it into the log sum before it can underflow. c_t <= ~1 in the
 * forward pass, so the product only shrinks. */
class LogProductAccumulator {
public:
  void
  add (double c)
  {
    if (c < 1e-150) {
      log_sum_ += std::log (c);
      return;
    }
    product_ *= c;
    if (product_ < 1e-150) {
      log_sum_ += std::log (product_);
      product_ = 1.0;
    }
  }
  double
  value () const
  {
    return log_sum_ + std::log (product_);
  }

private:
  double product_ = 1.0;
  double log_sum_ = 0.0;
};

template <int N, int D>
class ForwardBackwardKernel {
public:
  using MatNN = Eigen::Matrix<double, N, N>;
  using MatND = Eigen::Matrix<double, N, D>;
  using VecN = Eigen::Matrix<double, N, 1>;
  using MatNX = Eigen::Matrix<double, N, Eigen::Dynamic>;

  /** Loads the model constants: A, μ, -½/σ² and the log-normalisers -½ Σ_d log(2π
   * σ²_jd). */
  void
  setModel (const CircularGaussianHMM& model)
  {
    if (model.numStates() != n_)
      capacity_ = 0; // the F storage is N x N*T: re-size it on the next ring
    n_ = model.numStates();
    d_ = model.dimension();
    A_ = model.transition();
    mu_ = model.means();
    half_inv_var_ = (-0.5 * model.variances().array().inverse()).matrix();
    log_norm_.resize (n_);
    for (int j = 0; j < n_; ++j) {
      double s = 0.0;
      for (int d = 0; d < d_; ++d)
        s += kLog2Pi + std::log (model.variances() (j, d));
      log_norm_ (j) = -0.5 * s;
    }
    // Preallocate every temporary (no-ops for fixed sizes).
    AB_.resize (n_, n_);
    F_cur_.resize (n_, n_);
    F_next_.resize (n_, n_);
    G_.resize (n_, n_);
    G_next_.resize (n_, n_);
    H_.resize (n_, n_);
    w_.resize (n_);
    gamma_t_.resize (n_);
    ell_t_.resize (n_);
  }

  int
  numStates () const
  {
    return n_;
  }

  /** Scaled emissions of one ring: b̃_t(j) = exp(ℓ_t(j) - m_t) in column t of b_, m_t in
   * m_. */
  void
  computeEmissions (const Ring& ring)
  {
    const int T = static_cast<int> (ring.cols());
    reserve (T);
    emissions_ok_ = true;
    for (int t = 0; t < T; ++t) {
      // ℓ_t(j) = log_norm_j - ½ Σ_d (o_td - μ_jd)² / σ²_jd, d outermost so each step is
      // a column op.
      ell_t_ = log_norm_;
      for (int d = 0; d < d_; ++d) {
        const double o = ring (d, t);
        ell_t_.array() +=
            (mu_.col (d).array() - o).square() * half_inv_var_.col (d).array();
      }
      double m = ell_t_.maxCoeff();
      if (!std::isfinite (m)) { // every density underflowed to 0 (overflowing (o -
                                // μ)²): impossible ring
        emissions_ok_ = false;
        m = 0.0;
      }
      m_ (t) = m;
      b_.col (t) = (ell_t_.array() - m).matrix();
    }
    // One vectorisable exp loop over the whole N x T block (contiguous).
    expNonPositiveArray (b_.data(), static_cast<Eigen::Index> (n_) * T);
  }

  /** Forward pass on the emissions of the last computeEmissions call (length T). When
   * store is true the unnormalised F̃_t (sum c_t) are kept for backward(). Returns log
   * P_circ, or -inf if P underflows to 0 (impossible ring). Scaling: F̃_1 = diag(b̃_1),
   * F̃_t = F̃_{t-1} A diag(b̃_t / c_{t-1}), which is the spec's F̂_{t-1} A diag(b̃_t) with
   * the 1/c_{t-1} normalisation folded into the N-vector. */
  double
  forward (int T, bool store)
  {
    if (!emissions_ok_)
      return -std::numeric_limits<double>::infinity();
    LogProductAccumulator log_c;
    double sum_m = 0.0;
    F_cur_.setZero();
    F_cur_.diagonal() = b_.col (0);
    double c = F_cur_.sum();
    if (!(c > 0.0))
      return -std::numeric_limits<double>::infinity();
    log_c.add (c);
    sum_m += m_ (0);
    if (store)
      storedF (0) = F_cur_;
    for (int t = 1; t < T; ++t) {
      w_ = b_.col (t) * (1.0 / c);
      AB_ = A_ * w_.asDiagonal();
      F_next_.noalias() = F_cur_.lazyProduct (AB_);
      c = F_next_.sum();
      if (!(c > 0.0) || !std::isfinite (c))
        return -std::numeric_limits<double>::infinity();
      log_c.add (c);
      sum_m += m_ (t);
      F_cur_.swap (F_next_);
      if (store)
        storedF (t) = F_cur_;
    }
    // z = tr(F̂_T A) = Σ_{i,j} F̃_T[i,j] a_ji / c_T
    const double z = (F_cur_.array() * A_.transpose().array()).sum() / c;
    if (!(z > 0.0))
      return -std::numeric_limits<double>::infinity();
    return sum_m + log_c.value() + std::log (z);
  }

  /** Backward pass after forward(T, true). Writes the normalised γ_t into gamma (N x T
   * block), adds Σ_t ξ_t(j,k) into xi_accum[k,j] (transposed: Ξ_jk = a_jk X[k,j] is
   * applied by the caller, see finishTransitions), and when xi_out != nullptr stores
   * every ξ_t explicitly (normalised over (j,k)).
   *
   *  With G̃_T = A and G̃_t = A diag(b̃_{t+1}/g_{t+1}) G̃_{t+1} (g = sum of G̃), H_t =
   * G̃_{t+1} F̃_t: γ_t(j) ∝ (G̃_t F̃_t)[j,j],     s_t = tr(G̃_t F̃_t) = Σ_jk a_jk w_k
   * H_t[k,j] ξ_t(j,k) = a_jk w_k H_t[k,j] / s_t,   ξ_T(j,k) = a_jk F̃_T[k,j] / s_T
   * (wrap-around). */
  template <typename GammaBlock>
  void
  backward (int T,
            GammaBlock&& gamma,
            MatNN& xi_accum,
            std::vector<Eigen::MatrixXd>* xi_out)
  {
    if (xi_out)
      xi_out->assign (T, Eigen::MatrixXd());
    // t = T (index T-1): G̃_T = A, the wrap-around term.
    {
      const auto F = storedF (T - 1);
      gamma_t_ = (A_.array() * F.transpose().array()).rowwise().sum();
      const double s = gamma_t_.sum();
      gamma.col (T - 1) = gamma_t_ * (1.0 / s);
      xi_accum += F * (1.0 / s);
      if (xi_out) {
        Eigen::MatrixXd xi = (A_.array() * F.transpose().array()).matrix();
        (*xi_out)[T - 1] = xi / xi.sum();
      }
    }
    G_ = A_;
    double g = G_.sum();
    for (int t = T - 2; t >= 0; --t) {
      const auto F = storedF (t);
      w_ = b_.col (t + 1) * (1.0 / g);
      H_.noalias() = G_.lazyProduct (F);
      AB_ = A_ * w_.asDiagonal();
      G_next_.noalias() = AB_.lazyProduct (G_);
      gamma_t_ = (G_next_.array() * F.transpose().array()).rowwise().sum();
      const double s = gamma_t_.sum();
      const double inv_s = 1.0 / s;
      gamma.col (t) = gamma_t_ * inv_s;
      xi_accum.noalias() += (w_ * inv_s).asDiagonal() * H_;
      if (xi_out) {
        Eigen::MatrixXd xi = (AB_.array() * H_.transpose().array()).matrix();
        (*xi_out)[t] = xi / xi.sum();
      }
      G_.swap (G_next_);
      g = G_.sum();
    }
  }

  /** Ξ_jk = a_jk X[k,j]. */
  void
  finishTransitions (const MatNN& xi_accum, Eigen::MatrixXd& transitions) const
  {
    transitions = (A_.array() * xi_accum.transpose().array()).matrix();
  }

  const MatNN&
  transition () const
  {
    return A_;
  }

private:
  void
  reserve (int T)
  {
    if (T > capacity_) {
      capacity_ = T;
      b_.resize (n_, T);
      m_.resize (T);
      F_store_.resize (n_, static_cast<Eigen::Index> (n_) * T);
    }
  }

  Eigen::Block<MatNX, N, N>
  storedF (int t)
  {
    return F_store_.template block<N, N> (
        0, static_cast<Eigen::Index> (t) * n_, n_, n_);
  }

  int n_ = 0;
  int d_ = 0;
  int capacity_ = 0;
  bool emissions_ok_ = true;
  MatNN A_;
  MatND mu_;
  MatND half_inv_var_;
  VecN log_norm_;
  MatNX b_;
  Eigen::VectorXd m_;
  MatNX F_store_;
  MatNN AB_, F_cur_, F_next_, G_, G_next_, H_;
  VecN w_, gamma_t_, ell_t_;
};

/** One E-step over validated, non-empty rings (all of the model's dimension, finite):
 * forward-backward per ring, γ into stats.gamma (rings concatenated), Γ, Ξ (wrap
 * included) and Σ γ o. Fixed summation order: rings in order, t descending inside the
 * backward pass. Returns false if a ring has probability 0. */
template <int N, int D>
bool
runEStep (ForwardBackwardKernel<N, D>& kernel,
          const std::vector<const Ring*>& rings,
          Eigen::Index total_length,
          SufficientStatistics& stats)
{
  using MatNN = typename ForwardBackwardKernel<N, D>::MatNN;
  using MatND = Eigen::Matrix<double, N, D>;
  const int n = kernel.numStates();
  const int dim = rings.empty() ? 0 : static_cast<int> (rings.front()->rows());
  stats.gamma.resize (n, total_length);
  MatNN xi_accum (n, n);
  xi_accum.setZero();
  MatND weighted_sum (n, dim);
  weighted_sum.setZero();
  double ll = 0.0;
  Eigen::Index offset = 0;
  for (const Ring* ring : rings) {
    const int T = static_cast<int> (ring->cols());
    kernel.computeEmissions (*ring);
    const double l = kernel.forward (T, true);
    if (!std::isfinite (l))
      return false;
    ll += l;
    auto gamma = stats.gamma.middleCols (offset, T);
    kernel.backward (T, gamma, xi_accum, nullptr);
    for (int t = 0; t < T; ++t)
      for (int d = 0; d < dim; ++d)
        weighted_sum.col (d) += gamma.col (t) * (*ring) (d, t);
    offset += T;
  }
  stats.occupancy.resize (n);
  stats.occupancy.setZero();
  for (Eigen::Index t = 0; t < total_length; ++t)
    stats.occupancy += stats.gamma.col (t);
  kernel.finishTransitions (xi_accum, stats.transitions);
  stats.weighted_sum = weighted_sum;
  stats.log_likelihood = ll;
  return true;
}

/** True when the model has the default size served by the fixed-size kernel. */
inline bool
useFixedKernel (const CircularGaussianHMM& model)
{
  return model.numStates() == 6 && model.dimension() == 4;
}

} // namespace detail
} // namespace hmm
} // namespace pcl_mchmm
