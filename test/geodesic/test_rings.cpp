#include <pcl_mchmm/geodesic/observations.h>
#include <pcl_mchmm/geodesic/rings.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <gtest/gtest.h>

#include "geodesic_test_utils.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

namespace pcl_mchmm {
namespace geodesic {
namespace {

double
polarAngle (const KeypointRings& kp, const Eigen::Vector3d& v, const Eigen::Vector3d& p)
{
  return std::atan2 ((p - v).dot (kp.e2), (p - v).dot (kp.e1));
}

double
wrap (double a)
{
  return std::remainder (a, 2.0 * M_PI);
}

/// Mean and max of | |s - v| - d_r | / d_K over all samples of all rings (planar
/// truth).
void
planarRadialError (const mesh::TriangleMesh& m,
                   const KeypointRings& kp,
                   double* mean,
                   double* worst)
{
  const Eigen::Vector3d& v = m.vertex (kp.vertex);
  double sum = 0.0, mx = 0.0;
  int count = 0;
  for (const GeodesicRing& ring : kp.rings)
    for (const RingSample& s : ring.samples) {
      const double e =
          std::abs ((s.position - v).norm() - ring.radius) / kp.support_radius;
      sum += e;
      mx = std::max (mx, e);
      ++count;
    }
  *mean = count > 0 ? sum / count : 1.0;
  *worst = mx;
}

void
checkPlaneRings (const mesh::TriangleMesh& m, const char* name)
{
  RingSettings settings;
  settings.support_radius = 0.5;
  GeodesicRingExtractor extractor (m, settings);
  const int v = test::closestVertex (m, Eigen::Vector3d::Zero());
  KeypointRings kp;
  ASSERT_TRUE (extractor.compute (v, Eigen::Vector3d::UnitZ(), kp)) << kp.reason;
  ASSERT_EQ (kp.rings.size(), 15u);
  EXPECT_EQ (kp.valid_rings, 15);
  EXPECT_DOUBLE_EQ (kp.support_radius, 0.5);
  double mean = 0, worst = 0;
  planarRadialError (m, kp, &mean, &worst);
  std::printf ("[ %s ] patch %d -> %d faces (%d levels), mean radial error %.4f%% of "
               "d_K, max %.4f%%\n",
               name,
               kp.original_patch_faces,
               kp.patch_faces,
               kp.refinement_levels,
               100 * mean,
               100 * worst);
  EXPECT_LT (mean, 0.005); // method.md §4.6
  EXPECT_LT (worst, 0.015);
  // Every edge of the refined patch within the graded bound (RingSettings): at most
  // refinement_target ring spacings, and refinement_grading x its distance from the
  // keypoint (not below one spacing).
  const RefinedPatch& patch = extractor.lastPatch();
  EdgeLengthBound bound;
  bound.center = m.vertex (v);
  bound.max_length = settings.refinement_target * 0.5 / 15;
  bound.grading = settings.refinement_grading;
  bound.min_distance = 0.5 / 15;
  for (const Eigen::Vector2i& e : patch.edges) {
    const Eigen::Vector3d& a = patch.vertices[e[0]];
    const Eigen::Vector3d& b = patch.vertices[e[1]];
    EXPECT_LE ((a - b).squaredNorm(), bound.squaredAt (0.5 * (a + b)) * (1 + 1e-12));
  }
  for (int r = 0; r < 15; ++r) {
    const GeodesicRing& ring = kp.rings[r];
    EXPECT_DOUBLE_EQ (ring.radius, (r + 1) * 0.5 / 15);
    EXPECT_TRUE (ring.valid);
    EXPECT_TRUE (ring.closed);
    EXPECT_EQ (ring.components, 1);
    EXPECT_DOUBLE_EQ (ring.coverage, 1.0);
    ASSERT_EQ (ring.samples.size(), 150u);
    // Circle: length 2 pi r, signed area -pi r^2 (clockwise about +z).
    EXPECT_NEAR (ring.length, 2 * M_PI * ring.radius, 0.01 * 2 * M_PI * ring.radius);
    EXPECT_NEAR (ring.signed_area,
                 -M_PI * ring.radius * ring.radius,
                 0.02 * M_PI * ring.radius * ring.radius);
  }
}

TEST (GeodesicRings, RegularPlaneRingsAreCircles)
{
  checkPlaneRings (mesh::makeGridPlane (1.0, 40), "regular plane");
}

TEST (GeodesicRings, IrregularPlaneRingsAreCircles)
{
  checkPlaneRings (mesh::makeGridPlane (1.0, 40, 0.35, 11), "irregular plane");
}

/// Without refinement the faces are up to 1.5 ring spacings long (the 40 x 40 grid of
/// side 1, d_K = 0.5): the first rings cross a handful of faces. On a plane the
/// point-source march is exact, so with circular contours every crossing and arc
/// midpoint lies on the circle and only the chords between them err; linear
/// interpolation puts the crossings themselves off the circle.
TEST (GeodesicRings, CircularContoursFollowThePointSourceOnCoarseFaces)
{
  for (const double jitter : {0.0, 0.35}) {
    const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 40, jitter, 11);
    double mean[2], worst[2], area_error[2];
    for (int circular = 0; circular < 2; ++circular) {
      RingSettings settings;
      settings.support_radius = 0.5;
      settings.refinement_target = 100.0; // no refinement
      settings.refinement_grading = 0.0;
      settings.circular_contours = circular == 1;
      GeodesicRingExtractor extractor (m, settings);
      KeypointRings kp;
      ASSERT_TRUE (extractor.compute (test::closestVertex (m, Eigen::Vector3d::Zero()),
                                      Eigen::Vector3d::UnitZ(),
                                      kp));
      ASSERT_EQ (kp.refinement_levels, 0);
      planarRadialError (m, kp, &mean[circular], &worst[circular]);
      area_error[circular] = 0.0;
      for (const GeodesicRing& ring : kp.rings)
        area_error[circular] = std::max (
            area_error[circular],
            std::abs (ring.signed_area / (-M_PI * ring.radius * ring.radius) - 1));
    }
    std::printf ("[ coarse plane, jitter %.2f ] mean / max radial error %% of d_K: "
                 "circular %.4f / %.4f, linear %.4f / %.4f; worst ring area %.2f%% / "
                 "%.2f%%\n",
                 jitter,
                 100 * mean[1],
                 100 * worst[1],
                 100 * mean[0],
                 100 * worst[0],
                 100 * area_error[1],
                 100 * area_error[0]);
    EXPECT_LT (mean[1], 0.0005);
    EXPECT_LT (4.0 * mean[1], mean[0]);
    EXPECT_LT (2.0 * worst[1], worst[0]);
    EXPECT_LT (2.0 * area_error[1], area_error[0]);
  }
}

TEST (GeodesicRings, SamplesClockwiseEquallySpacedAndOnTheirFaces)
{
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 40, 0.3, 5);
  RingSettings settings;
  settings.support_radius = 0.5;
  GeodesicRingExtractor extractor (m, settings);
  const int v = test::closestVertex (m, Eigen::Vector3d::Zero());
  KeypointRings kp;
  ASSERT_TRUE (extractor.compute (v, Eigen::Vector3d::UnitZ(), kp));
  EXPECT_TRUE (kp.e1.isApprox (Eigen::Vector3d::UnitX()));
  EXPECT_TRUE (kp.e2.isApprox (Eigen::Vector3d::UnitY()));
  const int T = 150;
  for (const GeodesicRing& ring : kp.rings) {
    const double spacing = ring.length / T;
    double chord_sum = 0.0;
    for (int t = 0; t < T; ++t) {
      const RingSample& s = ring.samples[t];
      const RingSample& n = ring.samples[(t + 1) % T];
      // (face, barycentric) reproduce the position, on the original face.
      ASSERT_GE (s.face, 0);
      ASSERT_LT (s.face, m.numFaces());
      EXPECT_GE (s.barycentric.minCoeff(), 0.0);
      EXPECT_NEAR (s.barycentric.sum(), 1.0, 1e-12);
      const Eigen::Vector3i& f = m.face (s.face);
      const Eigen::Vector3d p = s.barycentric[0] * m.vertex (f[0]) +
                                s.barycentric[1] * m.vertex (f[1]) +
                                s.barycentric[2] * m.vertex (f[2]);
      EXPECT_LT ((p - s.position).norm(), 1e-12);
      // Clockwise: the polar angle decreases by about 2 pi / T per sample.
      const double dtheta = wrap (polarAngle (kp, m.vertex (v), n.position) -
                                  polarAngle (kp, m.vertex (v), s.position));
      EXPECT_LT (dtheta, 0.0);
      EXPECT_NEAR (dtheta, -2 * M_PI / T, 0.2 * 2 * M_PI / T);
      // Equal arc length: consecutive chords are the arc spacing (the polyline is
      // nearly straight at this scale, so chord and arc differ by far less than 1 %).
      const double chord = (n.position - s.position).norm();
      EXPECT_NEAR (chord, spacing, 0.01 * spacing);
      chord_sum += chord;
    }
    EXPECT_NEAR (chord_sum, ring.length, 0.002 * ring.length);
    // Start: the crossing with polar angle closest to 0 from below, so the first sample
    // sits in (-2pi/T, 0].
    const double theta0 = polarAngle (kp, m.vertex (v), ring.samples[0].position);
    // The start is a contour vertex; they are at most one refined face diameter apart.
    EXPECT_LE (theta0, 1e-12);
    EXPECT_GT (theta0, -1.5 * extractor.lastPatch().max_edge_length / ring.radius);
  }
}

/// A developable hairpin: sheet A (z = +g/2) runs along x up to the bend at x = b, a
/// half cylinder of radius g/2 turns it back, and sheet B (z = -g/2) runs under A. A
/// grid over the unrolled coordinates (s, y): s is the arc length along the centre
/// line (s = x on A). Being developable, the geodesic distance from (0, 0) on A is
/// sqrt(s^2 + y^2), while B lies a gap g below A in space.
struct Hairpin {
  mesh::TriangleMesh mesh;
  std::vector<Eigen::Vector2d> unrolled; ///< (s, y) per vertex
};

Hairpin
makeHairpin (double b, double gap, double h)
{
  const double rho = 0.5 * gap, bend = M_PI * rho;
  const double s_min = -1.5, s_max = b + bend + 2.0, half_width = 1.5;
  const int ns = static_cast<int> (std::round ((s_max - s_min) / h));
  const int ny = static_cast<int> (std::round (2.0 * half_width / h));
  Hairpin hp;
  std::vector<Eigen::Vector3d> v;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= ns; ++i) {
      const double s = s_min + i * h, y = -half_width + j * h;
      Eigen::Vector3d p;
      if (s <= b)
        p = Eigen::Vector3d (s, y, rho);
      else if (s <= b + bend) {
        const double phi = (s - b) / rho;
        p = Eigen::Vector3d (b + rho * std::sin (phi), y, rho * std::cos (phi));
      }
      else
        p = Eigen::Vector3d (b - (s - b - bend), y, -rho);
      v.push_back (p);
      hp.unrolled.emplace_back (s, y);
    }
  std::vector<Eigen::Vector3i> f;
  auto id = [ns] (int i, int j) { return j * (ns + 1) + i; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < ns; ++i) {
      const int a = id (i, j), c = id (i + 1, j + 1);
      if ((i + j) % 2 == 0) { // alternating diagonals, as makeGridPlane
        f.emplace_back (a, id (i + 1, j), c);
        f.emplace_back (a, c, id (i, j + 1));
      }
      else {
        f.emplace_back (a, id (i + 1, j), id (i, j + 1));
        f.emplace_back (id (i + 1, j), c, id (i, j + 1));
      }
    }
  mesh::MeshBuildSettings settings;
  settings.orient_outward = false; // counter-clockwise in (s, y): +z on sheet A
  hp.mesh.build (std::move (v), f, settings);
  return hp;
}

