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
#if defined(__x86_64__) && defined(__GNUC__)
// The AVX2 (+ FMA) kernels are compiled for that target function by function (GCC's
// target attribute) and chosen at run time, so the library still runs on any x86-64.
#define PCL_MCHMM_AVX2_DISPATCH 1
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstddef>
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

inline bool
cpuHasAvx2Fma ();
inline bool
cpuHasAvx512 ();

#ifdef PCL_MCHMM_AVX2_DISPATCH
/** expNonPositiveArray four lanes at a time (AVX2, no FMA: the same multiplies and adds
 * in the same order as the SSE2 and scalar paths, hence bit-identical results). Returns
 * the number of entries done (a multiple of 4). */
__attribute__ ((target ("avx2"))) inline Eigen::Index
expNonPositiveArrayAvx2 (double* b, Eigen::Index count)
{
  using namespace exp_constants;
  const __m256d min = _mm256_set1_pd (kMin), log2e = _mm256_set1_pd (kLog2e),
                shift = _mm256_set1_pd (kShift);
  const __m256d ln2_hi = _mm256_set1_pd (kLn2Hi), ln2_lo = _mm256_set1_pd (kLn2Lo);
  const __m256i shift_bits = _mm256_set1_epi64x (static_cast<long long> (kShiftBits));
  const __m256i bias = _mm256_set1_epi64x (1023);
  Eigen::Index i = 0;
  for (; i + 4 <= count; i += 4) {
    const __m256d x = _mm256_loadu_pd (b + i);
    const __m256d xc = _mm256_max_pd (x, min);
    const __m256d kf = _mm256_add_pd (_mm256_mul_pd (xc, log2e), shift);
    const __m256d n = _mm256_sub_pd (kf, shift);
    const __m256d r = _mm256_sub_pd (_mm256_sub_pd (xc, _mm256_mul_pd (n, ln2_hi)),
                                     _mm256_mul_pd (n, ln2_lo));
    __m256d p = _mm256_set1_pd (kCoefficients[0]);
    for (int c = 1; c < 14; ++c)
      p = _mm256_add_pd (_mm256_mul_pd (p, r), _mm256_set1_pd (kCoefficients[c]));
    const __m256i e = _mm256_slli_epi64 (
        _mm256_add_epi64 (_mm256_sub_epi64 (_mm256_castpd_si256 (kf), shift_bits),
                          bias),
        52);
    const __m256d result = _mm256_mul_pd (p, _mm256_castsi256_pd (e));
    _mm256_storeu_pd (b + i,
                      _mm256_and_pd (result, _mm256_cmp_pd (x, min, _CMP_GE_OQ)));
  }
  return i;
}
#endif

// GCC 12.0-12.2 warns inside its own AVX-512 intrinsics wherever they are inlined
// (_mm512_undefined_pd() initialises a register from itself: `__m512d __Y = __Y;`),
// ~60 warnings per build; the kernels below never read an undefined lane.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#ifdef PCL_MCHMM_AVX2_DISPATCH
/** expNonPositiveArrayAvx2 eight lanes at a time (AVX-512F). The target enables FMA,
 * and GCC would fuse a plain multiply and add into one (a different rounding), so the
 * arithmetic uses the explicitly rounded intrinsics, which it never fuses: the same
 * operations as the scalar path, hence bit-identical results. Returns the number of
 * entries done (a multiple of 8). */
__attribute__ ((target ("avx512f"))) inline Eigen::Index
expNonPositiveArrayAvx512 (double* b, Eigen::Index count)
{
  using namespace exp_constants;
  constexpr int kRound = _MM_FROUND_CUR_DIRECTION;
  const __m512d min = _mm512_set1_pd (kMin), log2e = _mm512_set1_pd (kLog2e),
                shift = _mm512_set1_pd (kShift);
  const __m512d ln2_hi = _mm512_set1_pd (kLn2Hi), ln2_lo = _mm512_set1_pd (kLn2Lo);
  const __m512i shift_bits = _mm512_set1_epi64 (static_cast<long long> (kShiftBits));
  const __m512i bias = _mm512_set1_epi64 (1023);
  Eigen::Index i = 0;
  for (; i + 8 <= count; i += 8) {
    const __m512d x = _mm512_loadu_pd (b + i);
    const __m512d xc = _mm512_max_pd (x, min);
    const __m512d kf =
        _mm512_add_round_pd (_mm512_mul_round_pd (xc, log2e, kRound), shift, kRound);
    const __m512d n = _mm512_sub_round_pd (kf, shift, kRound);
    const __m512d r = _mm512_sub_round_pd (
        _mm512_sub_round_pd (xc, _mm512_mul_round_pd (n, ln2_hi, kRound), kRound),
        _mm512_mul_round_pd (n, ln2_lo, kRound),
        kRound);
    __m512d p = _mm512_set1_pd (kCoefficients[0]);
    for (int c = 1; c < 14; ++c)
      p = _mm512_add_round_pd (_mm512_mul_round_pd (p, r, kRound),
                               _mm512_set1_pd (kCoefficients[c]),
                               kRound);
    const __m512i e = _mm512_slli_epi64 (
        _mm512_add_epi64 (_mm512_sub_epi64 (_mm512_castpd_si512 (kf), shift_bits),
                          bias),
        52);
    const __m512d result = _mm512_mul_round_pd (p, _mm512_castsi512_pd (e), kRound);
    _mm512_storeu_pd (
        b + i, _mm512_maskz_mov_pd (_mm512_cmp_pd_mask (x, min, _CMP_GE_OQ), result));
  }
  return i;
}
#endif
#pragma GCC diagnostic pop

