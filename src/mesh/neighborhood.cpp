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
  const std::vector<Eigen::Vector3d>& vertices = mesh_->vertices();
  const Eigen::Vector3d c = vertices[seed];
  const CSRAdjacency& adj = mesh_->vertexNeighbors();
  stamp_[seed] = epoch_;
  // Whether a neighbour is new and inside is a coin flip to the branch predictor, so
  // the walk is branch-free: every neighbour is written after the last entry, and the
  // lists grow by one only when it is new and inside (the order of a walk with
  // branches; 10-15% faster on david0's quadric balls, bench_geometry).
  std::size_t size = 1;
  const auto reserve = [&] (std::size_t n) {
    if (out.size() >= n)
      return;
    n = std::max (n, 2 * out.size());
    out.resize (n);
    if (squared_distances != nullptr)
      squared_distances->resize (n);
  };
  reserve (1);
  out[0] = seed;
  if (squared_distances != nullptr)
    (*squared_distances)[0] = 0.0;
  for (std::size_t q = 0; q < size; ++q) {
    const int* first = adj.begin (out[q]);
    const int* last = adj.end (out[q]);
    reserve (size + static_cast<std::size_t> (last - first));
    for (const int* w = first; w != last; ++w) {
      const double d2 = (vertices[*w] - c).squaredNorm();
      const bool take = (stamp_[*w] != epoch_) & (d2 <= r2);
      stamp_[*w] = epoch_;
      out[size] = *w;
      if (squared_distances != nullptr)
        (*squared_distances)[size] = d2;
      size += take;
    }
  }
  out.resize (size);
  if (squared_distances != nullptr)
    squared_distances->resize (size);
  return static_cast<int> (size);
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
