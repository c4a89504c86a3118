#include <pcl_mchmm/registration/multiview_icp.h>
#include <pcl_mchmm/search/serial_kdtree.h>

#include <pcl/common/transforms.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/transformation_estimation_point_to_plane_lls.h>

#include <Eigen/Geometry>

#include <cmath>

namespace pcl_mchmm {
namespace registration {

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using PointT = ICPTarget::PointT;
using CloudN = pcl::PointCloud<PointT>;

/// The source as the ICP's point type (its normals are not used: zero).
CloudN::Ptr
withZeroNormals (const Cloud& in)
{
  CloudN::Ptr out (new CloudN);
  out->resize (in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    (*out)[i].getVector3fMap() = in[i].getVector3fMap();
    (*out)[i].getNormalVector3fMap().setZero();
  }
  return out;
}

double
overlapWithTree (const CloudN& source,
                 const ICPTarget& target,
                 const Eigen::Matrix4d& motion,
                 double distance)
{
  if (source.empty() || target.empty())
    return 0.0;
  const Eigen::Matrix3f r = motion.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = motion.topRightCorner<3, 1>().cast<float>();
  const float d2 = static_cast<float> (distance * distance);
  pcl::Indices nn (1);
  std::vector<float> sq (1);
  std::size_t close = 0;
  for (const auto& p : source) {
    PointT q;
    q.getVector3fMap() = r * p.getVector3fMap() + t;
    if (target.tree()->nearestKSearch (q, 1, nn, sq) == 1 && sq[0] < d2)
      ++close;
  }
  return static_cast<double> (close) / static_cast<double> (source.size());
}

/// The gate schedule against a prepared target.
bool
runSchedule (const CloudN::ConstPtr& source,
             const ICPTarget& target,
             const Eigen::Matrix4d& initial,
             const ICPRefinementSettings& settings,
             Eigen::Matrix4d& refined,
             double* overlap)
{
  refined = initial;
  if (overlap)
    *overlap = 0.0;
  if (!source || source->empty() || target.empty() || settings.gates.empty())
    return false;
  pcl::IterativeClosestPoint<PointT, PointT> icp;
  if (settings.point_to_plane && target.hasNormals())
    icp.setTransformationEstimation (
        pcl::make_shared<
            pcl::registration::TransformationEstimationPointToPlaneLLS<PointT,
                                                                       PointT>>());
  icp.setInputSource (source);
  icp.setInputTarget (target.cloud());
  icp.setSearchMethodTarget (target.tree(), true);
  icp.setMaximumIterations (settings.iterations_per_gate);
  icp.setTransformationEpsilon (settings.transformation_epsilon);
  icp.setEuclideanFitnessEpsilon (0.0);
  CloudN aligned;
  Eigen::Matrix4d current = initial;
  bool any = false;
  for (double gate : settings.gates) {
    // Enough overlap at this gate to trust an ICP step? Otherwise keep what we have.
    const double before = overlapWithTree (*source, target, current, gate);
    if (before < settings.min_overlap_fraction)
      break;
    icp.setMaxCorrespondenceDistance (gate);
    icp.align (aligned, current.cast<float>());
    Eigen::Matrix4d next = icp.getFinalTransformation().cast<double>();
    if (!next.allFinite())
      break;
    // ICP runs in float: re-orthonormalise, or rotation errors below ~0.05 deg read as
    // 0.
    next.topLeftCorner<3, 3>() =
        Eigen::Quaterniond (Eigen::Matrix3d (next.topLeftCorner<3, 3>()))
            .normalized()
            .toRotationMatrix();
    current = next;
    any = true;
  }
  refined = current;
  if (overlap)
    *overlap = overlapWithTree (*source, target, current, settings.gates.back());
  return any;
}

} // namespace

ICPTarget::ICPTarget (const Cloud::ConstPtr& points,
                      const pcl::PointCloud<pcl::Normal>::ConstPtr& normals)
{
  CloudN::Ptr cloud (new CloudN);
  if (points) {
    cloud->resize (points->size());
    has_normals_ = normals && normals->size() == points->size();
    for (std::size_t i = 0; i < points->size(); ++i) {
      PointT& p = (*cloud)[i];
      p.getVector3fMap() = (*points)[i].getVector3fMap();
      p.getNormalVector3fMap().setZero();
      if (!has_normals_)
        continue;
      const Eigen::Vector3f n = (*normals)[i].getNormalVector3fMap();
      // A zero or NaN normal would make the point-to-plane system singular or NaN.
      if (!n.allFinite() || !(n.squaredNorm() > 0.25f))
        has_normals_ = false;
      else
        p.getNormalVector3fMap() = n.normalized();
    }
  }
  cloud_ = cloud;
  buildTree();
}

ICPTarget::ICPTarget (const CloudN::ConstPtr& points, bool has_normals)
: cloud_ (points ? points : CloudN::ConstPtr (new CloudN)), has_normals_ (has_normals)
{
  buildTree();
}

void
ICPTarget::buildTree()
{
  tree_.reset (new search::SerialKdTree<PointT>);
  if (!cloud_->empty())
    tree_->setInputCloud (cloud_);
}

bool
refinePairICP (const Cloud::ConstPtr& source,
               const ICPTarget& target,
               const Eigen::Matrix4d& initial,
               const ICPRefinementSettings& settings,
               Eigen::Matrix4d& refined,
               double* overlap)
{
  refined = initial;
  if (overlap)
    *overlap = 0.0;
  if (!source || source->empty() || target.empty())
    return false;
  return runSchedule (
      withZeroNormals (*source), target, initial, settings, refined, overlap);
}

bool
refinePairICP (const Cloud::ConstPtr& source,
               const Cloud::ConstPtr& target,
               const Eigen::Matrix4d& initial,
               const ICPRefinementSettings& settings,
               Eigen::Matrix4d& refined,
               double* overlap)
{
  return refinePairICP (
      source, ICPTarget (target), initial, settings, refined, overlap);
}

bool
refineJointICP (const std::vector<Cloud::ConstPtr>& sources,
                const std::vector<ICPTarget::ConstPtr>& targets,
                const std::vector<bool>& active,
                int reference,
                const ICPRefinementSettings& settings,
                std::vector<Eigen::Matrix4d>& poses,
                std::string* error)
{
  const std::size_t n = poses.size();
  if (sources.size() != n || targets.size() != n || active.size() != n) {
    if (error)
      *error = "joint ICP: sources, targets, active flags and poses must have one "
               "entry per view";
    return false;
  }
  bool all_normals = true;
  for (std::size_t v = 0; v < n; ++v) {
    if (!targets[v]) {
      if (error)
        *error = "joint ICP: target " + std::to_string (v) + " is null";
      return false;
    }
    if (active[v] && !targets[v]->empty())
      all_normals = all_normals && targets[v]->hasNormals();
  }
  std::vector<CloudN::Ptr> moving (n);
  for (std::size_t v = 0; v < n; ++v)
    if (sources[v])
      moving[v] = withZeroNormals (*sources[v]);
  for (int sweep = 0; sweep < settings.joint_sweeps; ++sweep) {
    for (std::size_t v = 0; v < n; ++v) {
      if (!active[v] || static_cast<int> (v) == reference || !moving[v] ||
          moving[v]->empty())
        continue;
      // Union of the other views in the common frame (normals rotated with them).
      CloudN::Ptr others (new CloudN);
      for (std::size_t w = 0; w < n; ++w) {
        if (w == v || !active[w])
          continue;
        CloudN moved;
        pcl::transformPointCloudWithNormals (
            *targets[w]->cloud(), moved, poses[w].cast<float>());
        *others += moved;
      }
      if (others->empty())
        continue;
      const ICPTarget union_target (others, all_normals);
      Eigen::Matrix4d refined;
      if (runSchedule (moving[v], union_target, poses[v], settings, refined, nullptr))
        poses[v] = refined;
    }
  }
  return true;
}

double
overlapFraction (const Cloud::ConstPtr& source,
                 const Cloud::ConstPtr& target,
                 const Eigen::Matrix4d& target_from_source,
                 double distance)
{
  if (!source || !target || source->empty() || target->empty())
    return 0.0;
  return overlapWithTree (
      *withZeroNormals (*source), ICPTarget (target), target_from_source, distance);
}

} // namespace registration
} // namespace pcl_mchmm