/** In place b[i] = expNonPositive(b[i]), i < count. */
inline void
expNonPositiveArray (double* b, Eigen::Index count)
{
  Eigen::Index i = 0;
#ifdef PCL_MCHMM_AVX2_DISPATCH
  if (cpuHasAvx512())
    i = expNonPositiveArrayAvx512 (b, count);
  if (cpuHasAvx2Fma())
    i += expNonPositiveArrayAvx2 (b + i, count - i);
#endif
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

/** True when the CPU (and OS) execute AVX-512F besides AVX2 + FMA (checked once). */
inline bool
cpuHasAvx512 ()
{
#ifdef PCL_MCHMM_AVX2_DISPATCH
  static const bool has = cpuHasAvx2Fma() && __builtin_cpu_supports ("avx512f");
  return has;
#else
  return false;
#endif
}

/** True when the CPU executes AVX2 and FMA (checked once). */
inline bool
cpuHasAvx2Fma ()
{
#ifdef PCL_MCHMM_AVX2_DISPATCH
  static const bool has =
      __builtin_cpu_supports ("avx2") && __builtin_cpu_supports ("fma");
  return has;
#else
  return false;
#endif
}

#ifdef PCL_MCHMM_AVX2_DISPATCH
/** Sum of the four lanes. */
__attribute__ ((target ("avx2,fma"))) inline double
horizontalSumAvx2 (__m256d v)
{
  const __m128d s2 =
      _mm_add_pd (_mm256_castpd256_pd128 (v), _mm256_extractf128_pd (v, 1));
  return _mm_cvtsd_f64 (_mm_add_sd (s2, _mm_unpackhi_pd (s2, s2)));
}
#endif

#ifdef PCL_MCHMM_AVX2_DISPATCH
/** Σ of the lanes of p[0..5], as a tree over p, then the four lanes (one order for
 * the single- and the two-ring forward pass, which keeps them bit-identical). */
__attribute__ ((target ("avx2,fma"))) inline double
sumOfSixAvx2 (const __m256d* p)
{
  return horizontalSumAvx2 (_mm256_add_pd (
      _mm256_add_pd (_mm256_add_pd (p[0], p[1]), _mm256_add_pd (p[2], p[3])),
      _mm256_add_pd (p[4], p[5])));
}
#endif

/** F̃_1 = diag(b̃_1) as a 6 x 6 column-major block with columns padded to 8 rows (48
 * doubles, the layout of the SIMD forward passes); returns its sum c_1. */
inline double
startPaddedForward (const double* b, double* F)
{
  std::fill (F, F + 48, 0.0);
  double c = 0.0;
  for (int j = 0; j < 6; ++j) {
    F[8 * j + j] = b[j];
    c += b[j];
  }
  return c;
}

/** The 6 x 6 block (36 doubles) of a block padded to 8 rows. */
inline void
unpadColumns (const double* padded, double* out)
{
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 6; ++i)
      out[6 * j + i] = padded[8 * j + i];
}

#ifdef PCL_MCHMM_AVX2_DISPATCH
/** The scaled forward recursion of ForwardBackwardKernel::forward for N = 6 states with
 * AVX2 + FMA: each 6-state column of F̃ is held padded to 8 rows (two 4-lane registers,
 * rows 6-7 stay 0), and F̃_t = F̃_{t-1} A diag(b̃_t / c_{t-1}) is 36 broadcasts and 72
 * fused multiply-adds per step instead of ~220 SSE2 operations. Same recursion and
 * scaling as the portable path; the sums are fused and ordered differently, so the two
 * agree to round-off (tested to 1e-12 relative), not bit for bit. Either way a run
 * does not depend on the thread count.
 *
 * A: 6 x 6 column-major; b: 6 x T column-major scaled emissions. F_store (36 T
 * doubles, column-major 6 x 6 blocks) receives every F̃_t when not null. On success
 * F_last (36 doubles) holds F̃_T and c_last its sum; false on an impossible ring. */