TEST (GeodesicRings, NoShortcutThroughSpaceOnAHairpin)
{
  // Bend 0.6 d_K from the keypoint, sheet B 0.2 d_K under it. B's vertices right under
  // the keypoint are 0.2-0.4 d_K away in space but >= 1.2 d_K along the surface. The
  // Euclidean-ball patch takes them in (reachable round the bend inside the ball), the
  // geodesic ball does not; either way the march measures along the surface, so they
  // lie beyond every ring, the rings are the same, and the outer rings run round the
  // bend onto B.
  const Hairpin hp = makeHairpin (0.6, 0.2, 0.025);
  const mesh::TriangleMesh& m = hp.mesh;
  ASSERT_EQ (m.numVertices(), static_cast<int> (hp.unrolled.size()));
  const int v = test::closestVertex (m, Eigen::Vector3d (0.0, 0.0, 0.1));
  ASSERT_LT (hp.unrolled[v].norm(), 1e-9);
  KeypointRings by_kind[2];
  for (const bool euclidean : {true, false}) {
    SCOPED_TRACE (euclidean ? "Euclidean ball" : "geodesic ball");
    RingSettings settings;
    settings.support_radius = 1.0;
    settings.euclidean_patch = euclidean;
    GeodesicRingExtractor extractor (m, settings);
    KeypointRings& kp = by_kind[euclidean ? 1 : 0];
    ASSERT_TRUE (extractor.compute (v, Eigen::Vector3d::UnitZ(), kp)) << kp.reason;
    EXPECT_EQ (kp.valid_rings, 15);

    const RefinedPatch& patch = extractor.lastPatch();
    int under = 0;
    for (int i = 0; i < patch.numVertices(); ++i) {
      const int o = patch.vertex_origin[i];
      if (o < 0)
        continue;
      const Eigen::Vector3d& p = m.vertex (o);
      if (euclidean)
        EXPECT_LE ((p - m.vertex (v)).norm(), patch.patch_radius * (1.0 + 1e-9));
      else
        EXPECT_LE (hp.unrolled[o].norm(), patch.patch_radius * (1.0 + 1e-9));
      if (p.z() < 0.0 && p.x() < 0.3 && std::abs (p.y()) < 0.3) {
        ++under;
        EXPECT_GT (patch.distance[i], settings.support_radius) << "vertex " << o;
      }
    }
    if (euclidean)
      EXPECT_GT (under, 0);
    else
      EXPECT_EQ (under, 0);
    EXPECT_GT (patch.patch_radius, 1.0);

    // Every sample at its geodesic radius in the unrolled plane (the plane test's
    // bounds, method.md §4.6), the outer rings on both sheets.
    double sum = 0.0, worst = 0.0;
    int count = 0, on_b = 0;
    for (const GeodesicRing& ring : kp.rings) {
      EXPECT_TRUE (ring.closed);
      for (const RingSample& smp : ring.samples) {
        const Eigen::Vector3i& fv = m.face (smp.face);
        const Eigen::Vector2d q = smp.barycentric[0] * hp.unrolled[fv[0]] +
                                  smp.barycentric[1] * hp.unrolled[fv[1]] +
                                  smp.barycentric[2] * hp.unrolled[fv[2]];
        const double e = std::abs (q.norm() - ring.radius) / kp.support_radius;
        sum += e;
        worst = std::max (worst, e);
        ++count;
        on_b += smp.position.z() < -0.09;
      }
    }
    std::printf ("[ hairpin ] %s ball: patch %d -> %d faces (%d levels), mean radial "
                 "error %.4f%% of d_K, max %.4f%%, %d samples on sheet B\n",
                 euclidean ? "Euclidean" : "geodesic",
                 kp.original_patch_faces,
                 kp.patch_faces,
                 kp.refinement_levels,
                 100.0 * sum / count,
                 100.0 * worst,
                 on_b);
    EXPECT_LT (sum / count, 0.005);
    EXPECT_LT (worst, 0.015);
    EXPECT_GT (on_b, 0);
  }
  // The same rings from both patches.
  ASSERT_EQ (by_kind[0].rings.size(), by_kind[1].rings.size());
  double largest = 0.0;
  for (std::size_t r = 0; r < by_kind[0].rings.size(); ++r) {
    const GeodesicRing &g = by_kind[0].rings[r], &e = by_kind[1].rings[r];
    ASSERT_EQ (g.samples.size(), e.samples.size());
    for (std::size_t t = 0; t < g.samples.size(); ++t)
      largest =
          std::max (largest, (g.samples[t].position - e.samples[t].position).norm());
  }
  std::printf ("[ hairpin ] largest sample difference between the patches %.3g d_K\n",
               largest);
  EXPECT_LT (largest, 1e-9);
}

