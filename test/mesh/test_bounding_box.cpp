// The principal-axes bounding box (mesh/bounding_box.h): it equals the axis-aligned box
// on an axis-aligned box, and its diagonal is the same for every rigid motion of a
// mesh.
#include <pcl_mchmm/mesh/bounding_box.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>

namespace {

using pcl_mchmm::mesh::BoundingBoxType;
using pcl_mchmm::mesh::TriangleMesh;

/// The closed surface of the box [0, a] x [0, b] x [0, c] moved by `offset`, two
/// triangles per side.
TriangleMesh
boxMesh (double a, double b, double c, const Eigen::Vector3d& offset)
{
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < 8; ++i)
    v.push_back (offset + Eigen::Vector3d (
                              (i & 1) ? a : 0.0, (i & 2) ? b : 0.0, (i & 4) ? c : 0.0));
  const std::vector<Eigen::Vector3i> f = {{0, 2, 1},
                                          {1, 2, 3},
                                          {4, 5, 6},
                                          {5, 7, 6},
                                          {0, 1, 4},
                                          {1, 5, 4},
                                          {2, 6, 3},
                                          {3, 6, 7},
                                          {0, 4, 2},
                                          {2, 4, 6},
                                          {1, 3, 5},
                                          {3, 7, 5}};
  TriangleMesh mesh;
  EXPECT_TRUE (mesh.build (std::move (v), f));
  return mesh;
}

/// A seeded uniformly random rotation (normalised Gaussian quaternion).
Eigen::Matrix3d
randomRotation (std::mt19937_64& rng)
{
  std::normal_distribution<double> n;
  Eigen::Quaterniond q (n (rng), n (rng), n (rng), n (rng));
  return q.normalized().toRotationMatrix();
}

TriangleMesh
transformed (const TriangleMesh& mesh,
             const Eigen::Matrix3d& rotation,
             const Eigen::Vector3d& translation)
{
  std::vector<Eigen::Vector3d> v = mesh.vertices();
  for (auto& p : v)
    p = rotation * p + translation;
  TriangleMesh out;
  EXPECT_TRUE (out.build (std::move (v), mesh.faces()));
  return out;
}

TEST (BoundingBox, PrincipalAxesBoxOfAnAxisAlignedBoxIsItsAxisAlignedBox)
{
  // Sides 3, 2, 1: distinct principal moments, so the axes are defined.
  const TriangleMesh mesh = boxMesh (3.0, 2.0, 1.0, Eigen::Vector3d (10.0, -5.0, 2.0));
  const auto box = pcl_mchmm::mesh::principalAxesBox (mesh);
  EXPECT_NEAR (box.diagonal(), std::sqrt (14.0), 1e-12);
  EXPECT_NEAR (box.diagonal(), mesh.boundingBoxDiagonal(), 1e-12);
  EXPECT_NEAR (
      pcl_mchmm::mesh::boundingBoxDiagonal (mesh, BoundingBoxType::PrincipalAxes),
      pcl_mchmm::mesh::boundingBoxDiagonal (mesh, BoundingBoxType::AxisAligned),
      1e-12);
  // Largest moment first: the axes are x, y, z (up to sign), the extents 3, 2, 1.
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR (std::abs (box.axes (k, k)), 1.0, 1e-12) << "axis " << k;
    EXPECT_NEAR (box.max (k) - box.min (k), 3.0 - k, 1e-12);
  }
  EXPECT_NEAR (box.axes.determinant(), 1.0, 1e-12);
  // The centre is the surface centroid, the box's centre.
  EXPECT_LT ((box.center - Eigen::Vector3d (11.5, -4.0, 2.5)).norm(), 1e-12);
}

TEST (BoundingBox, PrincipalAxesDiagonalIsInvariantToRigidMotion)
{
  // An elongated, bumpy closed surface (no symmetry, so the axes are defined).
  TriangleMesh base = pcl_mchmm::mesh::makeBumpySphere (1.0, 3, 6, 0.2, 7);
  std::vector<Eigen::Vector3d> v = base.vertices();
  for (auto& p : v)
    p = p.cwiseProduct (Eigen::Vector3d (2.9, 1.7, 1.0));
  TriangleMesh mesh;
  ASSERT_TRUE (mesh.build (std::move (v), base.faces()));
  const double pca = pcl_mchmm::mesh::principalAxesBox (mesh).diagonal();
  ASSERT_GT (pca, 0.0);
  std::mt19937_64 rng (20);
  double aabb_spread = 0.0;
  for (int trial = 0; trial < 8; ++trial) {
    const Eigen::Matrix3d r = randomRotation (rng);
    const TriangleMesh moved = transformed (mesh, r, Eigen::Vector3d (3.0, -1.0, 0.5));
    EXPECT_NEAR (pcl_mchmm::mesh::principalAxesBox (moved).diagonal() / pca, 1.0, 1e-9)
        << "rotation " << trial;
    aabb_spread = std::max (
        aabb_spread,
        std::abs (moved.boundingBoxDiagonal() / mesh.boundingBoxDiagonal() - 1.0));
  }
  // The axis-aligned box is not invariant, which is why d_K does not use it by default.
  EXPECT_GT (aabb_spread, 0.02);
}

TEST (BoundingBox, AreaWeightingIgnoresSamplingDensity)
{
  // A 4 x 1 plane: refining the triangulation (unevenly, by jitter) leaves the
  // surface's moments, hence the axes and the diagonal sqrt(17), unchanged.
  for (const double jitter : {0.0, 0.3}) {
    TriangleMesh plane = pcl_mchmm::mesh::makeGridPlane (1.0, 16, jitter, 3);
    std::vector<Eigen::Vector3d> v = plane.vertices();
    for (auto& p : v)
      p.x() *= 2.0, p.y() *= 0.5;
    TriangleMesh mesh;
    ASSERT_TRUE (mesh.build (std::move (v), plane.faces()));
    const auto box = pcl_mchmm::mesh::principalAxesBox (mesh);
    EXPECT_NEAR (box.diagonal(), std::sqrt (17.0), 1e-9) << "jitter " << jitter;
    EXPECT_NEAR (std::abs (box.axes (0, 0)), 1.0, 1e-9);
  }
}

TEST (BoundingBox, EmptyMeshAndNames)
{
  EXPECT_EQ (pcl_mchmm::mesh::principalAxesBox (TriangleMesh()).diagonal(), 0.0);
  BoundingBoxType type = BoundingBoxType::PrincipalAxes;
  EXPECT_TRUE (pcl_mchmm::mesh::parseBoundingBoxType ("aabb", type));
  EXPECT_EQ (type, BoundingBoxType::AxisAligned);
  EXPECT_TRUE (pcl_mchmm::mesh::parseBoundingBoxType ("pca", type));
  EXPECT_EQ (type, BoundingBoxType::PrincipalAxes);
  EXPECT_FALSE (pcl_mchmm::mesh::parseBoundingBoxType ("obb", type));
  EXPECT_EQ (type, BoundingBoxType::PrincipalAxes);
  EXPECT_STREQ (pcl_mchmm::mesh::toString (BoundingBoxType::AxisAligned), "aabb");
}

} // namespace
