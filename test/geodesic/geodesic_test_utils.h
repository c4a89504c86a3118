#pragma once

// Fixtures shared by the geodesic tests: meshes with holes, mirrored meshes, analytic
// distances.

#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

namespace pcl_mchmm {
namespace geodesic {
namespace test {

/// Builds a mesh keeping the given winding (normals towards +z for planar /
/// height-field inputs).
inline mesh::TriangleMesh
buildKeepingWinding (std::vector<Eigen::Vector3d> v,
                     const std::vector<Eigen::Vector3i>& f)
{
  mesh::TriangleMesh m;
  mesh::MeshBuildSettings settings;
  settings.orient_outward = false;
  m.build (std::move (v), f, settings);
  return m;
}

/// Removes the faces whose centroid lies in the open axis-aligned square [x0,x1] x
/// [y0,y1] (in xy). With bounds on grid lines the hole is exactly that square.
inline mesh::TriangleMesh
punchSquareHole (
    const mesh::TriangleMesh& in, double x0, double x1, double y0, double y1)
{
  std::vector<Eigen::Vector3i> faces;
  for (const auto& f : in.faces()) {
    const Eigen::Vector3d c =
        (in.vertex (f[0]) + in.vertex (f[1]) + in.vertex (f[2])) / 3.0;
    if (c.x() > x0 && c.x() < x1 && c.y() > y0 && c.y() < y1)
      continue;
    faces.push_back (f);
  }
  return buildKeepingWinding (in.vertices(), faces);
}

/// Mirror image x -> -x with flipped winding, so that normals keep pointing to the same
/// side (+z).
inline mesh::TriangleMesh
mirrorX (const mesh::TriangleMesh& in)
{
  std::vector<Eigen::Vector3d> v = in.vertices();
  for (auto& p : v)
    p.x() = -p.x();
  std::vector<Eigen::Vector3i> f = in.faces();
  for (auto& t : f)
    std::swap (t[1], t[2]);
  return buildKeepingWinding (std::move (v), f);
}

/// Index of the vertex closest to p.
inline int
closestVertex (const mesh::TriangleMesh& m, const Eigen::Vector3d& p)
{
  int best = 0;
  for (int v = 1; v < m.numVertices(); ++v)
    if ((m.vertex (v) - p).squaredNorm() < (m.vertex (best) - p).squaredNorm())
      best = v;
  return best;
}

/// True when the segment a-b passes through the open square (x0,x1) x (y0,y1)
/// (Liang-Barsky clipping).
inline bool
segmentCrossesSquare (const Eigen::Vector2d& a,
                      const Eigen::Vector2d& b,
                      double x0,
                      double x1,
                      double y0,
                      double y1)
{
  double t0 = 0.0, t1 = 1.0;
  const Eigen::Vector2d d = b - a;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {a.x() - x0, x1 - a.x(), a.y() - y0, y1 - a.y()};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] <= 0.0)
        return false;
      continue;
    }
    const double r = q[i] / p[i];
    if (p[i] < 0.0)
      t0 = std::max (t0, r);
    else
      t1 = std::min (t1, r);
  }
  // Strictly inside for a positive-length piece, with a margin so that grazing a corner
  // is not a crossing.
  return t1 - t0 > 1e-9;
}

/// Exact shortest path in the plane around a convex square obstacle (visibility graph
/// through its corners).
inline double
distanceAroundSquare (const Eigen::Vector2d& s,
                      const Eigen::Vector2d& t,
                      double x0,
                      double x1,
                      double y0,
                      double y1)
{
  std::array<Eigen::Vector2d, 6> nodes = {s,
                                          t,
                                          Eigen::Vector2d (x0, y0),
                                          Eigen::Vector2d (x1, y0),
                                          Eigen::Vector2d (x1, y1),
                                          Eigen::Vector2d (x0, y1)};
  const double inf = std::numeric_limits<double>::infinity();
  std::array<double, 6> dist;
  dist.fill (inf);
  std::array<bool, 6> done{};
  dist[0] = 0.0;
  for (int it = 0; it < 6; ++it) {
    int u = -1;
    for (int i = 0; i < 6; ++i)
      if (!done[i] && (u < 0 || dist[i] < dist[u]))
        u = i;
    done[u] = true;
    for (int w = 0; w < 6; ++w)
      if (!done[w] && !segmentCrossesSquare (nodes[u], nodes[w], x0, x1, y0, y1))
        dist[w] = std::min (dist[w], dist[u] + (nodes[w] - nodes[u]).norm());
  }
  return dist[1];
}

/// Best circular alignment of two D x T sequences: min over shifts c of max |a(:, t) -
/// b(:, (t + c) % T)| (reverse = true compares with b read backwards: b(:, (c - t) mod
/// T)).
inline double
bestCircularMatch (const Eigen::MatrixXd& a,
                   const Eigen::MatrixXd& b,
                   bool reverse = false,
                   int* shift = nullptr)
{
  const int T = static_cast<int> (a.cols());
  double best = std::numeric_limits<double>::infinity();
  for (int c = 0; c < T; ++c) {
    double worst = 0.0;
    for (int t = 0; t < T && worst < best; ++t) {
      const int u = reverse ? ((c - t) % T + T) % T : (t + c) % T;
      worst = std::max (worst, (a.col (t) - b.col (u)).cwiseAbs().maxCoeff());
    }
    if (worst < best) {
      best = worst;
      if (shift != nullptr)
        *shift = c;
    }
  }
  return best;
}

/// As bestCircularMatch (forward), with a fractional shift: b is linearly interpolated
/// between its samples (equal arc-length samples of the same contour differ by a
/// constant arc-length phase).
inline double
bestFractionalCircularMatch (const Eigen::MatrixXd& a, const Eigen::MatrixXd& b)
{
  const int T = static_cast<int> (a.cols());
  double best = std::numeric_limits<double>::infinity();
  for (int c = 0; c < T; ++c)
    for (int i = 0; i <= 20; ++i) {
      const double alpha = i / 20.0;
      double worst = 0.0;
      for (int t = 0; t < T && worst < best; ++t) {
        const Eigen::VectorXd bi =
            (1.0 - alpha) * b.col ((t + c) % T) + alpha * b.col ((t + c + 1) % T);
        worst = std::max (worst, (a.col (t) - bi).cwiseAbs().maxCoeff());
      }
      best = std::min (best, worst);
    }
  return best;
}

} // namespace test
} // namespace geodesic
} // namespace pcl_mchmm
