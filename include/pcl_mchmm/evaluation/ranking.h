#pragma once

/** \file ranking.h
 * \brief The ranking arithmetic of the TOSCA protocol (paper §4.1, method.md §8): true
 * ranks in a reference x test cost matrix, precision curves, CSLS hubness reduction
 * and the mirror-twin diagnostic. Eigen and TriangleMesh only (no PCL), so that the
 * protocol's numbers can be checked against brute force in a unit test.
 *
 * Research harness, not public API: these headers are not installed.
 */

#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

#include <vector>

namespace pcl_mchmm {
namespace evaluation {

/** \brief Rank of each valid reference keypoint's true correspondent. Row i of `cost`
 * (reference keypoint i; lower = better) holds its cost to every test keypoint, and
 * its true correspondent is test keypoint i (TOSCA poses share vertex indexing).
 * rank_i = 1 + number of test keypoints j != i whose cost is not greater than the true
 * one: ties count against the truth, so a descriptor that gives every pair the same
 * cost (or +inf) ranks nothing first. A NaN cost counts against the truth like a tie,
 * and a NaN truth ranks last.
 * \param[in] cost reference x test costs (square: one test keypoint per reference one)
 * \param[in] ref_valid ref_valid[i] = 0 skips reference keypoint i (no signature)
 * \return one rank per valid reference keypoint, in row order */
std::vector<int>
trueRanks (const Eigen::MatrixXd& cost, const std::vector<char>& ref_valid);

/** \brief precision(P) for P = 1..length: the fraction of `ranks` that are <= P (0
 * for every P when `ranks` is empty). */
std::vector<double>
precisionCurve (const std::vector<int>& ranks, int length);

/** \brief Mean of the k smallest finite entries of `values` (all of them when fewer
 * than k are finite; 0 when none is). */
double
meanOfSmallest (std::vector<double> values, int k);

/** \brief Cross-domain similarity local scaling (CSLS, Conneau et al. 2018) of a ref x
 * test cost matrix: c'(i, j) = 2 c(i, j) - r_i - s_j, with r_i the mean of the k
 * smallest costs of row i and s_j that of column j (finite entries only, see
 * meanOfSmallest). A "hub", a test keypoint close to many references, gets a low s_j
 * and so a higher cost everywhere. The row term does not change a row's ranking; it
 * keeps c' symmetric in its roles. */
Eigen::MatrixXd
cslsCost (const Eigen::MatrixXd& cost, int k);

/** \brief Mirror twin of each keypoint of the reference mesh: the keypoint j != i
 * nearest to keypoint i's position mirrored in x about the axis-aligned bounding-box
 * centre, accepted only within 0.25 d_K (else -1). A diagnostic of left/right
 * symmetric confusions (TOSCA's poses stand with x across the body).
 * \param[in] d_k the support radius (mesh units) */
std::vector<int>
mirrorTwins (const mesh::TriangleMesh& mesh,
             const std::vector<int>& keypoints,
             double d_k);

/** \brief Rank-1 misses of one cost matrix, and how many of them land on the mirror
 * twin. */
struct Rank1Misses {
  /// Valid reference keypoints whose true correspondent is not ranked first (the P@1
  /// criterion of trueRanks: a tie with the truth is a miss).
  int misses = 0;
  /// Misses whose first best-cost test keypoint other than the truth is the twin.
  int to_mirror_twin = 0;
};

/** \brief Counts the rank-1 misses of `cost` (see Rank1Misses); `twins` as returned
 * by mirrorTwins for the same keypoints. */
Rank1Misses
countRank1Misses (const Eigen::MatrixXd& cost,
                  const std::vector<char>& ref_valid,
                  const std::vector<int>& twins);

} // namespace evaluation
} // namespace pcl_mchmm
