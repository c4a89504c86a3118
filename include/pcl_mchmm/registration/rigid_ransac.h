#pragma once

/** \file rigid_ransac.h
 * \brief Rigid RANSAC on keypoint correspondences (method.md §7.3), Eigen only.
 *
 * The engine behind CorrespondenceRejectorRigidRANSAC, usable without PCL. Frames: a
 * pair (s, t) says that source point `source[s]` corresponds to target point
 * `target[t]`; the estimated motion maps source to target: target ~ R * source + t.
 */

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace pcl_mchmm {
namespace registration {

/** \brief All settings of the rigid RANSAC stage. */
struct RigidRANSACSettings {
  /// tau_in: a pair is an inlier when ||R p + t - q|| < tau_in (mesh units, e.g.
  /// metres). REQUIRED > 0; the default 0 makes every run fail with a clear error.
  /// method.md suggests max(3 mr, 0.01 D). It also sets the sample pre-checks: edge
  /// lengths must agree within 2 tau_in, and both sample triangles must have an area >
  /// tau_in^2 (rejects collinear / tiny samples).
  double inlier_threshold = 0.0;
  /// Up to this many pairs, every triplet is enumerated (deterministic, complete;
  /// C(100,3) = 161,700 triplets, most stopped by the pre-check). Above it, adaptive
  /// RANSAC in PROSAC order (default 100).
  int exhaustive_limit = 100;
  /// Adaptive mode only: maximum number of drawn triplets (default 10,000). It is also
  /// T_N, the length of the PROSAC schedule that grows the sampling pool from the best
  /// 3 pairs to all of them.
  int max_iterations = 10000;
  /// Adaptive mode only: stop after N = log(1 - confidence) / log(1 - w^3) triplets, w
  /// = best inlier ratio so far (default 0.999, unitless, in (0, 1)).
  double confidence = 0.999;
  /// Failure when the best consensus has fewer inliers (default 4: a triplet alone
  /// always "agrees").
  int min_inliers = 4;
  /// Failure when inliers / pairs is below this (default 0 = off; unitless, in [0, 1]).
  double min_inlier_ratio = 0.0;
  /// Least-squares refits on the inlier set, each followed by a new inlier search,
  /// until the set is stable (default 5; 0 keeps the pose of the best triplet). A refit
  /// that would lose inliers ends the loop with the least-squares pose of the current
  /// set.
  int refine_iterations = 5;
  /// Used only when normals are given (estimateRigidRANSAC's optional normals, or
  /// PointNormal clouds in CorrespondenceRejectorRigidRANSAC): the pose handed out is
  /// the least-squares fit of the final inlier set in which each inlier's normal pair
  /// pulls the rotation as much as a point pair at this distance from the centroid
  /// would (mesh units; default 0 = points only). The inlier set and the acceptance
  /// tests are those of the points alone, so normals never make a consensus pass. On a
  /// small, elongated overlap the rotation about the long axis is barely fixed by the
  /// points and a wrong pair near that axis tilts it; the normals fix it. On the bunny
  /// scans d_K (4 tau_in) took the worst overlapping pair from 7.6 to 3.9 deg.
  double normal_lever = 0.0;
  /// Failure when the best consensus could be explained by chance. Number of false
  /// alarms (a-contrario, as in Moisan & Stival's ORSA):
  ///   NFA = H * P[ Binomial(n - 3, p0) >= k - 3 ],
  /// with H the number of solved triplets, n the pairs, k the inliers of the best pose,
  /// and p0 the probability that a pair is an inlier by chance under a pose fitted to 3
  /// pairs. p0 is measured on the input itself with the correspondences destroyed
  /// (null_shuffles, null_samples), so it reflects the real geometry (surface, keypoint
  /// spacing, tau_in) instead of a uniform-volume model. The pose is accepted when NFA
  /// < max_false_alarms (default 1e-2: about 1 % of inputs without any true
  /// correspondence accepted by chance; +inf disables the test, any value must be > 0).
  /// Measured (uniform clouds in a unit cube, random correspondences, n = 13..150,
  /// tau_in = 0.02..0.2, 200 seeds each): 9 of 3,200 runs accepted, worst cell 3/200 at
  /// tau_in = 20 % of the extent. Points on a unit sphere with noise tau_in / 5, 100
  /// seeds, tau_in = 0.02..0.1: accepted in 100 % of runs from n = 20 with >= 30 %
  /// correct pairs; n = 13: 99 % with 40 %, 50-94 % with 30 % (4 pairs); n = 10 with 30
  /// %: 31-49 %. The price of the test is on tiny candidate sets.
  double max_false_alarms = 1e-2;
  /// Chance-level estimate: number of random permutations of the pairs' target points
  /// (default 10), and solved random triplets per permutation (default 200; only the
  /// area pre-check is applied, since consistent triplets are rare in shuffled data).
  /// p0 = (hits + 1) / (trials + 1), where trials are the other pairs of each sample,
  /// so 0 shuffles give p0 = 1 (every consensus then fails the test unless
  /// max_false_alarms = +inf). Cost ~ null_shuffles * null_samples * n residuals.
  int null_shuffles = 10;
  int null_samples = 200;
  /// Seed of the platform-independent generator (splitmix64) for the adaptive search
  /// and the chance-level estimate (default 0).
  std::uint64_t seed = 0;
};

/** \brief Everything the RANSAC stage found, also on failure (for diagnostics). */
struct RigidRANSACResult {
  /// True when a pose passed every acceptance test. When false, `inliers` is empty and
  /// `transformation` is the identity: a failed run never hands out a pose.
  bool converged = false;
  /// Target <- source motion [R t; 0 1].
  Eigen::Matrix4d transformation = Eigen::Matrix4d::Identity();
  /// Indices into the pair list, ascending.
  std::vector<int> inliers;
  /// Sum of ||R p + t - q|| over the inliers (mesh units).
  double residual_sum = 0.0;
  /// Inlier count of the best consensus, kept even when it is rejected.
  int best_inlier_count = 0;
  /// Triplets enumerated or drawn, and those that passed the pre-check and were solved
  /// (H).
  long long samples = 0;
  long long hypotheses = 0;
  /// True when every triplet was enumerated.
  bool exhaustive = false;
  /// p0 and NFA of the best consensus (see RigidRANSACSettings::max_false_alarms).
  double chance_inlier_probability = std::numeric_limits<double>::quiet_NaN();
  double false_alarms = std::numeric_limits<double>::infinity();
  /// Why it failed (empty on success).
  std::string message;
};

/** \brief Least-squares rigid motion (Kabsch / Umeyama without scale) with a proper
 * rotation.
 *
 * Minimises sum ||R src_k + t - tgt_k||^2 over rotations with det(R) = +1 (the SVD sign
 * fix), so a reflection is never returned, including for planar input (where the fix
 * gives the exact answer). Optional normals (one column per point, both or neither)
 * add normal_lever^2 * sum ||R n_src - n_tgt||^2 to the objective: each normal pair
 * weighs like a point pair at distance normal_lever (mesh units) from the centroid; a
 * pair with a non-finite normal contributes its points only.
 * \return false (R = I, t = 0) when there are fewer than 3 points, any point is
 * non-finite, the normal counts do not match, or the cross-covariance has rank <= 1
 * (collinear or coincident points without normals to fix the rotation about the
 * line).
 */
bool
estimateRigidKabsch (const Eigen::Matrix3Xd& src,
                     const Eigen::Matrix3Xd& tgt,
                     Eigen::Matrix3d& rotation,
                     Eigen::Vector3d& translation,
                     const Eigen::Matrix3Xd& src_normals = Eigen::Matrix3Xd(),
                     const Eigen::Matrix3Xd& tgt_normals = Eigen::Matrix3Xd(),
                     double normal_lever = 0.0);

/** \brief Rigid RANSAC over `pairs` = (source index, target index), given in PROSAC
 * order (best first).
 *
 * Search: when pairs.size() <= exhaustive_limit, all triplets in lexicographic order;
 * otherwise PROSAC (Chum & Matas 2005) sampling with the adaptive stopping rule,
 * seeded. Each triplet passes the edge and area pre-checks, is solved by
 * estimateRigidKabsch, and scored by (number of inliers, then the smaller residual
 * sum). The best one is refined by least squares on its inliers (<= refine_iterations
 * times). Pairs whose points are non-finite are never inliers. Deterministic: same
 * input and seed => same result.
 *
 * Optional normals: `source_normals[i]` is the unit normal of `source[i]` (likewise
 * for the target); they join the final least-squares fit with the weight of
 * RigidRANSACSettings::normal_lever (a pair with a non-finite normal contributes its
 * points only). Both empty (default) = positions only; otherwise both must match their
 * point counts.
 * \return result.converged. On failure result.message says why (invalid settings,
 * out-of-range indices, normal counts, fewer than 3 pairs, no valid sample, too few
 * inliers, or a consensus explainable by chance).
 */
bool
estimateRigidRANSAC (const std::vector<Eigen::Vector3d>& source,
                     const std::vector<Eigen::Vector3d>& target,
                     const std::vector<std::pair<int, int>>& pairs,
                     const RigidRANSACSettings& settings,
                     RigidRANSACResult& result,
                     const std::vector<Eigen::Vector3d>& source_normals = {},
                     const std::vector<Eigen::Vector3d>& target_normals = {});

} // namespace registration
} // namespace pcl_mchmm