__attribute__ ((target ("avx2,fma"))) inline bool
forwardSixStatesAvx2 (const double* A,
                      const double* b,
                      int T,
                      double* F_store,
                      LogProductAccumulator& log_c,
                      double* F_last,
                      double& c_last)
{
  alignas (32) double F[2][48];
  double c = startPaddedForward (b, F[0]);
  if (!(c > 0.0))
    return false;
  log_c.add (c);
  if (F_store)
    unpadColumns (F[0], F_store);
  int cur = 0;
  for (int t = 1; t < T; ++t) {
    const double* Fc = F[cur];
    __m256d lo[6], hi[6];
#pragma GCC unroll 6
    for (int j = 0; j < 6; ++j)
      lo[j] = hi[j] = _mm256_setzero_pd();
#pragma GCC unroll 6
    for (int k = 0; k < 6; ++k) {
      const __m256d f_lo = _mm256_load_pd (Fc + 8 * k);
      const __m256d f_hi = _mm256_load_pd (Fc + 8 * k + 4);
#pragma GCC unroll 6
      for (int j = 0; j < 6; ++j) {
        const __m256d a = _mm256_broadcast_sd (A + 6 * j + k);
        lo[j] = _mm256_fmadd_pd (f_lo, a, lo[j]);
        hi[j] = _mm256_fmadd_pd (f_hi, a, hi[j]);
      }
    }
    // Latency, not throughput, bounds this loop (each step needs the last one's F̃
    // and c): the emissions multiply first and 1/c_{t-1} last, so the division runs
    // beside the multiply-adds, and c_t is summed as a tree.
    const __m256d inv_c = _mm256_set1_pd (1.0 / c);
    const double* bt = b + 6 * t;
    double* Fn = F[1 - cur];
    __m256d pair[6];
#pragma GCC unroll 6
    for (int j = 0; j < 6; ++j) {
      const __m256d bj = _mm256_set1_pd (bt[j]);
      const __m256d l = _mm256_mul_pd (_mm256_mul_pd (lo[j], bj), inv_c);
      const __m256d h = _mm256_mul_pd (_mm256_mul_pd (hi[j], bj), inv_c);
      _mm256_store_pd (Fn + 8 * j, l);
      _mm256_store_pd (Fn + 8 * j + 4, h);
      pair[j] = _mm256_add_pd (l, h);
    }
    c = sumOfSixAvx2 (pair);
    if (!(c > 0.0) || !std::isfinite (c))
      return false;
    log_c.add (c);
    cur = 1 - cur;
    if (F_store)
      unpadColumns (F[cur], F_store + 36 * static_cast<std::ptrdiff_t> (t));
  }
  unpadColumns (F[cur], F_last);
  c_last = c;
  return true;
}
#endif

#ifdef PCL_MCHMM_AVX2_DISPATCH
/** forwardSixStatesAvx2 (without storage) on two rings of the same model and length at
 * once. A 6-row column padded to 8 rows leaves a quarter of each multiply-add idle; two
 * rings fill three registers per column exactly (ring 1 rows 0-3 | ring 1 rows 4-5,
 * ring 2 rows 0-1 | ring 2 rows 2-5) and share the broadcasts of A, so a step of both
 * rings costs 108 instead of 144 multiply-adds. Every F̃ entry and every sum c_t is
 * computed with the same operations in the same order as forwardSixStatesAvx2 (the sums
 * are regrouped into its lo + hi lanes first), so both rings give bit-identical results
 * to two single calls. False when either ring is impossible. */