TEST (GeodesicRings, SphereRingRadiiMatchGreatCircleDistance)
{
  const double R = 1.0;
  const mesh::TriangleMesh m = mesh::makeIcosphere (R, 4);
  RingSettings settings;
  settings.support_radius = 0.6;
  GeodesicRingExtractor extractor (m, settings);
  const int v = 0;
  KeypointRings kp;
  ASSERT_TRUE (extractor.compute (v, m.vertex (v).normalized(), kp)) << kp.reason;
  const Eigen::Vector3d n0 = m.vertex (v).normalized();
  double sum = 0.0, worst = 0.0;
  int count = 0;
  for (const GeodesicRing& ring : kp.rings) {
    EXPECT_TRUE (ring.closed);
    EXPECT_DOUBLE_EQ (ring.coverage, 1.0);
    for (const RingSample& s : ring.samples) {
      const double gc =
          R * std::acos (std::min (1.0, n0.dot (s.position.normalized())));
      const double e = std::abs (gc - ring.radius) / kp.support_radius;
      sum += e;
      worst = std::max (worst, e);
      ++count;
    }
    EXPECT_LT (ring.signed_area, 0.0);
  }
  std::printf ("[ sphere rings ] %d -> %d faces (%d levels), mean |great circle - d_r| "
               "%.4f%% of d_K, max %.4f%%\n",
               kp.original_patch_faces,
               kp.patch_faces,
               kp.refinement_levels,
               100 * sum / count,
               100 * worst);
  EXPECT_LT (sum / count, 0.01);
  EXPECT_LT (worst, 0.03);
}

