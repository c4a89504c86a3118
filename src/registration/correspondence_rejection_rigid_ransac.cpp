#include <pcl_mchmm/registration/correspondence_rejection_rigid_ransac.h>

#include <pcl/conversions.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace pcl_mchmm {
namespace registration {

namespace {

template <typename PointT>
std::vector<Eigen::Vector3d>
positions (const pcl::PointCloud<PointT>& cloud)
{
  std::vector<Eigen::Vector3d> out;
  out.reserve (cloud.size());
  for (const auto& p : cloud.points)
    out.emplace_back (p.x, p.y, p.z);
  return out;
}

std::vector<Eigen::Vector3d>
normals (const pcl::PointCloud<pcl::PointNormal>& cloud)
{
  std::vector<Eigen::Vector3d> out;
  out.reserve (cloud.size());
  for (const auto& p : cloud.points)
    out.emplace_back (p.normal_x, p.normal_y, p.normal_z);
  return out;
}

} // namespace

CorrespondenceRejectorRigidRANSAC::CorrespondenceRejectorRigidRANSAC (
    const RigidRANSACSettings& settings)
: settings_ (settings)
{
  rejection_name_ = "CorrespondenceRejectorRigidRANSAC";
}

void
CorrespondenceRejectorRigidRANSAC::setInputSource (
    const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud)
{
  has_source_ = static_cast<bool> (cloud);
  source_ = cloud ? positions (*cloud) : std::vector<Eigen::Vector3d>();
  source_normals_.clear();
}

void
CorrespondenceRejectorRigidRANSAC::setInputSource (
    const pcl::PointCloud<pcl::PointNormal>::ConstPtr& cloud)
{
  has_source_ = static_cast<bool> (cloud);
  source_ = cloud ? positions (*cloud) : std::vector<Eigen::Vector3d>();
  source_normals_ = cloud ? normals (*cloud) : std::vector<Eigen::Vector3d>();
}

void
CorrespondenceRejectorRigidRANSAC::setInputTarget (
    const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud)
{
  has_target_ = static_cast<bool> (cloud);
  target_ = cloud ? positions (*cloud) : std::vector<Eigen::Vector3d>();
  target_normals_.clear();
}

void
CorrespondenceRejectorRigidRANSAC::setInputTarget (
    const pcl::PointCloud<pcl::PointNormal>::ConstPtr& cloud)
{
  has_target_ = static_cast<bool> (cloud);
  target_ = cloud ? positions (*cloud) : std::vector<Eigen::Vector3d>();
  target_normals_ = cloud ? normals (*cloud) : std::vector<Eigen::Vector3d>();
}

void
CorrespondenceRejectorRigidRANSAC::setSourcePoints (
    pcl::PCLPointCloud2::ConstPtr cloud2)
{
  source_normals_.clear();
  if (!cloud2) {
    has_source_ = false;
    source_.clear();
    return;
  }
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2 (*cloud2, cloud);
  has_source_ = true;
  source_ = positions (cloud);
}

void
CorrespondenceRejectorRigidRANSAC::setTargetPoints (
    pcl::PCLPointCloud2::ConstPtr cloud2)
{
  target_normals_.clear();
  if (!cloud2) {
    has_target_ = false;
    target_.clear();
    return;
  }
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2 (*cloud2, cloud);
  has_target_ = true;
  target_ = positions (cloud);
}

// Out of line: inlined, GCC 12 emits a spurious -Wnonnull for the vector copy in every
// caller.
void
CorrespondenceRejectorRigidRANSAC::getInliersIndices (
    pcl::Indices& inlier_indices) const
{
  inlier_indices = inliers_;
}

void
CorrespondenceRejectorRigidRANSAC::getRemainingCorrespondences (
    const pcl::Correspondences& original_correspondences,
    pcl::Correspondences& remaining_correspondences)
{
  remaining_correspondences.clear();
  inliers_.clear();
  result_ = RigidRANSACResult();
  if (!has_source_ || !has_target_) {
    result_.message = !has_source_ ? "no input source cloud was given"
                                   : "no input target cloud was given";
    PCL_ERROR ("[pcl_mchmm::%s::getRemainingCorrespondences] %s; returning no "
               "correspondences.\n",
               getClassName().c_str(),
               result_.message.c_str());
    return;
  }

  // PROSAC order: by increasing distance; stable, so equal costs keep the input order.
  const std::size_t n = original_correspondences.size();
  std::vector<int> order (n);
  std::iota (order.begin(), order.end(), 0);
  // A NaN distance sorts last (a plain `<` would break the strict weak ordering).
  const auto key = [&] (int k) {
    const float d = original_correspondences[k].distance;
    return std::isnan (d) ? std::numeric_limits<float>::infinity() : d;
  };
  std::stable_sort (
      order.begin(), order.end(), [&] (int a, int b) { return key (a) < key (b); });
  std::vector<std::pair<int, int>> pairs;
  pairs.reserve (n);
  for (const int k : order)
    pairs.emplace_back (original_correspondences[k].index_query,
                        original_correspondences[k].index_match);

  // Normals only when both sides have them (a PointNormal cloud on each side).
  static const std::vector<Eigen::Vector3d> none;
  const bool oriented = !source_normals_.empty() && !target_normals_.empty();
  if (!estimateRigidRANSAC (source_,
                            target_,
                            pairs,
                            settings_,
                            result_,
                            oriented ? source_normals_ : none,
                            oriented ? target_normals_ : none)) {
    // Invalid input (settings, indices, too few pairs) is an error; a consensus that is
    // rejected is a legitimate "no registration" outcome, hence a warning.
    const bool searched = result_.samples > 0;
    if (searched)
      PCL_WARN ("[pcl_mchmm::%s::getRemainingCorrespondences] RANSAC failed: %s; "
                "returning no "
                "correspondences.\n",
                getClassName().c_str(),
                result_.message.c_str());
    else
      PCL_ERROR ("[pcl_mchmm::%s::getRemainingCorrespondences] %s; returning no "
                 "correspondences.\n",
                 getClassName().c_str(),
                 result_.message.c_str());
    return;
  }

  // Back to input positions, ascending (= input order).
  inliers_.reserve (result_.inliers.size());
  for (const int k : result_.inliers)
    inliers_.push_back (order[k]);
  std::sort (inliers_.begin(), inliers_.end());
  result_.inliers.assign (inliers_.begin(), inliers_.end());
  remaining_correspondences.reserve (inliers_.size());
  for (const auto k : inliers_)
    remaining_correspondences.push_back (original_correspondences[k]);
}

} // namespace registration
} // namespace pcl_mchmm