__attribute__ ((target ("avx2,fma"))) inline bool
forwardSixStatesPairAvx2 (const double* A,
                          const double* b1,
                          const double* b2,
                          int T,
                          LogProductAccumulator& log_c1,
                          LogProductAccumulator& log_c2,
                          double* F1_last,
                          double* F2_last,
                          double& c1_last,
                          double& c2_last)
{
  // Column k of both F̃ at F[.][12 k]: rows 0-5 ring 1, rows 6-11 ring 2.
  alignas (32) double F[2][72];
  std::fill (F[0], F[0] + 72, 0.0);
  double c1 = 0.0, c2 = 0.0;
  for (int j = 0; j < 6; ++j) {
    F[0][12 * j + j] = b1[j];
    F[0][12 * j + 6 + j] = b2[j];
    c1 += b1[j];
    c2 += b2[j];
  }
  if (!(c1 > 0.0) || !(c2 > 0.0))
    return false;
  log_c1.add (c1);
  log_c2.add (c2);
  const __m256d zero = _mm256_setzero_pd();
  int cur = 0;
  for (int t = 1; t < T; ++t) {
    const double* Fc = F[cur];
    double* Fn = F[1 - cur];
    const __m256d ic1 = _mm256_set1_pd (1.0 / c1), ic2 = _mm256_set1_pd (1.0 / c2);
    const __m256d ic_mixed = _mm256_blend_pd (ic1, ic2, 0xc);
    const double* bt1 = b1 + 6 * t;
    const double* bt2 = b2 + 6 * t;
    __m256d pair1[6], pair2[6];
    // Three output columns at a time: 9 accumulators + 3 loads + 1 broadcast in
    // registers.
    for (int g = 0; g < 6; g += 3) {
      __m256d acc[3][3];
#pragma GCC unroll 3
      for (int jj = 0; jj < 3; ++jj)
        acc[jj][0] = acc[jj][1] = acc[jj][2] = _mm256_setzero_pd();
#pragma GCC unroll 6
      for (int k = 0; k < 6; ++k) {
        const __m256d f0 = _mm256_load_pd (Fc + 12 * k);
        const __m256d f1 = _mm256_load_pd (Fc + 12 * k + 4);
        const __m256d f2 = _mm256_load_pd (Fc + 12 * k + 8);
#pragma GCC unroll 3
        for (int jj = 0; jj < 3; ++jj) {
          const __m256d a = _mm256_broadcast_sd (A + 6 * (g + jj) + k);
          acc[jj][0] = _mm256_fmadd_pd (f0, a, acc[jj][0]);
          acc[jj][1] = _mm256_fmadd_pd (f1, a, acc[jj][1]);
          acc[jj][2] = _mm256_fmadd_pd (f2, a, acc[jj][2]);
        }
      }
#pragma GCC unroll 3
      for (int jj = 0; jj < 3; ++jj) {
        const int j = g + jj;
        const __m256d w1 = _mm256_set1_pd (bt1[j]), w2 = _mm256_set1_pd (bt2[j]);
        const __m256d w_mixed = _mm256_blend_pd (w1, w2, 0xc);
        const __m256d r0 = _mm256_mul_pd (_mm256_mul_pd (acc[jj][0], w1), ic1);
        const __m256d r1 =
            _mm256_mul_pd (_mm256_mul_pd (acc[jj][1], w_mixed), ic_mixed);
        const __m256d r2 = _mm256_mul_pd (_mm256_mul_pd (acc[jj][2], w2), ic2);
        _mm256_store_pd (Fn + 12 * j, r0);
        _mm256_store_pd (Fn + 12 * j + 4, r1);
        _mm256_store_pd (Fn + 12 * j + 8, r2);
        // The single-ring kernel's lo + hi lane sums: ring 1 (rows 0-3) + (4, 5, 0, 0),
        // ring 2 (rows 0-3) + (4, 5, 0, 0).
        pair1[j] = _mm256_add_pd (r0, _mm256_blend_pd (r1, zero, 0xc));
        pair2[j] = _mm256_add_pd (_mm256_permute2f128_pd (r1, r2, 0x21),
                                  _mm256_permute2f128_pd (r2, r2, 0x81));
      }
    }
    c1 = sumOfSixAvx2 (pair1);
    c2 = sumOfSixAvx2 (pair2);
    if (!(c1 > 0.0) || !std::isfinite (c1) || !(c2 > 0.0) || !std::isfinite (c2))
      return false;
    log_c1.add (c1);
    log_c2.add (c2);
    cur = 1 - cur;
  }
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 6; ++i) {
      F1_last[6 * j + i] = F[cur][12 * j + i];
      F2_last[6 * j + i] = F[cur][12 * j + 6 + i];
    }
  c1_last = c1;
  c2_last = c2;
  return true;
}
#endif

#pragma GCC diagnostic push // GCC 12's intrinsics, see expNonPositiveArrayAvx512
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#ifdef PCL_MCHMM_AVX2_DISPATCH
/** forwardSixStatesPairAvx2 with AVX-512: each ring's padded 8-row column is one 8-lane
 * register, so a step of both rings is 72 multiply-adds instead of 108, and the two
 * independent chains hide each other's latency. Lanes 0-3 and 4-7 run exactly the
 * single-ring AVX2 kernel's lo and hi operations (same multiply-adds in the same
 * order, then the same lo + hi sums), so the results are bit-identical to the AVX2
 * kernels (tested). False when either ring is impossible. (A single-ring AVX-512 pass,
 * the E-step's, measured no faster than the AVX2 one: one latency-bound chain.) */
