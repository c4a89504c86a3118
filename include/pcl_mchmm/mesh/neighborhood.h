#pragma once

#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <vector>

namespace pcl_mchmm {
namespace mesh {

/** \brief Connected Euclidean balls on a mesh: the vertices reached from a seed by a
 * breadth-first walk over edges that never leaves the ball ||x - seed|| <= radius.
 *
 * Unlike a k-d tree ball it does not bleed across nearby but separate surface parts
 * (fingers, clutter, the two sides of a thin shell). Reusable scratch buffers make
 * repeated queries allocation-free; one instance per thread.
 */
class EuclideanBallCollector {
public:
  explicit EuclideanBallCollector (const TriangleMesh& mesh);

  /** \brief Fills `out` with the ball's vertices (the seed first, then in breadth-first
   * order) and returns its size. `squared_distances` (optional) receives ||x - seed||^2
   * aligned with `out`. */
  int
  collect (int seed,
           double radius,
           std::vector<int>& out,
           std::vector<double>* squared_distances = nullptr);

private:
  const TriangleMesh* mesh_;
  std::vector<unsigned>
      stamp_; ///< visit marks; a query increments the epoch instead of clearing
  unsigned epoch_ = 0;
};

/** \brief Unit normals of `vertices`: the mean of the mesh's vertex normals over each
 * vertex's connected Euclidean ball of `radius` (mesh units).
 *
 * A single vertex normal of a range scan is tilted by its pixel noise; the ball mean is
 * what comparisons of normals between views need (e.g. the keypoint normals of
 * RigidRANSACSettings::normal_lever). Out-of-range vertices and balls whose normals
 * cancel give NaN normals. */
std::vector<Eigen::Vector3d>
smoothedVertexNormals (const TriangleMesh& mesh,
                       const std::vector<int>& vertices,
                       double radius);

} // namespace mesh
} // namespace pcl_mchmm
