#pragma once

#include <pcl_mchmm/registration/assignment.h>

#include <pcl/registration/correspondence_rejection.h>

namespace pcl_mchmm {
namespace registration {

/** \brief Optimal one-to-one assignment of many-to-many candidate correspondences
 * (method.md §7.2).
 *
 * Input: any set of candidates (index_query = source keypoint, index_match = target
 * keypoint, distance = cost, lower = better, any sign, e.g. an HMM distance or a
 * negated similarity). The cost matrix has one row per distinct index_query and one
 * column per distinct index_match; pairs that are not candidates are forbidden (+inf);
 * duplicated pairs keep their lowest cost. solveAssignment then picks the minimum-cost
 * one-to-one subset, with the dummy cost c_0 = the `dummy_quantile` of the candidate
 * costs: pairs costlier than c_0 are dropped (see AssignmentSettings).
 *
 * Output: the kept correspondences sorted by cost ascending (ties: by index_query, then
 * index_match), i.e. the PROSAC order expected by CorrespondenceRejectorRigidRANSAC.
 * Unlike pcl::registration::CorrespondenceRejectorOneToOne (greedy: keeps each target's
 * best source), the assignment is globally optimal, and it is also one-to-one on the
 * source side.
 *
 * Correspondences with a NaN or -inf distance, or negative indices, are ignored (with a
 * PCL_WARN).
 */
class CorrespondenceRejectorOneToOneAssignment
: public pcl::registration::CorrespondenceRejector {
public:
  using Ptr = pcl::shared_ptr<CorrespondenceRejectorOneToOneAssignment>;
  using ConstPtr = pcl::shared_ptr<const CorrespondenceRejectorOneToOneAssignment>;

  explicit CorrespondenceRejectorOneToOneAssignment (
      const AssignmentSettings& settings = AssignmentSettings());

  /// Quantile q of the candidate costs used as dummy cost (default 0.5; < 0 disables
  /// the dummies).
  void
  setDummyQuantile (double quantile)
  {
    settings_.dummy_quantile = quantile;
  }
  double
  getDummyQuantile () const
  {
    return settings_.dummy_quantile;
  }
  void
  setSettings (const AssignmentSettings& settings)
  {
    settings_ = settings;
  }
  const AssignmentSettings&
  getSettings () const
  {
    return settings_;
  }

  void
  getRemainingCorrespondences (
      const pcl::Correspondences& original_correspondences,
      pcl::Correspondences& remaining_correspondences) override;

  /// c_0 of the last run (NaN with the dummies disabled, +inf without usable
  /// candidates).
  double
  getDummyCost () const
  {
    return dummy_cost_;
  }
  /// Objective of the last run (see solveAssignment).
  double
  getTotalCost () const
  {
    return total_cost_;
  }

protected:
  void
  applyRejection (pcl::Correspondences& correspondences) override
  {
    getRemainingCorrespondences (*input_correspondences_, correspondences);
  }

  AssignmentSettings settings_;
  double dummy_cost_ = std::numeric_limits<double>::quiet_NaN();
  double total_cost_ = std::numeric_limits<double>::quiet_NaN();
};

} // namespace registration
} // namespace pcl_mchmm
