#include <pcl_mchmm/mesh/neighborhood.h>
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numeric>

using namespace pcl_mchmm::mesh;

namespace {

std::vector<Eigen::Vector3d>
unitSquare ()
{
  return {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
}

} // namespace

TEST (TriangleMesh, QuadIsTriangulatedWithBoundaryLoop)
{
  TriangleMesh mesh;
  std::string error;
  ASSERT_TRUE (mesh.build (unitSquare(),
                           std::vector<std::vector<int>>{{0, 1, 2, 3}},
                           MeshBuildSettings(),
                           &error))
      << error;
  EXPECT_EQ (mesh.numFaces(), 2);
  EXPECT_EQ (mesh.numEdges(), 5);
  EXPECT_EQ (mesh.diagnostics().triangulated_polygons, 1u);
  EXPECT_EQ (mesh.diagnostics().boundary_edges, 4u);
  ASSERT_EQ (mesh.boundaryLoops().size(), 1u);
  EXPECT_EQ (mesh.boundaryLoops()[0].size(), 4u);
  EXPECT_NEAR (mesh.totalArea(), 1.0, 1e-15);
  EXPECT_NEAR (mesh.boundingBoxDiagonal(), std::sqrt (2.0), 1e-15);
  // Counter-clockwise in the xy plane: +z normals (an open flat patch has no volume to
  // flip it).
  for (const auto& n : mesh.vertexNormals())
    EXPECT_NEAR (n.z(), 1.0, 1e-12);
  EXPECT_NEAR (
      std::accumulate (mesh.vertexAreas().begin(), mesh.vertexAreas().end(), 0.0),
      1.0,
      1e-12);
}

TEST (TriangleMesh, RejectsBadInputWithMessages)
{
  TriangleMesh mesh;
  std::string error;
  EXPECT_FALSE (mesh.build (
      {}, std::vector<std::vector<int>>{{0, 1, 2}}, MeshBuildSettings(), &error));
  EXPECT_NE (error.find ("no vertices"), std::string::npos);
  EXPECT_FALSE (mesh.build (
      unitSquare(), std::vector<std::vector<int>>{}, MeshBuildSettings(), &error));
  EXPECT_NE (error.find ("no faces"), std::string::npos);
  EXPECT_FALSE (mesh.build (unitSquare(),
                            std::vector<std::vector<int>>{{0, 1, 7}},
                            MeshBuildSettings(),
                            &error));
  EXPECT_NE (error.find ("references vertex 7"), std::string::npos);
  EXPECT_FALSE (mesh.build (unitSquare(),
                            std::vector<std::vector<int>>{{0, -1, 2}},
                            MeshBuildSettings(),
                            &error));
  EXPECT_FALSE (mesh.build (unitSquare(),
                            std::vector<std::vector<int>>{{0, 1}},
                            MeshBuildSettings(),
                            &error));
  EXPECT_NE (error.find ("at least 3"), std::string::npos);
  auto nan_vertices = unitSquare();
  nan_vertices[2].x() = std::nan ("");
  EXPECT_FALSE (mesh.build (nan_vertices,
                            std::vector<std::vector<int>>{{0, 1, 2}},
                            MeshBuildSettings(),
                            &error));
  EXPECT_NE (error.find ("NaN"), std::string::npos);
  auto inf_vertices = unitSquare();
  inf_vertices[1].y() = INFINITY;
  EXPECT_FALSE (mesh.build (inf_vertices,
                            std::vector<std::vector<int>>{{0, 1, 2}},
                            MeshBuildSettings(),
                            &error));
  // Only repeated-index and zero-area faces: nothing is left.
  std::vector<Eigen::Vector3d> collinear = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  EXPECT_FALSE (mesh.build (collinear,
                            std::vector<std::vector<int>>{{0, 1, 2}, {0, 0, 1}},
                            MeshBuildSettings(),
                            &error));
  EXPECT_NE (error.find ("no valid face"), std::string::npos);
  EXPECT_TRUE (mesh.empty());
}

TEST (TriangleMesh, DropsDegenerateRepeatedAndDuplicateFacesAndCountsIsolatedVertices)
{
  auto v = unitSquare();
  v.emplace_back (5, 5, 5);   // isolated
  v.emplace_back (0.5, 0, 0); // makes a zero-area face with 0 and 1
  TriangleMesh mesh;
  ASSERT_TRUE (mesh.build (v,
                           std::vector<std::vector<int>>{
                               {0, 1, 2}, {0, 2, 3}, {0, 5, 1}, {1, 1, 2}, {2, 1, 0}}));
  EXPECT_EQ (mesh.numFaces(), 2);
  EXPECT_EQ (mesh.diagnostics().degenerate_faces, 1u);
  EXPECT_EQ (mesh.diagnostics().repeated_index_faces, 1u);
  EXPECT_EQ (mesh.diagnostics().duplicate_faces, 1u);
  EXPECT_EQ (mesh.diagnostics().isolated_vertices, 2u);
  EXPECT_EQ (mesh.vertexComponents()[4], -1);
  // The isolated vertex does not enlarge the bounding box.
  EXPECT_NEAR (mesh.boundingBoxDiagonal(), std::sqrt (2.0), 1e-15);
}

TEST (TriangleMesh, IcosphereIsClosedOutwardAndHasExactAreas)
{
  const double radius = 2.0;
  const TriangleMesh sphere = makeIcosphere (radius, 3);
  EXPECT_EQ (sphere.numVertices(), 642);
  EXPECT_EQ (sphere.numFaces(), 1280);
  EXPECT_EQ (sphere.numEdges(), 1920); // Euler: V - E + F = 2
  EXPECT_EQ (sphere.diagnostics().boundary_edges, 0u);
  EXPECT_EQ (sphere.diagnostics().non_manifold_edges, 0u);
  EXPECT_EQ (sphere.diagnostics().inconsistent_edges, 0u);
  EXPECT_TRUE (sphere.boundaryLoops().empty());
  EXPECT_EQ (sphere.numComponents(), 1);
  double area_sum = 0.0;
  for (int v = 0; v < sphere.numVertices(); ++v) {
    EXPECT_GT (sphere.vertexNormals()[v].dot (sphere.vertex (v).normalized()), 0.999);
    area_sum += sphere.vertexAreas()[v];
  }
  EXPECT_NEAR (area_sum, sphere.totalArea(), 1e-9 * sphere.totalArea());
  // An inscribed polyhedron: area slightly below 4 pi R^2.
  EXPECT_LT (sphere.totalArea(), 4.0 * M_PI * radius * radius);
  EXPECT_GT (sphere.totalArea(), 0.98 * 4.0 * M_PI * radius * radius);
  EXPECT_NEAR (sphere.boundingBoxDiagonal(), 2.0 * radius * std::sqrt (3.0), 0.05);
}

TEST (TriangleMesh, RepairsInconsistentWindingAndInsideOutComponents)
{
  const TriangleMesh sphere = makeIcosphere (1.0, 2);
  std::vector<Eigen::Vector3i> faces = sphere.faces();
  // Flip every third face: many inconsistent edges, but the repair must restore outward
  // normals.
  for (std::size_t f = 0; f < faces.size(); f += 3)
    std::swap (faces[f][1], faces[f][2]);
  TriangleMesh repaired;
  ASSERT_TRUE (repaired.build (sphere.vertices(), faces));
  EXPECT_GT (repaired.diagnostics().inconsistent_edges, 0u);
  EXPECT_GT (repaired.diagnostics().flipped_faces, 0u);
  for (int f = 0; f < repaired.numFaces(); ++f) {
    const Eigen::Vector3d c = (repaired.vertex (repaired.face (f)[0]) +
                               repaired.vertex (repaired.face (f)[1]) +
                               repaired.vertex (repaired.face (f)[2])) /
                              3.0;
    EXPECT_GT (repaired.faceNormals()[f].dot (c), 0.0) << "face " << f;
  }
  // All faces inside out: flipped back.
  faces = sphere.faces();
  for (auto& f : faces)
    std::swap (f[1], f[2]);
  TriangleMesh outward;
  ASSERT_TRUE (outward.build (sphere.vertices(), faces));
  EXPECT_EQ (outward.diagnostics().flipped_faces, faces.size());
  // Keeping the input orientation is possible.
  MeshBuildSettings keep;
  keep.orient_consistently = keep.orient_outward = false;
  TriangleMesh inward;
  ASSERT_TRUE (inward.build (sphere.vertices(), faces, keep));
  EXPECT_LT (inward.vertexNormals()[0].dot (inward.vertex (0)), 0.0);
}

TEST (TriangleMesh, NonManifoldEdgeIsReportedNotFatal)
{
  // Three triangles sharing the edge (0, 1): a "book" with three pages.
  std::vector<Eigen::Vector3d> v = {
      {0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, -1, 0}, {0.5, 0, 1}};
  TriangleMesh mesh;
  ASSERT_TRUE (
      mesh.build (v, std::vector<std::vector<int>>{{0, 1, 2}, {1, 0, 3}, {0, 1, 4}}));
  EXPECT_EQ (mesh.diagnostics().non_manifold_edges, 1u);
  ASSERT_EQ (mesh.nonManifoldEdges().size(), 1u);
  const Eigen::Vector2i e = mesh.edges()[mesh.nonManifoldEdges()[0]];
  EXPECT_EQ (e, Eigen::Vector2i (0, 1));
  EXPECT_EQ (mesh.edgeFaces().degree (mesh.nonManifoldEdges()[0]), 3);
  EXPECT_EQ (mesh.oppositeFace (mesh.nonManifoldEdges()[0], 0), -1);
}

TEST (TriangleMesh, AdjacencyIsConsistent)
{
  const TriangleMesh torus = makeTorus (3.0, 1.0, 24, 12);
  EXPECT_EQ (torus.numVertices() - torus.numEdges() + torus.numFaces(), 0); // genus 1
  for (int f = 0; f < torus.numFaces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int e = torus.faceEdges (f)[k];
      const int a = torus.face (f)[k], b = torus.face (f)[(k + 1) % 3];
      EXPECT_EQ (torus.findEdge (a, b), e);
      EXPECT_EQ (torus.findEdge (b, a), e);
      const int g = torus.oppositeFace (e, f);
      ASSERT_GE (g, 0);
      EXPECT_EQ (torus.oppositeFace (e, g), f);
    }
  EXPECT_EQ (torus.findEdge (0, torus.numVertices() - 1 - 5 * 24), -1);
  for (int v = 0; v < torus.numVertices(); ++v) {
    EXPECT_EQ (torus.vertexFaces().degree (v), 6);
    EXPECT_TRUE (std::is_sorted (torus.vertexNeighbors().begin (v),
                                 torus.vertexNeighbors().end (v)));
  }
}

TEST (TriangleMesh, ComponentsAndHoleLoops)
{
  const TriangleMesh a = makeIcosphere (1.0, 1);
  std::vector<Eigen::Vector3d> v = a.vertices();
  std::vector<Eigen::Vector3i> f;
  // First copy with two faces removed (two holes unless adjacent), second copy shifted
  // and complete.
  for (int i = 2; i < a.numFaces(); ++i)
    if (i != 30)
      f.push_back (a.face (i));
  const int offset = static_cast<int> (v.size());
  for (const auto& p : a.vertices())
    v.push_back (p + Eigen::Vector3d (5, 0, 0));
  for (const auto& tri : a.faces())
    f.push_back (tri + Eigen::Vector3i::Constant (offset));
  TriangleMesh mesh;
  ASSERT_TRUE (mesh.build (v, f));
  EXPECT_EQ (mesh.numComponents(), 2);
  std::size_t boundary_vertices = 0;
  for (const auto& loop : mesh.boundaryLoops())
    boundary_vertices += loop.size();
  EXPECT_EQ (boundary_vertices, mesh.diagnostics().boundary_edges);
  for (const auto& loop : mesh.boundaryLoops())
    for (std::size_t i = 0; i < loop.size(); ++i) {
      EXPECT_TRUE (mesh.isBoundaryVertex (loop[i]));
      EXPECT_GE (mesh.findEdge (loop[i], loop[(i + 1) % loop.size()]), 0);
    }
}

TEST (TriangleMesh, RigidMotionPreservesIntrinsicQuantities)
{
  TriangleMesh mesh = makeBumpySphere (1.0, 3, 6, 0.2, 7);
  const std::vector<double> areas = mesh.vertexAreas();
  const double mr = mesh.meanEdgeLength();
  const Eigen::Vector3d n0 = mesh.vertexNormals()[10];
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.rotate (Eigen::AngleAxisd (0.7, Eigen::Vector3d (1, 2, 3).normalized()));
  motion.translation() << 1.0, -2.0, 3.0;
  mesh.transform (motion);
  EXPECT_NEAR (mesh.meanEdgeLength(), mr, 1e-12);
  for (int v = 0; v < mesh.numVertices(); ++v)
    EXPECT_NEAR (mesh.vertexAreas()[v], areas[v], 1e-12);
  EXPECT_NEAR ((mesh.vertexNormals()[10] - motion.linear() * n0).norm(), 0.0, 1e-12);
}

TEST (TriangleMesh, SetVertexPositionsKeepsTopologyAndRecomputesGeometry)
{
  // The unit icosphere scaled by 2 in place: the same faces, edges and adjacency, areas
  // x4, edge lengths x2, the same (outward) normals.
  TriangleMesh mesh = makeIcosphere (1.0, 2);
  const TriangleMesh before = mesh;
  std::vector<Eigen::Vector3d> scaled = mesh.vertices();
  for (auto& p : scaled)
    p *= 2.0;
  std::string error;
  ASSERT_TRUE (mesh.setVertexPositions (scaled, &error)) << error;
  EXPECT_EQ (mesh.faces(), before.faces());
  EXPECT_EQ (mesh.edges(), before.edges());
  EXPECT_EQ (mesh.vertexNeighbors().data, before.vertexNeighbors().data);
  EXPECT_NEAR (mesh.totalArea(), 4.0 * before.totalArea(), 1e-12);
  EXPECT_NEAR (mesh.meanEdgeLength(), 2.0 * before.meanEdgeLength(), 1e-12);
  EXPECT_NEAR (mesh.boundingBoxDiagonal(), 2.0 * before.boundingBoxDiagonal(), 1e-12);
  for (int v = 0; v < mesh.numVertices(); ++v)
    EXPECT_LT ((mesh.vertexNormals()[v] - before.vertexNormals()[v]).norm(), 1e-12);

  // A count mismatch or a non-finite point is refused and leaves the mesh as it was.
  scaled.pop_back();
  EXPECT_FALSE (mesh.setVertexPositions (scaled, &error));
  EXPECT_NE (error.find ("setVertexPositions"), std::string::npos);
  scaled = mesh.vertices();
  scaled[3].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE (mesh.setVertexPositions (scaled, &error));
  EXPECT_NEAR (mesh.totalArea(), 4.0 * before.totalArea(), 1e-12);

  // A face collapsed to a point keeps its place with no area and adds no NaN.
  scaled = mesh.vertices();
  const Eigen::Vector3i f0 = mesh.face (0);
  scaled[f0[1]] = scaled[f0[0]];
  scaled[f0[2]] = scaled[f0[0]];
  ASSERT_TRUE (mesh.setVertexPositions (scaled));
  EXPECT_EQ (mesh.numFaces(), before.numFaces());
  EXPECT_EQ (mesh.faceAreas()[0], 0.0);
  for (double a : mesh.vertexAreas())
    EXPECT_TRUE (std::isfinite (a));
}

TEST (EuclideanBall, MatchesBruteForceOnAPlaneAndDoesNotBleedAcrossGaps)
{
  const TriangleMesh plane = makeGridPlane (1.0, 20);
  EuclideanBallCollector collector (plane);
  std::vector<int> ball;
  std::vector<double> d2;
  const int seed = 220; // the centre of the 21 x 21 grid
  collector.collect (seed, 0.35, ball, &d2);
  int brute = 0;
  for (int v = 0; v < plane.numVertices(); ++v)
    brute += (plane.vertex (v) - plane.vertex (seed)).norm() <= 0.35;
  EXPECT_EQ (static_cast<int> (ball.size()), brute);
  EXPECT_EQ (ball[0], seed);
  for (std::size_t i = 0; i < ball.size(); ++i)
    EXPECT_NEAR (
        d2[i], (plane.vertex (ball[i]) - plane.vertex (seed)).squaredNorm(), 1e-15);

  // Two parallel sheets 0.1 apart: a 0.5 ball from one never reaches the other.
  std::vector<Eigen::Vector3d> v = plane.vertices();
  std::vector<Eigen::Vector3i> f = plane.faces();
  const int offset = static_cast<int> (v.size());
  for (const auto& p : plane.vertices())
    v.push_back (p + Eigen::Vector3d (0, 0, 0.1));
  for (const auto& tri : plane.faces())
    f.push_back (tri + Eigen::Vector3i::Constant (offset));
  MeshBuildSettings keep;
  keep.orient_outward = false;
  TriangleMesh sheets;
  ASSERT_TRUE (sheets.build (v, f, keep));
  EuclideanBallCollector c2 (sheets);
  c2.collect (seed, 0.5, ball);
  for (int b : ball)
    EXPECT_LT (b, offset);
  EXPECT_EQ (c2.collect (-1, 1.0, ball), 0);
}

TEST (SmoothedVertexNormals, ExactOnAPlaneRadialOnASphereNanOutOfRange)
{
  // A jittered plane: every vertex normal is (0, 0, +-1) up to orientation, so the mean
  // is exactly the plane normal whatever the jitter.
  const TriangleMesh plane = makeGridPlane (1.0, 20, 0.3, 5);
  const std::vector<Eigen::Vector3d> n =
      smoothedVertexNormals (plane, {220, 0, -1, plane.numVertices()}, 0.3);
  ASSERT_EQ (n.size(), 4u);
  EXPECT_NEAR (std::abs (n[0].z()), 1.0, 1e-12);
  EXPECT_NEAR (std::abs (n[1].z()), 1.0, 1e-12); // a corner: a ball cut by the border
  EXPECT_TRUE (n[2].hasNaN());
  EXPECT_TRUE (n[3].hasNaN());

  // Icosphere (4 subdivisions, edges ~0.08): the mean over a cap of radius 0.2 stays
  // within 1.5 deg of the radius (the caps are not symmetric about their seed).
  const TriangleMesh sphere = makeIcosphere (1.0, 4);
  std::vector<int> seeds (50);
  std::iota (seeds.begin(), seeds.end(), 0);
  const std::vector<Eigen::Vector3d> s = smoothedVertexNormals (sphere, seeds, 0.2);
  for (std::size_t k = 0; k < seeds.size(); ++k) {
    const Eigen::Vector3d radial = sphere.vertex (seeds[k]).normalized();
    EXPECT_NEAR (s[k].norm(), 1.0, 1e-12);
    EXPECT_GT (s[k].dot (radial), std::cos (1.5 * M_PI / 180.0))
        << "vertex " << seeds[k];
  }
}