TEST (GeodesicRings, LastPatchCarriesDistanceAndProvenance)
{
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 20, 0.2, 3);
  RingSettings settings;
  settings.support_radius = 0.5;
  GeodesicRingExtractor extractor (m, settings);
  const int v = test::closestVertex (m, Eigen::Vector3d::Zero());
  KeypointRings kp;
  ASSERT_TRUE (extractor.compute (v, Eigen::Vector3d::UnitZ(), kp));
  const RefinedPatch& p = extractor.lastPatch();
  ASSERT_EQ (p.numVertices(), kp.patch_vertices);
  EXPECT_EQ (p.keypoint, 0);
  EXPECT_EQ (p.vertex_origin[0], v);
  EXPECT_EQ (p.distance[0], 0.0);
  for (int i = 0; i < p.numVertices(); ++i) {
    const int of = p.vertex_origin_face[i];
    ASSERT_GE (of, 0);
    const Eigen::Vector3i& f = m.face (of);
    const Eigen::Vector3d& b = p.vertex_barycentric[i];
    EXPECT_GE (b.minCoeff(), -1e-12);
    const Eigen::Vector3d q =
        b[0] * m.vertex (f[0]) + b[1] * m.vertex (f[1]) + b[2] * m.vertex (f[2]);
    EXPECT_LT ((q - p.vertices[i]).norm(), 1e-12);
    const double e = (p.vertices[i] - m.vertex (v)).norm();
    if (std::isfinite (p.distance[i])) {
      EXPECT_NEAR (p.distance[i], e, 0.03 * e + 1e-12);
    }
    else {
      EXPECT_GT (e, 0.5); // only vertices beyond d_K are left unreached
    }
  }
  std::vector<double> areas;
  p.computeVertexAreas (areas);
  double patch_area = 0.0, sum = 0.0;
  for (const auto& f : p.faces)
    patch_area += 0.5 * (p.vertices[f[1]] - p.vertices[f[0]])
                            .cross (p.vertices[f[2]] - p.vertices[f[0]])
                            .norm();
  for (double a : areas)
    sum += a;
  EXPECT_NEAR (sum, patch_area, 1e-12 * patch_area);
  // Every refined face lies in its original face.
  for (int f = 0; f < p.numFaces(); ++f) {
    const Eigen::Vector3d c = (p.vertices[p.faces[f][0]] + p.vertices[p.faces[f][1]] +
                               p.vertices[p.faces[f][2]]) /
                              3.0;
    const Eigen::Vector3i& of = m.face (p.face_origin[f]);
    const Eigen::Vector3d b = barycentricCoordinates (
        c, m.vertex (of[0]), m.vertex (of[1]), m.vertex (of[2]));
    EXPECT_GE (b.minCoeff(), -1e-12);
  }
}

