#pragma once

/** \file multiview_icp.h
 * \brief ICP refinement of pairwise motions and of a whole set of views (PCL's
 * IterativeClosestPoint, point-to-point or point-to-plane), with a shrinking
 * correspondence gate.
 *
 * Why a schedule that ends tight: on the Stanford bunny, point-to-point ICP started at
 * the true pose drifts by up to 2.2 degrees with a 5 mm gate on low-overlap pairs, but
 * stays within 0.35-0.6 degrees with a 1-2 mm gate (shared/data/README.md). A loose
 * first gate pulls in a coarse RANSAC pose, the tight last gate keeps only true
 * overlap.
 *
 * Point-to-plane (ICPRefinementSettings::point_to_plane) minimises the distances to
 * the target's tangent planes and converges in 3-5 iterations per gate where
 * point-to-point slides along the surface by a fraction of the remaining error per
 * iteration (bench_registration, BM_PairICP: 3.4x faster on the bunny pairs).
 *
 * The correspondence search is a search::SerialKdTree: PCL's own tree opens an OpenMP
 * region per query, 12x the cost of the search itself on ICP's queries
 * (bench_registration, BM_NearestNeighbour).
 */

#include <pcl/search/kdtree.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <memory>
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
  /// Minimise point-to-plane distances (PCL's TransformationEstimationPointToPlaneLLS)
  /// where the target has normals, instead of point-to-point (SVD; default false).
  bool point_to_plane = false;
};

/** \brief An ICP target prepared once: its points (with normals, for point-to-plane
 * ICP) and their kd-tree (a search::SerialKdTree), shared by every pair aligned to it
 * (the tree's queries are const, so threads may share a target). */
class ICPTarget {
public:
  using Ptr = std::shared_ptr<ICPTarget>;
  using ConstPtr = std::shared_ptr<const ICPTarget>;
  using PointT = pcl::PointNormal;

  /** \param[in] points   the target points (null or empty: an empty target)
   * \param[in] normals  their unit normals, one per point, or null. A count mismatch or
   * a non-finite or zero normal anywhere leaves the target without normals (it is then
   * aligned point-to-point). */
  explicit ICPTarget (const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& points,
                      const pcl::PointCloud<pcl::Normal>::ConstPtr& normals = nullptr);
  /** \brief From points that already carry their normals (`has_normals` says whether
   * they are valid). */
  ICPTarget (const pcl::PointCloud<PointT>::ConstPtr& points, bool has_normals);

  bool
  empty () const
  {
    return cloud_->empty();
  }
  bool
  hasNormals () const
  {
    return has_normals_;
  }
  const pcl::PointCloud<PointT>::ConstPtr&
  cloud () const
  {
    return cloud_;
  }
  const pcl::search::KdTree<PointT>::Ptr&
  tree () const
  {
    return tree_;
  }

private:
  void
  buildTree ();

  pcl::PointCloud<PointT>::ConstPtr cloud_;
  pcl::search::KdTree<PointT>::Ptr tree_;
  bool has_normals_ = false;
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
               const ICPTarget& target,
               const Eigen::Matrix4d& initial,
               const ICPRefinementSettings& settings,
               Eigen::Matrix4d& refined,
               double* overlap = nullptr);

/** \brief The same against a target without normals (point-to-point), whose kd-tree is
 * built for this call. */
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
 * cloud that other views are aligned to (point-to-plane when every active target has
 * normals). \return false with `error` on size mismatch or a null target.
 */
bool
refineJointICP (const std::vector<pcl::PointCloud<pcl::PointXYZ>::ConstPtr>& sources,
                const std::vector<ICPTarget::ConstPtr>& targets,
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
