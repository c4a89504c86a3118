#include <pcl_mchmm/mesh/smoothing.h>

#include <algorithm>
#include <cmath>

namespace pcl_mchmm {
namespace mesh {

bool
smoothTaubin (const TriangleMesh& mesh,
              const TaubinSettings& settings,
              TriangleMesh& out,
              std::string* error,
              int* iterations_done)
{
  auto fail = [&] (const std::string& message) {
    if (error != nullptr)
      *error = "smoothTaubin: " + message;
    return false;
  };
  if (mesh.empty())
    return fail ("the mesh is empty");
  if (settings.iterations < 0 || !(settings.lambda > 0.0 && settings.lambda < 1.0) ||
      !(settings.mu < -settings.lambda && settings.mu > -1.0) ||
      !(settings.target_length >= 0.0) || !std::isfinite (settings.target_length))
    return fail ("need iterations >= 0, 0 < lambda < 1, -1 < mu < -lambda and a finite "
                 "target_length >= 0");
  const int nv = mesh.numVertices();
  const int threads = std::max (1, settings.num_threads);
  const CSRAdjacency& neighbors = mesh.vertexNeighbors();
  // Neighbours each vertex averages over: every edge neighbour for an interior vertex,
  // the border-edge neighbours for a border vertex (a manifold border vertex has two;
  // other counts leave the vertex fixed).
  std::vector<int> offsets (nv + 1, 0), targets;
  targets.reserve (neighbors.data.size());
  for (int v = 0; v < nv; ++v) {
    const bool border = mesh.isBoundaryVertex (v);
    const std::size_t first = targets.size();
    for (const int* it = neighbors.begin (v); it != neighbors.end (v); ++it) {
      const int u = *it;
      if (!border || mesh.isBoundaryEdge (mesh.findEdge (v, u)))
        targets.push_back (u);
    }
    if (border && targets.size() - first != 2)
      targets.resize (first);
    offsets[v + 1] = static_cast<int> (targets.size());
  }
  std::vector<Eigen::Vector3d> p = mesh.vertices(), next (nv);
  auto meanEdge = [&] () {
    double sum = 0.0;
    for (const auto& e : mesh.edges())
      sum += (p[e[0]] - p[e[1]]).norm();
    return mesh.edges().empty() ? 0.0 : sum / mesh.edges().size();
  };
  int done = 0;
  for (int it = 0; it < 2 * settings.iterations; ++it) {
    if (it % 2 == 0) {
      const double reach = std::sqrt (static_cast<double> (done)) * meanEdge();
      if (settings.target_length > 0.0 && reach >= settings.target_length)
        break;
      ++done;
    }
    const double step = it % 2 == 0 ? settings.lambda : settings.mu;
    // Each step reads only the previous positions, so the result is the same for any
    // thread count.
#pragma omp parallel for schedule(static) num_threads(threads)
    for (int v = 0; v < nv; ++v) {
      const int n = offsets[v + 1] - offsets[v];
      if (n == 0) {
        next[v] = p[v];
        continue;
      }
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (int k = offsets[v]; k < offsets[v + 1]; ++k)
        mean += p[targets[k]];
      next[v] = p[v] + step * (mean / n - p[v]);
    }
    p.swap (next);
  }
  // Same faces and connectivity: only the geometry is recomputed.
  TriangleMesh smoothed = mesh;
  std::string why;
  if (!smoothed.setVertexPositions (std::move (p), &why))
    return fail (why);
  out = std::move (smoothed);
  if (iterations_done != nullptr)
    *iterations_done = done;
  return true;
}

} // namespace mesh
} // namespace pcl_mchmm
