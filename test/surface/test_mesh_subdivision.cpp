// Tests of surface::subdivideLongEdges against the geometry it must keep: the split
// mesh has no edge over the limit, the same area and boundary, vertices on the input
// triangles, the input's winding (no "outward" re-orientation), and a watertight input
// stays watertight (no T-junction cracks).
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/surface/mesh_subdivision.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace pcl_mchmm;

namespace {

double
longestEdge (const mesh::TriangleMesh& m)
{
  double longest = 0.0;
  for (int e = 0; e < m.numEdges(); ++e)
    longest = std::max (
        longest, (m.vertex (m.edges()[e][0]) - m.vertex (m.edges()[e][1])).norm());
  return longest;
}

double
boundaryLength (const mesh::TriangleMesh& m)
{
  double length = 0.0;
  for (int e = 0; e < m.numEdges(); ++e)
    if (m.isBoundaryEdge (e))
      length += (m.vertex (m.edges()[e][0]) - m.vertex (m.edges()[e][1])).norm();
  return length;
}

/// Distance from p to triangle f of m (brute-force closest point on the triangle).
double
distanceToFace (const mesh::TriangleMesh& m, int f, const Eigen::Vector3d& p)
{
  const Eigen::Vector3d a = m.vertex (m.face (f)[0]), b = m.vertex (m.face (f)[1]),
                        c = m.vertex (m.face (f)[2]);
  const Eigen::Vector3d n = (b - a).cross (c - a).normalized();
  const Eigen::Vector3d q = p - n.dot (p - a) * n;
  // Inside test by the signs of the sub-triangle normals.
  const bool inside = (b - a).cross (q - a).dot (n) >= -1e-12 &&
                      (c - b).cross (q - b).dot (n) >= -1e-12 &&
                      (a - c).cross (q - c).dot (n) >= -1e-12;
  if (inside)
    return (p - q).norm();
  auto segment = [&] (const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
    const double t = std::clamp ((p - u).dot (v - u) / (v - u).squaredNorm(), 0.0, 1.0);
    return (p - (u + t * (v - u))).norm();
  };
  return std::min ({segment (a, b), segment (b, c), segment (c, a)});
}

/// Every face of `fine` lies in some face of `coarse` and has its winding.
void
expectOnInputSurface (const mesh::TriangleMesh& coarse, const mesh::TriangleMesh& fine)
{
  for (int f = 0; f < fine.numFaces(); ++f) {
    const Eigen::Vector3d c =
        (fine.vertex (fine.face (f)[0]) + fine.vertex (fine.face (f)[1]) +
         fine.vertex (fine.face (f)[2])) /
        3.0;
    int best = -1;
    double best_d = 1e300;
    for (int g = 0; g < coarse.numFaces(); ++g) {
      const double d = distanceToFace (coarse, g, c);
      if (d < best_d) {
        best_d = d;
        best = g;
      }
    }
    ASSERT_LT (best_d, 1e-9) << "face " << f;
    EXPECT_GT (fine.faceNormals()[f].dot (coarse.faceNormals()[best]), 1.0 - 1e-9)
        << "face " << f;
  }
}

} // namespace

TEST (SubdivideLongEdges, OpenGridKeepsAreaBoundaryAndItsSensorFacingWinding)
{
  // A 2 x 2-cell plane at z = 5 (edges 10 and 14.1), its faces turned towards -z (to a
  // sensor at the origin): built without re-orientation, it must stay that way.
  const mesh::TriangleMesh grid = mesh::makeGridPlane (10.0, 2);
  std::vector<Eigen::Vector3d> v = grid.vertices();
  for (auto& p : v)
    p.z() = 5.0;
  std::vector<Eigen::Vector3i> t = grid.faces();
  for (auto& f : t)
    std::swap (f[1], f[2]);
  mesh::MeshBuildSettings keep;
  keep.orient_consistently = false;
  keep.orient_outward = false;
  mesh::TriangleMesh coarse;
  ASSERT_TRUE (coarse.build (v, t, keep));
  ASSERT_LT (coarse.faceNormals()[0].z(), -0.999);

  mesh::TriangleMesh fine;
  std::string error;
  ASSERT_TRUE (surface::subdivideLongEdges (coarse, 1.0, fine, &error)) << error;
  EXPECT_LE (longestEdge (fine), 1.0 + 1e-12);
  // No triangle with unit edges is larger than the equilateral one.
  EXPECT_GE (fine.numFaces(), static_cast<int> (400.0 / (std::sqrt (3.0) / 4.0)));
  EXPECT_NEAR (fine.totalArea(), coarse.totalArea(), 1e-9 * coarse.totalArea());
  EXPECT_NEAR (boundaryLength (fine), 80.0, 1e-9);
  EXPECT_EQ (fine.diagnostics().non_manifold_edges, 0u);
  for (const auto& n : fine.faceNormals())
    EXPECT_LT (n.z(), -1.0 + 1e-12);
  expectOnInputSurface (coarse, fine);
}

TEST (SubdivideLongEdges, ClosedMeshStaysWatertight)
{
  const mesh::TriangleMesh coarse = mesh::makeIcosphere (10.0, 1); // edges ~6.2
  mesh::TriangleMesh fine;
  std::string error;
  ASSERT_TRUE (surface::subdivideLongEdges (coarse, 1.5, fine, &error)) << error;
  EXPECT_LE (longestEdge (fine), 1.5 + 1e-12);
  EXPECT_EQ (fine.diagnostics().boundary_edges, 0u);
  EXPECT_EQ (fine.diagnostics().non_manifold_edges, 0u);
  // Euler characteristic of a sphere.
  EXPECT_EQ (fine.numVertices() - fine.numEdges() + fine.numFaces(), 2);
  EXPECT_NEAR (fine.totalArea(), coarse.totalArea(), 1e-9 * coarse.totalArea());
  EXPECT_NEAR (fine.boundingBoxDiagonal(), coarse.boundingBoxDiagonal(), 1e-12);
  expectOnInputSurface (coarse, fine);
}

TEST (SubdivideLongEdges, ShortEdgesAreLeftAlone)
{
  const mesh::TriangleMesh coarse = mesh::makeIcosphere (1.0, 2);
  mesh::TriangleMesh fine;
  ASSERT_TRUE (surface::subdivideLongEdges (coarse, 2.0 * longestEdge (coarse), fine));
  ASSERT_EQ (fine.numVertices(), coarse.numVertices());
  ASSERT_EQ (fine.numFaces(), coarse.numFaces());
  for (int v = 0; v < coarse.numVertices(); ++v)
    EXPECT_EQ (fine.vertex (v), coarse.vertex (v));
}

TEST (SubdivideLongEdges, BadInputFailsWithAMessageAndLeavesTheOutput)
{
  const mesh::TriangleMesh sphere = mesh::makeIcosphere (1.0, 0);
  mesh::TriangleMesh out = sphere;
  std::string error;
  EXPECT_FALSE (surface::subdivideLongEdges (mesh::TriangleMesh(), 1.0, out, &error));
  EXPECT_NE (error.find ("subdivideLongEdges"), std::string::npos);
  for (double bad :
       {0.0, -1.0, std::nan (""), std::numeric_limits<double>::infinity()}) {
    error.clear();
    EXPECT_FALSE (surface::subdivideLongEdges (sphere, bad, out, &error));
    EXPECT_NE (error.find ("max_edge_length"), std::string::npos);
  }
  EXPECT_EQ (out.numFaces(), sphere.numFaces());
}