/// Facts of a patch that refinement must keep: every edge joins the two corners its
/// faces say, each edge has at most two faces and an interior one has two with opposite
/// directions (a conforming, consistently wound surface), and the area.
void
checkConformingPatch (const RefinedPatch& p, double area, const Eigen::Vector3d& normal)
{
  double sum = 0.0;
  std::vector<int> uses (p.numEdges(), 0);
  for (int f = 0; f < p.numFaces(); ++f) {
    const Eigen::Vector3i& fv = p.faces[f];
    const Eigen::Vector3d n = (p.vertices[fv[1]] - p.vertices[fv[0]])
                                  .cross (p.vertices[fv[2]] - p.vertices[fv[0]]);
    EXPECT_GT (n.dot (normal), 0.0) << "face " << f << " flipped or degenerate";
    sum += 0.5 * n.norm();
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2i& e = p.edges[p.face_edges[f][k]];
      const int a = fv[k], b = fv[(k + 1) % 3];
      EXPECT_TRUE ((e[0] == a && e[1] == b) || (e[0] == b && e[1] == a))
          << "face " << f << " edge " << k;
      ++uses[p.face_edges[f][k]];
    }
  }
  EXPECT_NEAR (sum, area, 1e-12 * area);
  for (int e = 0; e < p.numEdges(); ++e) {
    EXPECT_GE (uses[e], 1) << "edge " << e << " belongs to no face";
    EXPECT_LE (uses[e], 2) << "edge " << e;
    if (uses[e] == 2) {
      EXPECT_GE (p.edge_faces[e][0], 0);
      EXPECT_GE (p.edge_faces[e][1], 0);
    }
  }
}

TEST (PatchBuilder, SplitLongEdgesKeepsAConformingPatchWithinItsBound)
{
  // A jittered grid (edges 0.02-0.07): the graded bound splits some edges and not
  // others, and faces with one split edge become two, with two or three four.
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 30, 0.3, 5);
  const int v = test::closestVertex (m, Eigen::Vector3d::Zero());
  std::vector<int> all (m.numVertices());
  std::iota (all.begin(), all.end(), 0);
  PatchBuilder builder (m);
  RefinedPatch p;
  ASSERT_GT (builder.gatherVertices (v, all, 10.0, p, 0.9), 0);
  const int faces0 = p.numFaces(), edges0 = p.numEdges();
  double area = 0.0;
  for (const auto& f : p.faces)
    area += 0.5 * (p.vertices[f[1]] - p.vertices[f[0]])
                      .cross (p.vertices[f[2]] - p.vertices[f[0]])
                      .norm();
  EdgeLengthBound bound;
  bound.center = m.vertex (v);
  bound.max_length = 0.03;
  bound.grading = 0.1;
  bound.min_distance = 0.05;
  int passes = 0;
  while (builder.splitLongEdges (p, bound, 0.9) > 0)
    ASSERT_LT (++passes, 8);
  EXPECT_GE (passes, 2);
  EXPECT_EQ (p.refinement_levels, passes);
  p.buildVertexFaces();
  checkConformingPatch (p, area, Eigen::Vector3d::UnitZ());
  double longest = 0.0;
  for (const Eigen::Vector2i& e : p.edges) {
    const Eigen::Vector3d& a = p.vertices[e[0]];
    const Eigen::Vector3d& b = p.vertices[e[1]];
    EXPECT_LE ((a - b).squaredNorm(), bound.squaredAt (0.5 * (a + b)) * (1 + 1e-12));
    longest = std::max (longest, (a - b).norm());
  }
  EXPECT_NEAR (p.max_edge_length, longest, 1e-15);
  // Provenance: every vertex is its barycentric point of its original face.
  for (int i = 0; i < p.numVertices(); ++i) {
    const Eigen::Vector3i& f = m.face (p.vertex_origin_face[i]);
    const Eigen::Vector3d& l = p.vertex_barycentric[i];
    EXPECT_LT ((l[0] * m.vertex (f[0]) + l[1] * m.vertex (f[1]) +
                l[2] * m.vertex (f[2]) - p.vertices[i])
                   .norm(),
               1e-12);
  }
  // Graded: the passes refine less and less of the patch, so it holds far fewer faces
  // than as many 1->4 subdivisions (to the same finest edge) would make.
  EXPECT_LT (p.numFaces(), faces0 * std::pow (4.0, passes) / 16);
  // The bound 0 splits every edge: one 1->4 subdivision (faces x4, edges 2E + 3F).
  RefinedPatch q;
  builder.gatherVertices (v, all, 10.0, q, 0.9);
  const double reference = q.reference_edge_length, longest0 = q.max_edge_length;
  EXPECT_EQ (builder.splitLongEdges (q, EdgeLengthBound(), 0.9), edges0);
  EXPECT_EQ (q.numFaces(), 4 * faces0);
  EXPECT_EQ (q.numEdges(), 2 * edges0 + 3 * faces0);
  EXPECT_DOUBLE_EQ (q.reference_edge_length, 0.5 * reference);
  EXPECT_DOUBLE_EQ (q.max_edge_length, 0.5 * longest0);
  checkConformingPatch (q, area, Eigen::Vector3d::UnitZ());
}

