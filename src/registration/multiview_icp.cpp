#include <pcl_mchmm/registration/multiview_icp.h>

#include <pcl/common/transforms.h>
#include <pcl/registration/icp.h>
#include <pcl/search/kdtree.h>

#include <Eigen/Geometry>

namespace pcl_mchmm {
namespace registration {

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Tree = pcl::search::KdTree<pcl::PointXYZ>;

double
overlapWithTree (const Cloud& source,
                 const Tree& tree,
                 const Eigen::Matrix4d& motion,
                 double distance)
{
  if (source.empty())
    return 0.0;
  const Eigen::Matrix3f r = motion.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = motion.topRightCorner<3, 1>().cast<float>();
  const float d2 = static_cast<float> (distance * distance);
  pcl::Indices nn (1);
  std::vector<float> sq (1);
  std::size_t close = 0;
  for (const auto& p : source) {
    pcl::PointXYZ q;
    q.getVector3fMap() = r * p.getVector3fMap() + t;
    if (tree.nearestKSearch (q, 1, nn, sq) == 1 && sq[0] < d2)
      ++close;
  }
  return static_cast<double> (close) / static_cast<double> (source.size());
}

/// The gate schedule against a prepared target tree.
bool
runSchedule (const Cloud::ConstPtr& source,
             const Cloud::ConstPtr& target,
             const Tree::Ptr& tree,
             const Eigen::Matrix4d& initial,
             const ICPRefinementSettings& settings,
             Eigen::Matrix4d& refined,
             double* overlap)
{
  refined = initial;
  if (overlap)
    *overlap = 0.0;
  if (!source || !target || source->empty() || target->empty() ||
      settings.gates.empty())
    return false;
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  icp.setInputSource (source);
  icp.setInputTarget (target);
  icp.setSearchMethodTarget (tree, true);
  icp.setMaximumIterations (settings.iterations_per_gate);
  icp.setTransformationEpsilon (settings.transformation_epsilon);
  icp.setEuclideanFitnessEpsilon (0.0);
  Cloud aligned;
  Eigen::Matrix4d current = initial;
  bool any = false;
  for (double gate : settings.gates) {
    // Enough overlap at this gate to trust an ICP step? Otherwise keep what we have.
    const double before = overlapWithTree (*source, *tree, current, gate);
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
    *overlap = overlapWithTree (*source, *tree, current, settings.gates.back());
  return any;
}

} // namespace

bool
refinePairICP (const Cloud::ConstPtr& source,
               const Cloud::ConstPtr& target,
               const Eigen::Matrix4d& initial,
               const ICPRefinementSettings& settings,
               Eigen::Matrix4d& refined,
               double* overlap)
{
  refined = initial;
  if (!source || !target || source->empty() || target->empty())
    return false;
  Tree::Ptr tree (new Tree);
  tree->setInputCloud (target);
  return runSchedule (source, target, tree, initial, settings, refined, overlap);
}

bool
refineJointICP (const std::vector<Cloud::ConstPtr>& sources,
                const std::vector<Cloud::ConstPtr>& targets,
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
  for (int sweep = 0; sweep < settings.joint_sweeps; ++sweep) {
    for (std::size_t v = 0; v < n; ++v) {
      if (!active[v] || static_cast<int> (v) == reference || !sources[v] ||
          sources[v]->empty())
        continue;
      // Union of the other views in the common frame.
      Cloud::Ptr others (new Cloud);
      for (std::size_t w = 0; w < n; ++w) {
        if (w == v || !active[w] || !targets[w])
          continue;
        Cloud moved;
        pcl::transformPointCloud (*targets[w], moved, poses[w].cast<float>());
        *others += moved;
      }
      if (others->empty())
        continue;
      Tree::Ptr tree (new Tree);
      tree->setInputCloud (others);
      Eigen::Matrix4d refined;
      if (runSchedule (sources[v], others, tree, poses[v], settings, refined, nullptr))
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
  Tree tree;
  tree.setInputCloud (target);
  return overlapWithTree (*source, tree, target_from_source, distance);
}

} // namespace registration
} // namespace pcl_mchmm
