#include <pcl_mchmm/mesh/neighborhood.h>

#include <algorithm>
#include <limits>

namespace pcl_mchmm {
namespace mesh {

EuclideanBallCollector::EuclideanBallCollector (const TriangleMesh& mesh)
: mesh_ (&mesh), stamp_ (mesh.numVertices(), 0u)
{}

int
EuclideanBallCollector::collect (int seed,
                                 double radius,
                                 std::vector<int>& out,
                                 std::vector<double>* squared_distances)
{
  out.clear();
  if (squared_distances != nullptr)
    squared_distances->clear();
  if (seed < 0 || seed >= mesh_->numVertices())
    return 0;
  if (++epoch_ == 0) { // wrapped: reset the marks once every 2^32 queries
    std::fill (stamp_.begin(), stamp_.end(), 0u);
    epoch_ = 1;
  }
  const double r2 = radius * radius;
  const Eigen::Vector3d& c = mesh_->vertex (seed);
  const CSRAdjacency& adj = mesh_->vertexNeighbors();
  stamp_[seed] = epoch_;
  out.push_back (seed);
  if (squared_distances != nullptr)
    squared_distances->push_back (0.0);
  for (std::size_t q = 0; q < out.size(); ++q) {
    const int v = out[q];
    for (const int* w = adj.begin (v); w != adj.end (v); ++w) {
      if (stamp_[*w] == epoch_)
        continue;
      stamp_[*w] = epoch_;
      const double d2 = (mesh_->vertex (*w) - c).squaredNorm();
      if (d2 > r2)
        continue;
      out.push_back (*w);
      if (squared_distances != nullptr)
        squared_distances->push_back (d2);
    }
  }
  return static_cast<int> (out.size());
}

std::vector<Eigen::Vector3d>
smoothedVertexNormals (const TriangleMesh& mesh,
                       const std::vector<int>& vertices,
                       double radius)
{
  const Eigen::Vector3d nan =
      Eigen::Vector3d::Constant (std::numeric_limits<double>::quiet_NaN());
  std::vector<Eigen::Vector3d> out (vertices.size(), nan);
  EuclideanBallCollector collector (mesh);
  std::vector<int> ball;
  const auto& normals = mesh.vertexNormals();
  for (std::size_t k = 0; k < vertices.size(); ++k) {
    if (collector.collect (vertices[k], radius, ball) == 0)
      continue;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const int v : ball)
      sum += normals[v];
    if (sum.norm() > 1e-12)
      out[k] = sum.normalized();
  }
  return out;
}

} // namespace mesh
} // namespace pcl_mchmm
