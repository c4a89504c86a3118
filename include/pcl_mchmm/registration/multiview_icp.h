#pragma once

/** \file multiview_icp.h
 * \brief ICP refinement of pairwise motions and of a whole set of views (PCL's
 * IterativeClosestPoint, point-to-point), with a shrinking correspondence gate.
 *
 * Why a schedule that ends tight: on the Stanford bunny, point-to-point ICP started at
 * the true pose drifts by up to 2.2 degrees with a 5 mm gate on low-overlap pairs, but
 * stays within 0.35-0.6 degrees with a 1-2 mm gate (shared/data/README.md). A loose
 * first gate pulls in a coarse RANSAC pose, the tight last gate keeps only true
 * overlap.
 */

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl_mchmm {
namespace registration {

/** \brief Settings of both refinements. */
struct ICPRefinementSettings {
  /// Correspondence gates, applied in order (mesh units; default 5, 2, 1 mm for data in
  /// metres). Each stage starts where the previous one stopped.
  std::vector<double> gates = {0.005, 0.002, 0.001};
  /// ICP iterations per gate (default 30).
  int iterations_per_gate = 30;
  /// Stop a stage when the motion of an iteration is below this (squared
  /// transformation-matrix difference, PCL's setTransformationEpsilon; default 1e-10).
  double transformation_epsilon = 1e-10;
  /// A stage whose correspondences are fewer than this fraction of the source points is
  /// considered to have lost the overlap; the refinement then returns the pose from
  /// before that stage (default 0.02, unitless).
  double min_overlap_fraction = 0.02;
  /// Joint refinement: sweeps over all views (default 3).
  int joint_sweeps = 3;
};

/** \brief Refines target_from_source by ICP of `source` against `target`.
 * \param[in] source    the points that move
 * \param[in] target    the points they are aligned with
 * \param[in] initial   the starting target_from_source motion
 * \param[in] settings  gates, iterations and stopping rules (ICPRefinementSettings)
 * \param[out] refined   the refined motion (= initial when nothing could be refined)
 * \param[out] overlap   optional: fraction of source points within the last gate
 * \return false (refined = initial) on empty input or when the first stage already
 * finds too little overlap. */
bool
refinePairICP (const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& source,
               const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& target,
               const Eigen::Matrix4d& initial,
               const ICPRefinementSettings& settings,
               Eigen::Matrix4d& refined,
               double* overlap = nullptr);

/** \brief Joint refinement of a set of views already placed in one frame: each sweep
 * visits the active views in order (the reference stays fixed) and aligns each against
 * the union of all other active views in their current poses (Gauss-Seidel), so every
 * view is pulled by all the views it overlaps, not only by its spanning-tree parent.
 *
 * `poses[v]` = reference_from_view, updated in place; inactive views are untouched and
 * ignored. `sources[v]` is the (sparser) cloud moved by ICP, `targets[v]` the (denser)
 * cloud that other views are aligned to. \return false with `error` on size mismatch.
 */
bool
refineJointICP (const std::vector<pcl::PointCloud<pcl::PointXYZ>::ConstPtr>& sources,
                const std::vector<pcl::PointCloud<pcl::PointXYZ>::ConstPtr>& targets,
                const std::vector<bool>& active,
                int reference,
                const ICPRefinementSettings& settings,
                std::vector<Eigen::Matrix4d>& poses,
                std::string* error = nullptr);

/** \brief Fraction of `source` points (moved by target_from_source) closer than
 * `distance` to a point of `target` (the overlap measure of shared/data/README.md). */
double
overlapFraction (const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& source,
                 const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& target,
                 const Eigen::Matrix4d& target_from_source,
                 double distance);

} // namespace registration
} // namespace pcl_mchmm
