#pragma once
// Rigid motions for the registration tests.

#include <pcl_mchmm/mesh/stanford_conf.h>

#include <Eigen/Geometry>

namespace pcl_mchmm {
namespace test {

/// Rotation by `angle` (radians) about `axis`, then translation by `t`.
inline Eigen::Matrix4d
rigid (double angle, const Eigen::Vector3d& axis, const Eigen::Vector3d& t)
{
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd (angle, axis.normalized()).toRotationMatrix();
  m.topRightCorner<3, 1>() = t;
  return m;
}

/// Angle between the rotations of two poses, degrees.
inline double
rotationError (const Eigen::Matrix4d& a, const Eigen::Matrix4d& b)
{
  return mesh::rotationErrorDegrees (a.topLeftCorner<3, 3>(), b.topLeftCorner<3, 3>());
}

} // namespace test
} // namespace pcl_mchmm