TEST (GeodesicRings, BorderCornerGivesOpenArcsWithAnalyticCoverage)
{
  // Keypoint near the corner of the square [-1, 1]^2: rings beyond the borders are
  // clipped circles (the domain is convex, so geodesic = Euclidean distance), open arcs
  // whose coverage is the fraction of the circle inside the square.
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 40);
  RingSettings settings;
  settings.support_radius = 0.6;
  GeodesicRingExtractor extractor (m, settings);
  const int v = test::closestVertex (m, Eigen::Vector3d (0.8, 0.85, 0.0));
  const Eigen::Vector3d c = m.vertex (v);
  KeypointRings kp;
  extractor.compute (v, Eigen::Vector3d::UnitZ(), kp);
  ASSERT_EQ (kp.rings.size(), 15u);
  int expected_valid = 0;
  for (const GeodesicRing& ring : kp.rings) {
    // Truth: fraction of polar angles whose circle point lies inside the square, for
    // the circle through the samples (the mean sample radius absorbs the ~1 %
    // fast-marching error, so that this checks the clipping and the coverage measure,
    // not the distances, which are checked below).
    double radius = ring.radius;
    if (!ring.samples.empty()) {
      radius = 0.0;
      for (const RingSample& s : ring.samples)
        radius += (s.position - c).norm() / ring.samples.size();
    }
    int inside = 0, arcs = 0;
    const int n = 20000;
    bool prev = true;
    for (int i = 0; i <= n; ++i) {
      const double a = 2 * M_PI * (i + 0.5) / n;
      const double x = c.x() + radius * std::cos (a), y = c.y() + radius * std::sin (a);
      const bool in = std::abs (x) <= 1.0 && std::abs (y) <= 1.0;
      if (i < n)
        inside += in ? 1 : 0;
      if (i > 0 && in && !prev)
        ++arcs;
      prev = in;
    }
    const double truth = static_cast<double> (inside) / n;
    EXPECT_NEAR (ring.coverage, truth, 0.01) << "ring " << ring.radius;
    const bool crosses = truth < 1.0;
    EXPECT_EQ (ring.closed, !crosses) << "ring " << ring.radius;
    if (crosses) {
      // Open arcs (arcs shorter than 2 % of the ring may be dropped as slivers).
      EXPECT_GE (ring.components, 1);
      const bool tangent = std::min (std::abs (radius - (1.0 - c.x())),
                                     std::abs (radius - (1.0 - c.y()))) < 0.01;
      if (!tangent) { // a circle grazing a border may split there or not
        EXPECT_LE (ring.components, arcs) << "ring " << ring.radius;
      }
      ASSERT_EQ (ring.samples.size(), 150u);
      for (const RingSample& s : ring.samples) {
        EXPECT_NEAR (
            (s.position - c).norm(), ring.radius, 0.02 * settings.support_radius);
        EXPECT_LE (std::abs (s.position.x()), 1.0 + 1e-12);
        EXPECT_LE (std::abs (s.position.y()), 1.0 + 1e-12);
      }
    }
    const bool valid = truth >= settings.min_coverage;
    if (std::abs (truth - settings.min_coverage) > 0.01) {
      EXPECT_EQ (ring.valid, valid)
          << "ring " << ring.radius << " coverage " << ring.coverage;
    }
    expected_valid += ring.valid ? 1 : 0;
  }
  EXPECT_EQ (kp.valid_rings, expected_valid);
  EXPECT_LT (kp.valid_rings, 15);
  EXPECT_EQ (kp.valid, kp.valid_rings >= 8);
}

