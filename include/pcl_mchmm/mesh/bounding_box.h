#pragma once

#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

#include <string>

namespace pcl_mchmm {
namespace mesh {

/** \brief Which bounding box a mesh's size "D" (and every length given as a fraction of
 * it, such as d_K = support_ratio x D) is measured on. */
enum class BoundingBoxType {
  /// The box aligned with the coordinate axes (TriangleMesh::boundingBoxDiagonal()),
  /// the paper's "bounding-box diagonal". It changes when the mesh is rotated: TOSCA
  /// cat0's d_K goes from 11.18 to 11.45 under one rotation.
  AxisAligned,
  /// The box aligned with the principal axes of the surface (principalAxesBox()). It
  /// moves with the mesh, so its diagonal is invariant to rotations and translations.
  PrincipalAxes
};

/** \brief "aabb" or "pca". */
const char*
toString (BoundingBoxType type);

/** \brief Parses "aabb" / "pca". \return false (type unchanged) on another name. */
bool
parseBoundingBoxType (const std::string& name, BoundingBoxType& type);

/** \brief An oriented box: the used vertices expressed in the frame (center, axes) lie
 * in [min, max]. */
struct OrientedBox {
  /// Origin of the box frame, mesh units (the area-weighted centroid of the surface).
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  /// Columns: the unit box axes, a right-handed rotation (largest principal moment
  /// first).
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  /// Extent along each axis, relative to center, mesh units.
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();

  /** \brief Length of the main diagonal, mesh units. */
  double
  diagonal () const
  {
    return (max - min).norm();
  }
};

/** \brief The principal-axes (PCA-aligned) bounding box of the mesh.
 *
 * The axes are the eigenvectors (Eigen::SelfAdjointEigenSolver) of the covariance of
 * the *surface*, integrated exactly over the triangles (each face weighted by its
 * area), so that it depends on the shape and not on how densely a part is sampled; the
 * box is then the tightest one in that frame around the vertices used by a face.
 * Rotating or translating the mesh rotates or translates the box with it, so diagonal()
 * is invariant (up to rounding, ~1e-15 relative).
 *
 * When two principal moments coincide (a sphere, a cube, a surface of revolution) the
 * axes within that eigenspace are arbitrary; the diagonal is then still invariant for a
 * sphere-like surface but not for a cube (a unit cube's is sqrt(3) with the axes along
 * its edges, sqrt(5) with two of them along face diagonals). An empty mesh gives a zero
 * box.
 */
OrientedBox
principalAxesBox (const TriangleMesh& mesh);

/** \brief The diagonal of the chosen bounding box of the mesh, mesh units. */
double
boundingBoxDiagonal (const TriangleMesh& mesh, BoundingBoxType type);

} // namespace mesh
} // namespace pcl_mchmm