__attribute__ ((target ("avx512f,avx2,fma"))) inline bool
forwardSixStatesPairAvx512 (const double* A,
                            const double* b1,
                            const double* b2,
                            int T,
                            LogProductAccumulator& log_c1,
                            LogProductAccumulator& log_c2,
                            double* F1_last,
                            double* F2_last,
                            double& c1_last,
                            double& c2_last)
{
  // Ring 1's padded columns at F[.][8 k], ring 2's at F[.][48 + 8 k].
  alignas (64) double F[2][96];
  double c1 = startPaddedForward (b1, F[0]);
  double c2 = startPaddedForward (b2, F[0] + 48);
  if (!(c1 > 0.0) || !(c2 > 0.0))
    return false;
  log_c1.add (c1);
  log_c2.add (c2);
  int cur = 0;
  for (int t = 1; t < T; ++t) {
    const double* Fc = F[cur];
    double* Fn = F[1 - cur];
    __m512d acc1[6], acc2[6];
#pragma GCC unroll 6
    for (int j = 0; j < 6; ++j)
      acc1[j] = acc2[j] = _mm512_setzero_pd();
#pragma GCC unroll 6
    for (int k = 0; k < 6; ++k) {
      const __m512d f1 = _mm512_load_pd (Fc + 8 * k);
      const __m512d f2 = _mm512_load_pd (Fc + 48 + 8 * k);
#pragma GCC unroll 6
      for (int j = 0; j < 6; ++j) {
        const __m512d a = _mm512_set1_pd (A[6 * j + k]);
        acc1[j] = _mm512_fmadd_pd (f1, a, acc1[j]);
        acc2[j] = _mm512_fmadd_pd (f2, a, acc2[j]);
      }
    }
    const __m512d ic1 = _mm512_set1_pd (1.0 / c1), ic2 = _mm512_set1_pd (1.0 / c2);
    const double* bt1 = b1 + 6 * t;
    const double* bt2 = b2 + 6 * t;
    __m256d pair1[6], pair2[6];
#pragma GCC unroll 6
    for (int j = 0; j < 6; ++j) {
      const __m512d r1 =
          _mm512_mul_pd (_mm512_mul_pd (acc1[j], _mm512_set1_pd (bt1[j])), ic1);
      const __m512d r2 =
          _mm512_mul_pd (_mm512_mul_pd (acc2[j], _mm512_set1_pd (bt2[j])), ic2);
      _mm512_store_pd (Fn + 8 * j, r1);
      _mm512_store_pd (Fn + 48 + 8 * j, r2);
      pair1[j] =
          _mm256_add_pd (_mm512_castpd512_pd256 (r1), _mm512_extractf64x4_pd (r1, 1));
      pair2[j] =
          _mm256_add_pd (_mm512_castpd512_pd256 (r2), _mm512_extractf64x4_pd (r2, 1));
    }
    c1 = sumOfSixAvx2 (pair1);
    c2 = sumOfSixAvx2 (pair2);
    if (!(c1 > 0.0) || !std::isfinite (c1) || !(c2 > 0.0) || !std::isfinite (c2))
      return false;
    log_c1.add (c1);
    log_c2.add (c2);
    cur = 1 - cur;
  }
  unpadColumns (F[cur], F1_last);
  unpadColumns (F[cur] + 48, F2_last);
  c1_last = c1;
  c2_last = c2;
  return true;
}
#endif
#pragma GCC diagnostic pop

#ifdef PCL_MCHMM_AVX2_DISPATCH
/** The backward pass of ForwardBackwardKernel::backward for N = 6 with AVX2 + FMA, on
 * the F̃_t stored by the forward pass (F_store: 36 T doubles, column-major 6 x 6
 * blocks), the scaled emissions b (6 x T) and A (6 x 6 column-major). Same recursion
 * as the portable code (see there); columns are padded to 8 rows as in the forward
 * pass. Writes the normalised γ_t into gamma (6 x T column-major) and adds Σ_t ξ-terms
 * into xi_accum (6 x 6 column-major, the portable code's transposed convention). */
