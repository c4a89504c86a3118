#pragma once

#include <pcl_mchmm/registration/rigid_ransac.h>

#include <pcl/registration/correspondence_rejection.h>
#include <pcl/point_types.h>

namespace pcl_mchmm {
namespace registration {

/** \brief Rigid RANSAC on keypoint positions as a PCL correspondence rejector
 * (method.md §7.3).
 *
 * Input: correspondences `index_query` -> source keypoint, `index_match` -> target
 * keypoint, with `distance` = descriptor cost (lower = better). They are visited in
 * order of increasing distance (stable sort), which is the PROSAC order. Up to
 * `exhaustive_limit` pairs, every triplet is tried; above it, seeded adaptive PROSAC.
 * See RigidRANSACSettings for the pre-checks, the refinement and the failure tests.
 *
 * Unlike pcl::registration::CorrespondenceRejectorSampleConsensus, which returns its
 * input and an identity pose when it fails (pcl_notes.md §3.2 Gotcha 1), a failure here
 * is visible: the remaining set is EMPTY, hasConverged() is false,
 * getBestTransformation() is the identity, and a PCL_WARN / PCL_ERROR with the reason
 * is printed (also available from getResult().message). "Failure" includes a consensus
 * that random correspondences would reach by chance (no-overlap pairs), so a confident
 * wrong pose is not returned.
 *
 * Not a template: the algorithm only needs xyz (and optionally normals), so they are
 * copied to double precision from a PointXYZ or PointNormal cloud (overloads), or the
 * positions from a PCLPointCloud2 (ICP integration). That saves the impl/instantiation
 * split and its compile time. When both clouds are PointNormal, the normals join the
 * final least-squares fit with the weight RigidRANSACSettings::normal_lever (0 by
 * default: positions only).
 *
 * The remaining correspondences keep the input order; getInliersIndices() gives their
 * positions in the input vector (as PCL's rejector does). Correspondences whose points
 * are non-finite are never inliers. Several correspondences may share a keypoint (each
 * is counted); feed one-to-one input (CorrespondenceRejectorOneToOneAssignment) for
 * inlier counts that mean "matched keypoints".
 */
class CorrespondenceRejectorRigidRANSAC
: public pcl::registration::CorrespondenceRejector {
public:
  using Ptr = pcl::shared_ptr<CorrespondenceRejectorRigidRANSAC>;
  using ConstPtr = pcl::shared_ptr<const CorrespondenceRejectorRigidRANSAC>;

  // === Constructor
  explicit CorrespondenceRejectorRigidRANSAC (
      const RigidRANSACSettings& settings = RigidRANSACSettings());

  // === Inputs
  /// Source keypoint positions (index_query refers to them).
  void
  setInputSource (const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud);
  void
  setInputSource (const pcl::PointCloud<pcl::PointNormal>::ConstPtr& cloud);
  /// Target keypoint positions (index_match refers to them).
  void
  setInputTarget (const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud);
  void
  setInputTarget (const pcl::PointCloud<pcl::PointNormal>::ConstPtr& cloud);

  bool
  requiresSourcePoints () const override
  {
    return true;
  }
  /// Source positions from a blob with x, y, z fields (as ICP provides them).
  void
  setSourcePoints (pcl::PCLPointCloud2::ConstPtr cloud2) override;
  bool
  requiresTargetPoints () const override
  {
    return true;
  }
  void
  setTargetPoints (pcl::PCLPointCloud2::ConstPtr cloud2) override;

  // === Settings
  void
  setSettings (const RigidRANSACSettings& settings)
  {
    settings_ = settings;
  }
  const RigidRANSACSettings&
  getSettings () const
  {
    return settings_;
  }
  /// Shorthands for the most used fields of RigidRANSACSettings.
  void
  setInlierThreshold (double threshold)
  {
    settings_.inlier_threshold = threshold;
  }
  double
  getInlierThreshold () const
  {
    return settings_.inlier_threshold;
  }
  void
  setMaximumIterations (int max_iterations)
  {
    settings_.max_iterations = max_iterations;
  }
  void
  setSeed (std::uint64_t seed)
  {
    settings_.seed = seed;
  }

  // === Methods
  /** \brief Runs RANSAC on `original_correspondences`. On failure
   * `remaining_correspondences` is empty (never the input). */
  void
  getRemainingCorrespondences (
      const pcl::Correspondences& original_correspondences,
      pcl::Correspondences& remaining_correspondences) override;

  // === Results of the last run
  /// Target <- source motion; the identity when the last run failed.
  Eigen::Matrix4f
  getBestTransformation () const
  {
    return result_.transformation.cast<float>();
  }
  /// Same in double precision.
  const Eigen::Matrix4d&
  getBestTransformationDouble () const
  {
    return result_.transformation;
  }
  /// Positions of the inliers in the last input vector (ascending); empty on failure.
  void
  getInliersIndices (pcl::Indices& inlier_indices) const;
  bool
  hasConverged () const
  {
    return result_.converged;
  }
  /// Full diagnostics (counts, NFA, chance inlier probability, failure message). Its
  /// `inliers` are positions in the input vector, like getInliersIndices().
  const RigidRANSACResult&
  getResult () const
  {
    return result_;
  }

protected:
  void
  applyRejection (pcl::Correspondences& correspondences) override
  {
    getRemainingCorrespondences (*input_correspondences_, correspondences);
  }

  RigidRANSACSettings settings_;
  std::vector<Eigen::Vector3d> source_;
  std::vector<Eigen::Vector3d> target_;
  std::vector<Eigen::Vector3d> source_normals_; ///< empty unless a PointNormal source
  std::vector<Eigen::Vector3d> target_normals_; ///< empty unless a PointNormal target
  bool has_source_ = false;
  bool has_target_ = false;
  RigidRANSACResult result_;
  pcl::Indices inliers_;
};

} // namespace registration
} // namespace pcl_mchmm