TEST (GeodesicRings, HoleNearKeypointOpenArcsNoCrash)
{
  const double x0 = 0.1, x1 = 0.25, y0 = -0.1,
               y1 = 0.1; // hole on grid lines (spacing 0.025)
  const mesh::TriangleMesh m =
      test::punchSquareHole (mesh::makeGridPlane (1.0, 80), x0, x1, y0, y1);
  RingSettings settings;
  settings.support_radius = 0.45;
  GeodesicRingExtractor extractor (m, settings);
  const int v = test::closestVertex (m, Eigen::Vector3d::Zero());
  KeypointRings kp;
  EXPECT_TRUE (extractor.compute (v, Eigen::Vector3d::UnitZ(), kp)) << kp.reason;
  int open_rings = 0;
  for (const GeodesicRing& ring : kp.rings) {
    // The hole's near side is at 0.1, its farthest corner at hypot(0.25, 0.1) = 0.27
    // (around it further).
    if (ring.radius < 0.1 - 1e-9) {
      EXPECT_TRUE (ring.closed);
      EXPECT_DOUBLE_EQ (ring.coverage, 1.0);
    }
    else if (ring.radius > 0.11 && ring.radius < 0.25) {
      EXPECT_FALSE (ring.closed) << ring.radius;
      EXPECT_LT (ring.coverage, 1.0) << ring.radius;
      ++open_rings;
    }
    for (const RingSample& s : ring.samples) {
      ASSERT_TRUE (s.position.allFinite());
      // Never through the hole: geodesic >= Euclidean, and on the plane outside the
      // hole.
      EXPECT_LE ((s.position - m.vertex (v)).norm(),
                 ring.radius + 0.01 * settings.support_radius);
      EXPECT_FALSE (s.position.x() > x0 + 1e-9 && s.position.x() < x1 - 1e-9 &&
                    s.position.y() > y0 + 1e-9 && s.position.y() < y1 - 1e-9);
    }
  }
  EXPECT_GT (open_rings, 2);
}

/// Two bumps of different heights at polar angles 40 (tall) and 100 (low) degrees,
/// radius 0.3.
mesh::TriangleMesh
asymmetricBumps ()
{
  const double r = 0.3, s2 = 2 * 0.05 * 0.05;
  const Eigen::Vector2d c1 (r * std::cos (40 * M_PI / 180),
                            r * std::sin (40 * M_PI / 180));
  const Eigen::Vector2d c2 (r * std::cos (100 * M_PI / 180),
                            r * std::sin (100 * M_PI / 180));
  return mesh::makeHeightField (1.0, 60, [&] (double x, double y) {
    const Eigen::Vector2d p (x, y);
    return 0.06 * std::exp (-(p - c1).squaredNorm() / s2) +
           0.03 * std::exp (-(p - c2).squaredNorm() / s2);
  });
}

/// Index of the largest bv sample of the ring whose polar angle is within 30 degrees of
/// `degrees`.
int
peakIndex (const KeypointRings& kp,
           const Eigen::Vector3d& v,
           const GeodesicRing& ring,
           double degrees)
{
  int best = -1;
  for (int t = 0; t < static_cast<int> (ring.samples.size()); ++t) {
    const Eigen::Vector3d& p = ring.samples[t].position;
    if (std::abs (wrap (polarAngle (kp, v, p) - degrees * M_PI / 180)) >
        30 * M_PI / 180)
      continue;
    if (best < 0 || p.z() > ring.samples[best].position.z())
      best = t;
  }
  return best;
}