__attribute__ ((target ("avx2,fma"))) inline void
backwardSixStatesAvx2 (const double* A,
                       const double* b,
                       const double* F_store,
                       int T,
                       double* gamma,
                       double* xi_accum)
{
  alignas (32) double Ap[48], G[2][48], FT[48], X[48];
  std::fill (Ap, Ap + 48, 0.0);
  std::fill (FT, FT + 48, 0.0);
  std::fill (X, X + 48, 0.0);
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 6; ++i)
      Ap[8 * j + i] = A[6 * j + i];
  // t = T-1: γ(j) ∝ Σ_k a_jk F(k, j); xi += F / s.
  {
    const double* F = F_store + 36 * static_cast<std::ptrdiff_t> (T - 1);
    double g6[6], s = 0.0;
    for (int j = 0; j < 6; ++j) {
      double v = 0.0;
      for (int k = 0; k < 6; ++k)
        v += A[6 * k + j] * F[6 * j + k];
      g6[j] = v;
      s += v;
    }
    for (int j = 0; j < 6; ++j)
      gamma[6 * (T - 1) + j] = g6[j] / s;
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 6; ++i)
        X[8 * j + i] += F[6 * j + i] / s;
  }
  std::copy (Ap, Ap + 48, G[0]);
  int cur = 0;
  double g = 0.0;
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 6; ++i)
      g += A[6 * j + i];
  for (int t = T - 2; t >= 0; --t) {
    const double* F = F_store + 36 * static_cast<std::ptrdiff_t> (t);
    const double* Gc = G[cur];
    double* Gn = G[1 - cur];
    // w = b̃_{t+1} / g, padded.
    alignas (32) double w[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    const double inv_g = 1.0 / g;
    for (int k = 0; k < 6; ++k)
      w[k] = b[6 * (t + 1) + k] * inv_g;
    // H = G F (column j: Σ_k G(:,k) F(k,j)), G_next = A diag(w) G.
    __m256d h_lo[6], h_hi[6], n_lo[6], n_hi[6];
#pragma GCC unroll 6
    for (int j = 0; j < 6; ++j)
      h_lo[j] = h_hi[j] = n_lo[j] = n_hi[j] = _mm256_setzero_pd();
#pragma GCC unroll 6
    for (int k = 0; k < 6; ++k) {
      const __m256d g_lo = _mm256_load_pd (Gc + 8 * k),
                    g_hi = _mm256_load_pd (Gc + 8 * k + 4);
      const __m256d wk = _mm256_set1_pd (w[k]);
      const __m256d ab_lo = _mm256_mul_pd (_mm256_load_pd (Ap + 8 * k), wk);
      const __m256d ab_hi = _mm256_mul_pd (_mm256_load_pd (Ap + 8 * k + 4), wk);
#pragma GCC unroll 6
      for (int j = 0; j < 6; ++j) {
        const __m256d f = _mm256_broadcast_sd (F + 6 * j + k);
        h_lo[j] = _mm256_fmadd_pd (g_lo, f, h_lo[j]);
        h_hi[j] = _mm256_fmadd_pd (g_hi, f, h_hi[j]);
        const __m256d gkj = _mm256_broadcast_sd (Gc + 8 * j + k);
        n_lo[j] = _mm256_fmadd_pd (ab_lo, gkj, n_lo[j]);
        n_hi[j] = _mm256_fmadd_pd (ab_hi, gkj, n_hi[j]);
      }
    }
    // γ(j) ∝ Σ_k G_next(j, k) F(k, j): F's rows as padded columns.
    for (int k = 0; k < 6; ++k)
      for (int j = 0; j < 6; ++j)
        FT[8 * k + j] = F[6 * j + k];
    __m256d gam_lo = _mm256_setzero_pd(), gam_hi = _mm256_setzero_pd();
    __m256d gsum_lo = _mm256_setzero_pd(), gsum_hi = _mm256_setzero_pd();
#pragma GCC unroll 6
    for (int k = 0; k < 6; ++k) {
      gam_lo = _mm256_fmadd_pd (n_lo[k], _mm256_load_pd (FT + 8 * k), gam_lo);
      gam_hi = _mm256_fmadd_pd (n_hi[k], _mm256_load_pd (FT + 8 * k + 4), gam_hi);
      _mm256_store_pd (Gn + 8 * k, n_lo[k]);
      _mm256_store_pd (Gn + 8 * k + 4, n_hi[k]);
      gsum_lo = _mm256_add_pd (gsum_lo, n_lo[k]);
      gsum_hi = _mm256_add_pd (gsum_hi, n_hi[k]);
    }
    const double s = horizontalSumAvx2 (_mm256_add_pd (gam_lo, gam_hi));
    const double inv_s = 1.0 / s;
    alignas (32) double gam[8];
    _mm256_store_pd (gam, gam_lo);
    _mm256_store_pd (gam + 4, gam_hi);
    for (int j = 0; j < 6; ++j)
      gamma[6 * t + j] = gam[j] * inv_s;
    // xi(:, j) += (w / s) ∘ H(:, j).
    const __m256d ws_lo = _mm256_mul_pd (_mm256_load_pd (w), _mm256_set1_pd (inv_s));
    const __m256d ws_hi =
        _mm256_mul_pd (_mm256_load_pd (w + 4), _mm256_set1_pd (inv_s));
#pragma GCC unroll 6
    for (int j = 0; j < 6; ++j) {
      _mm256_store_pd (X + 8 * j,
                       _mm256_fmadd_pd (ws_lo, h_lo[j], _mm256_load_pd (X + 8 * j)));
      _mm256_store_pd (
          X + 8 * j + 4,
          _mm256_fmadd_pd (ws_hi, h_hi[j], _mm256_load_pd (X + 8 * j + 4)));
    }
    g = horizontalSumAvx2 (_mm256_add_pd (gsum_lo, gsum_hi));
    cur = 1 - cur;
  }
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 6; ++i)
      xi_accum[6 * j + i] += X[8 * j + i];
}
#endif

#ifdef PCL_MCHMM_AVX2_DISPATCH
/** Rows of the 4 x 4 block (r0 r1 r2 r3) become its columns. */
__attribute__ ((target ("avx2,fma"))) inline void
transpose4x4Avx2 (__m256d& r0, __m256d& r1, __m256d& r2, __m256d& r3)
{
  const __m256d t0 = _mm256_unpacklo_pd (r0, r1), t1 = _mm256_unpackhi_pd (r0, r1);
  const __m256d t2 = _mm256_unpacklo_pd (r2, r3), t3 = _mm256_unpackhi_pd (r2, r3);
  r0 = _mm256_permute2f128_pd (t0, t2, 0x20);
  r1 = _mm256_permute2f128_pd (t1, t3, 0x20);
  r2 = _mm256_permute2f128_pd (t0, t2, 0x31);
  r3 = _mm256_permute2f128_pd (t1, t3, 0x31);
}

/** The log-emissions of ForwardBackwardKernel::computeEmissions for N = 6 states and
 * D = 4 or 5 features with AVX2 + FMA, four time steps per iteration: ℓ_t(j) =
 * log_norm_j + Σ_d (o_td - μ_jd)² h_jd, m_t = max_j ℓ_t(j), b(j, t) = ℓ_t(j) - m_t
 * (before the exp). The observations are transposed so that each lane is one time step
 * (no horizontal sums; D = 4 by a 4 x 4 transpose, D = 5 by strided loads); the scalar
 * loop of the portable path did 6 D dependent updates per step. mu, h: 6 x D
 * column-major; obs: D x T column-major; b: 6 x T column-major. Time steps past the
 * last multiple of 4 are left to the caller. Returns false if some m_t is not finite
 * (an impossible ring; the values are then meaningless). */
