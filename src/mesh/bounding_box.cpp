#include <pcl_mchmm/mesh/bounding_box.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <limits>
#include <vector>

namespace pcl_mchmm {
namespace mesh {

const char*
toString (BoundingBoxType type)
{
  return type == BoundingBoxType::AxisAligned ? "aabb" : "pca";
}

bool
parseBoundingBoxType (const std::string& name, BoundingBoxType& type)
{
  if (name == "aabb")
    type = BoundingBoxType::AxisAligned;
  else if (name == "pca")
    type = BoundingBoxType::PrincipalAxes;
  else
    return false;
  return true;
}

OrientedBox
principalAxesBox (const TriangleMesh& mesh)
{
  OrientedBox box;
  if (mesh.empty() || mesh.numFaces() == 0)
    return box;
  // Area-weighted first and second moments of the surface, exact per triangle:
  // int_T x dA = A c and int_T x x^T dA = A / 12 (sum_i v_i v_i^T + 9 c c^T), c the
  // centroid. Per-vertex sums would let a densely scanned patch tilt the axes.
  // Moments are taken about a vertex of the mesh, so that far-off coordinates do not
  // cost precision in the covariance.
  const Eigen::Vector3d origin = mesh.vertex (mesh.face (0)[0]);
  double area = 0.0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  std::vector<char> used (mesh.numVertices(), 0);
  for (int f = 0; f < mesh.numFaces(); ++f) {
    const auto& face = mesh.face (f);
    const Eigen::Vector3d a = mesh.vertex (face[0]) - origin,
                          b = mesh.vertex (face[1]) - origin,
                          c = mesh.vertex (face[2]) - origin;
    used[face[0]] = used[face[1]] = used[face[2]] = 1;
    const double face_area = 0.5 * (b - a).cross (c - a).norm();
    const Eigen::Vector3d centroid = (a + b + c) / 3.0;
    area += face_area;
    first += face_area * centroid;
    second += face_area / 12.0 *
              (a * a.transpose() + b * b.transpose() + c * c.transpose() +
               9.0 * centroid * centroid.transpose());
  }
  if (!(area > 0.0))
    return box;
  const Eigen::Vector3d mean = first / area;
  const Eigen::Matrix3d covariance = second / area - mean * mean.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver (covariance);
  // Eigen sorts the eigenvalues increasingly; the largest moment comes first here.
  Eigen::Matrix3d axes;
  axes.col (0) = solver.eigenvectors().col (2);
  axes.col (1) = solver.eigenvectors().col (1);
  axes.col (2) = axes.col (0).cross (axes.col (1)).normalized();
  box.center = origin + mean;
  box.axes = axes;
  box.min.setConstant (std::numeric_limits<double>::infinity());
  box.max.setConstant (-std::numeric_limits<double>::infinity());
  for (int v = 0; v < mesh.numVertices(); ++v) {
    if (!used[v])
      continue;
    const Eigen::Vector3d local = axes.transpose() * (mesh.vertex (v) - box.center);
    box.min = box.min.cwiseMin (local);
    box.max = box.max.cwiseMax (local);
  }
  return box;
}

double
boundingBoxDiagonal (const TriangleMesh& mesh, BoundingBoxType type)
{
  return type == BoundingBoxType::AxisAligned ? mesh.boundingBoxDiagonal()
                                              : principalAxesBox (mesh).diagonal();
}

} // namespace mesh
} // namespace pcl_mchmm