TEST (GeodesicRings, ClockwiseOrderOnAsymmetricBumpAndReversalWhenMirrored)
{
  const mesh::TriangleMesh m = asymmetricBumps();
  const mesh::TriangleMesh mirrored = test::mirrorX (m);
  ASSERT_GT (mirrored.vertexNormals()[0].z(), 0.0);
  RingSettings settings;
  settings.support_radius = 0.45;
  const int v = test::closestVertex (m, Eigen::Vector3d::Zero());
  KeypointRings kp, kpm;
  GeodesicRingExtractor ex (m, settings), exm (mirrored, settings);
  ASSERT_TRUE (ex.compute (v, Eigen::Vector3d::UnitZ(), kp));
  ASSERT_TRUE (exm.compute (v, Eigen::Vector3d::UnitZ(), kpm));
  const int r = 9; // ring 10, d = 0.3 (through the bumps)
  const GeodesicRing& ring = kp.rings[r];
  const GeodesicRing& ringm = kpm.rings[r];
  // Original: clockwise from theta = 0 meets the 100-degree bump (theta decreasing from
  // 360) before the 40-degree one: samples ~ (360 - 100)/360 T = 108 and (360 - 40)/360
  // T = 133.
  const int low = peakIndex (kp, m.vertex (v), ring, 100),
            tall = peakIndex (kp, m.vertex (v), ring, 40);
  std::printf (
      "[ bumps ] original: low bump at sample %d, tall bump at sample %d\n", low, tall);
  EXPECT_NEAR (low, 108, 6);
  EXPECT_NEAR (tall, 133, 6);
  EXPECT_LT (low, tall);
  // Mirrored (x -> -x): tall bump at 140 degrees, low at 80: order reversed (tall ~92,
  // low ~117).
  const int lowm = peakIndex (kpm, mirrored.vertex (v), ringm, 80),
            tallm = peakIndex (kpm, mirrored.vertex (v), ringm, 140);
  std::printf ("[ bumps ] mirrored: tall bump at sample %d, low bump at sample %d\n",
               tallm,
               lowm);
  EXPECT_NEAR (tallm, 92, 6);
  EXPECT_NEAR (lowm, 117, 6);
  EXPECT_LT (tallm, lowm);
  // Whole sequences: the mirrored bv profile is the original read backwards (up to a
  // cyclic shift), and not a cyclic shift of it read forwards.
  Eigen::MatrixXd a (1, 150), b (1, 150);
  for (int t = 0; t < 150; ++t) {
    a (0, t) = ring.samples[t].position.z() / 0.06;
    b (0, t) = ringm.samples[t].position.z() / 0.06;
  }
  const double backwards = test::bestCircularMatch (a, b, true),
               forwards = test::bestCircularMatch (a, b, false);
  std::printf ("[ bumps ] max mismatch of the mirrored profile: read backwards %.4f, "
               "forwards %.4f\n",
               backwards,
               forwards);
  EXPECT_LT (backwards, 0.1);
  EXPECT_GT (forwards, 0.3);
}

TEST (GeodesicRings, BadInput)
{
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 10);
  KeypointRings kp;
  {
    GeodesicRingExtractor ex (m);
    EXPECT_FALSE (ex.compute (-1, Eigen::Vector3d::UnitZ(), kp));
    EXPECT_FALSE (kp.reason.empty());
    EXPECT_TRUE (kp.rings.empty());
    EXPECT_FALSE (ex.compute (m.numVertices(), kp));
    EXPECT_FALSE (ex.compute (0, Eigen::Vector3d::Zero(), kp));
    EXPECT_FALSE (ex.compute (0, Eigen::Vector3d (std::nan (""), 0, 1), kp));
  }
  for (double bad : {std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    RingSettings s;
    s.support_radius = bad;
    GeodesicRingExtractor ex (m, s);
    EXPECT_FALSE (ex.compute (60, kp));
    EXPECT_NE (kp.reason.find ("support radius"), std::string::npos) << kp.reason;
  }
  for (double ratio : {0.0, -0.1, std::numeric_limits<double>::quiet_NaN()}) {
    RingSettings s;
    s.support_radius = -1.0; // <= 0: fall back on the ratio, which is bad too
    s.support_ratio = ratio;
    GeodesicRingExtractor ex (m, s);
    EXPECT_FALSE (ex.compute (60, kp));
    EXPECT_FALSE (kp.reason.empty());
  }
  {
    RingSettings s;
    s.num_rings = 0;
    GeodesicRingExtractor ex (m, s);
    EXPECT_FALSE (ex.compute (60, kp));
  }
  {
    // Isolated vertex.
    std::vector<Eigen::Vector3d> v = m.vertices();
    v.emplace_back (3.0, 3.0, 0.0);
    const mesh::TriangleMesh iso = test::buildKeepingWinding (v, m.faces());
    GeodesicRingExtractor ex (iso);
    EXPECT_FALSE (ex.compute (iso.numVertices() - 1, Eigen::Vector3d::UnitZ(), kp));
    EXPECT_NE (kp.reason.find ("isolated"), std::string::npos);
    // Still usable afterwards.
    EXPECT_TRUE (ex.compute (60, Eigen::Vector3d::UnitZ(), kp)) << kp.reason;
  }
  {
    // Empty mesh.
    const mesh::TriangleMesh empty;
    GeodesicRingExtractor ex (empty);
    EXPECT_FALSE (ex.compute (0, Eigen::Vector3d::UnitZ(), kp));
  }
}

TEST (GeodesicRings, DefaultSupportIsFivePercentOfTheDiagonal)
{
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 40);
  GeodesicRingExtractor ex (m);
  EXPECT_DOUBLE_EQ (ex.supportRadius(), 0.05 * m.boundingBoxDiagonal());
  KeypointRings kp;
  ASSERT_TRUE (ex.compute (test::closestVertex (m, Eigen::Vector3d::Zero()), kp));
  EXPECT_DOUBLE_EQ (kp.support_radius, 0.05 * std::sqrt (8.0));
}

} // namespace
} // namespace geodesic
} // namespace pcl_mchmm
