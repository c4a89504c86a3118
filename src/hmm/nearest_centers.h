#pragma once

// Private header of the hmm area: the k-means assignment step of the HMM
// initialisation, vectorised for 4-D and 5-D observations (fit.cpp; tested against the
// scalar loop in test_fit.cpp).

#include <Eigen/Core>

#include "forward_backward.h" // PCL_MCHMM_AVX2_DISPATCH, <immintrin.h>

namespace pcl_mchmm {
namespace hmm {
namespace detail {

#ifdef PCL_MCHMM_AVX2_DISPATCH
/** The nearest of k centers for D-dimensional points (D = 4 or 5), four points at a
 * time (AVX2, no FMA): the same subtractions, squares and additions in the same order
 * as squaredDistance<D>, and ties to the lower center index, so the labels and
 * distances are bit-identical to the scalar loop. Fills best / best_d for the first n
 * rounded down to 4 points and returns that count. Points and centers are contiguous
 * D-vectors. */
template <int D>
__attribute__ ((target ("avx2"))) inline Eigen::Index
nearestCentersAvx2 (const double* pts,
                    Eigen::Index n,
                    const double* centers,
                    int k,
                    int* best,
                    double* best_d)
{
  static_assert (D == 4 || D == 5, "written for 4 or 5 dimensions");
  Eigen::Index i = 0;
  for (; i + 4 <= n; i += 4) {
    const double* p = pts + D * i;
    __m256d x[D]; // x[d] = coordinate d of the four points
    if constexpr (D == 4) {
      // 4 x 4 transpose.
      const __m256d p0 = _mm256_loadu_pd (p), p1 = _mm256_loadu_pd (p + 4),
                    p2 = _mm256_loadu_pd (p + 8), p3 = _mm256_loadu_pd (p + 12);
      const __m256d t0 = _mm256_unpacklo_pd (p0, p1), t1 = _mm256_unpackhi_pd (p0, p1);
      const __m256d t2 = _mm256_unpacklo_pd (p2, p3), t3 = _mm256_unpackhi_pd (p2, p3);
      x[0] = _mm256_permute2f128_pd (t0, t2, 0x20);
      x[1] = _mm256_permute2f128_pd (t1, t3, 0x20);
      x[2] = _mm256_permute2f128_pd (t0, t2, 0x31);
      x[3] = _mm256_permute2f128_pd (t1, t3, 0x31);
    }
    else {
      for (int d = 0; d < D; ++d)
        x[d] = _mm256_set_pd (p[3 * D + d], p[2 * D + d], p[D + d], p[d]);
    }
    // (No lambda here: it would not inherit the AVX2 target.)
    __m256d dmin = _mm256_setzero_pd(), arg = _mm256_setzero_pd();
    for (int c = 0; c < k; ++c) {
      const double* q = centers + D * c;
      __m256d diff = _mm256_sub_pd (x[0], _mm256_set1_pd (q[0]));
      __m256d d = _mm256_mul_pd (diff, diff); // == 0.0 + diff² of the scalar loop
      for (int e = 1; e < D; ++e) {
        diff = _mm256_sub_pd (x[e], _mm256_set1_pd (q[e]));
        d = _mm256_add_pd (d, _mm256_mul_pd (diff, diff));
      }
      if (c == 0) {
        dmin = d;
        continue;
      }
      const __m256d closer = _mm256_cmp_pd (d, dmin, _CMP_LT_OQ);
      dmin = _mm256_blendv_pd (dmin, d, closer);
      arg = _mm256_blendv_pd (arg, _mm256_set1_pd (static_cast<double> (c)), closer);
    }
    alignas (32) double a[4];
    _mm256_store_pd (a, arg);
    _mm256_storeu_pd (best_d + i, dmin);
    for (int l = 0; l < 4; ++l)
      best[i + l] = static_cast<int> (a[l]);
  }
  return i;
}
#endif

} // namespace detail
} // namespace hmm
} // namespace pcl_mchmm