template <int D>
__attribute__ ((target ("avx2,fma"))) inline bool
logEmissionsSixStatesAvx2 (const double* mu,
                           const double* h,
                           const double* log_norm,
                           const double* obs,
                           int T,
                           double* b,
                           double* m)
{
  static_assert (D == 4 || D == 5, "written for 4 or 5 features");
  bool ok = true;
  for (int t = 0; t + 4 <= T; t += 4) {
    __m256d x[D]; // x[d]: feature d at t..t+3
    if constexpr (D == 4) {
      for (int i = 0; i < 4; ++i)
        x[i] = _mm256_loadu_pd (obs + 4 * (t + i));
      transpose4x4Avx2 (x[0], x[1], x[2], x[3]);
    }
    else {
      for (int d = 0; d < D; ++d)
        x[d] = _mm256_set_pd (obs[D * (t + 3) + d],
                              obs[D * (t + 2) + d],
                              obs[D * (t + 1) + d],
                              obs[D * t + d]);
    }
    __m256d ell[6];
#pragma GCC unroll 6
    for (int j = 0; j < 6; ++j) {
      __m256d acc = _mm256_set1_pd (log_norm[j]);
#pragma GCC unroll 5
      for (int d = 0; d < D; ++d) {
        const __m256d diff = _mm256_sub_pd (x[d], _mm256_set1_pd (mu[6 * d + j]));
        acc = _mm256_fmadd_pd (
            _mm256_mul_pd (diff, diff), _mm256_set1_pd (h[6 * d + j]), acc);
      }
      ell[j] = acc;
    }
    const __m256d mx =
        _mm256_max_pd (_mm256_max_pd (_mm256_max_pd (ell[0], ell[1]), ell[2]),
                       _mm256_max_pd (_mm256_max_pd (ell[3], ell[4]), ell[5]));
    // The maximum is finite iff mx - mx == 0. max_pd drops a NaN operand, so NaNs
    // are caught on the sum of the six (ℓ is never +inf: h < 0).
    const __m256d zero = _mm256_sub_pd (mx, mx);
    const __m256d sum =
        _mm256_add_pd (_mm256_add_pd (_mm256_add_pd (ell[0], ell[1]), ell[2]),
                       _mm256_add_pd (_mm256_add_pd (ell[3], ell[4]), ell[5]));
    ok = ok && _mm256_movemask_pd (_mm256_cmp_pd (zero, zero, _CMP_EQ_OQ)) == 0xf &&
         _mm256_movemask_pd (_mm256_cmp_pd (sum, sum, _CMP_ORD_Q)) == 0xf;
    _mm256_storeu_pd (m + t, mx);
    for (int j = 0; j < 6; ++j)
      ell[j] = _mm256_sub_pd (ell[j], mx);
    // Back to one 6-state column per time step: states 0-3 by a 4 x 4 transpose,
    // states 4-5 as 2-wide halves.
    transpose4x4Avx2 (ell[0], ell[1], ell[2], ell[3]);
    const __m256d lo45 = _mm256_unpacklo_pd (ell[4], ell[5]);
    const __m256d hi45 = _mm256_unpackhi_pd (ell[4], ell[5]);
    const __m128d tail[4] = {_mm256_castpd256_pd128 (lo45),
                             _mm256_castpd256_pd128 (hi45),
                             _mm256_extractf128_pd (lo45, 1),
                             _mm256_extractf128_pd (hi45, 1)};
    for (int i = 0; i < 4; ++i) {
      _mm256_storeu_pd (b + 6 * (t + i), ell[i]);
      _mm_storeu_pd (b + 6 * (t + i) + 4, tail[i]);
    }
  }
  return ok;
}
#endif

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
      capacity_ = store_capacity_ = 0; // buffers are N x T and N x N*T: re-size them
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

  /** Use the AVX2 + FMA kernels (emissions, forward, backward) for 6 states and 4
   * features when the CPU has it (default: yes). Off, every size runs the portable
   * Eigen code. */
  void
  setUseAvx2 (bool on)
  {
    use_avx2_ = on && cpuHasAvx2Fma();
  }

  /** Within the AVX2 path, run the paired forward pass (forwardPair) with AVX-512 when
   * the CPU has it (default: yes; bit-identical either way, so this only exists for
   * tests and benchmarks). */
  void
  setUseAvx512 (bool on)
  {
    use_avx512_ = on && cpuHasAvx512();
  }

  /** Scaled emissions of one ring: b̃_t(j) = exp(ℓ_t(j) - m_t) in column t of b_, m_t in
   * m_. */
  void
  computeEmissions (const Ring& ring)
  {
    const int T = static_cast<int> (ring.cols());
    reserve (T);
    emissions_ok_ = true;
    int t_begin = 0;
#ifdef PCL_MCHMM_AVX2_DISPATCH
    if constexpr (N == 6 && (D == 4 || D == 5)) {
      if (use_avx2_) {
        emissions_ok_ = logEmissionsSixStatesAvx2<D> (mu_.data(),
                                                      half_inv_var_.data(),
                                                      log_norm_.data(),
                                                      ring.data(),
                                                      T,
                                                      b_.data(),
                                                      m_.data());
        t_begin = T - T % 4;
      }
    }
#endif
    for (int t = t_begin; t < T; ++t) {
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
    if (store)
      reserveStore (T);
    LogProductAccumulator log_c;
    double sum_m = 0.0;
#ifdef PCL_MCHMM_AVX2_DISPATCH
    if (N == 6 && use_avx2_) {
      double c_last = 0.0;
      if (!forwardSixStatesAvx2 (A_.data(),
                                 b_.data(),
                                 T,
                                 store ? F_store_.data() : nullptr,
                                 log_c,
                                 F_cur_.data(),
                                 c_last))
        return -std::numeric_limits<double>::infinity();
      for (int t = 0; t < T; ++t)
        sum_m += m_ (t);
      return finishForward (sum_m, log_c, c_last);
    }
#endif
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
    return finishForward (sum_m, log_c, c);
  }

  /** forward (T, false) of this kernel's and `other`'s last emissions, which must come
   * from the same model and have the same length T: one interleaved loop with the AVX2
   * kernel (same results as two calls, bit for bit), two calls otherwise. */
  void
  forwardPair (ForwardBackwardKernel& other, int T, double& l_this, double& l_other)
  {
#ifdef PCL_MCHMM_AVX2_DISPATCH
    if (N == 6 && use_avx2_ && other.use_avx2_ && emissions_ok_ &&
        other.emissions_ok_) {
      LogProductAccumulator log_c, other_log_c;
      double c_last = 0.0, other_c_last = 0.0;
      const auto kernel = use_avx512_ && other.use_avx512_ ? forwardSixStatesPairAvx512
                                                           : forwardSixStatesPairAvx2;
      if (!kernel (A_.data(),
                   b_.data(),
                   other.b_.data(),
                   T,
                   log_c,
                   other_log_c,
                   F_cur_.data(),
                   other.F_cur_.data(),
                   c_last,
                   other_c_last)) {
        // One of the two is impossible; which one does not matter to the callers
        // (a sum over rings), so both are reported so.
        l_this = l_other = -std::numeric_limits<double>::infinity();
        return;
      }
      double sum_m = 0.0, other_sum_m = 0.0;
      for (int t = 0; t < T; ++t) {
        sum_m += m_ (t);
        other_sum_m += other.m_ (t);
      }
      l_this = finishForward (sum_m, log_c, c_last);
      l_other = other.finishForward (other_sum_m, other_log_c, other_c_last);
      return;
    }
#endif
    l_this = forward (T, false);
    l_other = other.forward (T, false);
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
#ifdef PCL_MCHMM_AVX2_DISPATCH
    if (N == 6 && use_avx2_ && xi_out == nullptr) {
      gamma_tmp_.resize (6, T);
      backwardSixStatesAvx2 (
          A_.data(), b_.data(), F_store_.data(), T, gamma_tmp_.data(), xi_accum.data());
      gamma = gamma_tmp_;
      return;
    }
#endif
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
  /** log P_circ from F̃_T (in F_cur_) and its sum c_T: z = tr(F̂_T A) = Σ_{i,j}
   * F̃_T[i,j] a_ji / c_T. */
  double
  finishForward (double sum_m, const LogProductAccumulator& log_c, double c) const
  {
    const double z = (F_cur_.array() * A_.transpose().array()).sum() / c;
    if (!(z > 0.0))
      return -std::numeric_limits<double>::infinity();
    return sum_m + log_c.value() + std::log (z);
  }

  void
  reserve (int T)
  {
    if (T > capacity_) {
      capacity_ = T;
      b_.resize (n_, T);
      m_.resize (T);
    }
  }

  /** The F̃_t storage of the backward pass, sized only when a pass stores (the
   * log-likelihood never does). */
  void
  reserveStore (int T)
  {
    if (T > store_capacity_) {
      store_capacity_ = T;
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
  int capacity_ = 0, store_capacity_ = 0;
  bool use_avx2_ = cpuHasAvx2Fma();
  bool use_avx512_ = cpuHasAvx512();
  bool emissions_ok_ = true;
  MatNN A_;
  MatND mu_;
  MatND half_inv_var_;
  VecN log_norm_;
  MatNX b_;
  Eigen::VectorXd m_;
  MatNX F_store_;
  MatNN AB_, F_cur_, F_next_, G_, G_next_, H_;
  Eigen::MatrixXd gamma_tmp_; ///< γ of the AVX2 backward pass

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

/** The D of the fixed-size <6, D> kernel that serves N states and D features (D = 4,
 * the paper's and v1's rows, or 5, the default's; AVX2 emissions, forward and backward
 * passes), 0 for the dynamic kernel. */
inline int
fixedKernelDimension (int num_states, int dim)
{
  return num_states == 6 && (dim == 4 || dim == 5) ? dim : 0;
}

inline int
fixedKernelDimension (const CircularGaussianHMM& model)
{
  return fixedKernelDimension (model.numStates(), model.dimension());
}

} // namespace detail
} // namespace hmm
} // namespace pcl_mchmm
