#include <pcl_mchmm/geodesic/fast_marching.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <gtest/gtest.h>

#include "geodesic_test_utils.h"

#include <cmath>
#include <cstdio>
#include <limits>

namespace pcl_mchmm {
namespace geodesic {
namespace {

struct ErrorStats {
  double mean_rel = 0.0; ///< mean |d - truth| / truth
  double max_abs = 0.0;
  double max_rel = 0.0;
  int count = 0;
};

/// Error of `d` against `truth(v)` over the vertices with truth in (min_truth,
/// max_truth].
template <typename Truth>
ErrorStats
compare (const mesh::TriangleMesh& m,
         const std::vector<double>& d,
         Truth truth,
         double min_truth,
         double max_truth)
{
  ErrorStats s;
  for (int v = 0; v < m.numVertices(); ++v) {
    const double t = truth (v);
    if (!(t > min_truth && t <= max_truth))
      continue;
    EXPECT_TRUE (std::isfinite (d[v]))
        << "vertex " << v << " not reached (truth " << t << ")";
    const double err = std::abs (d[v] - t);
    s.mean_rel += err / t;
    s.max_abs = std::max (s.max_abs, err);
    s.max_rel = std::max (s.max_rel, err / t);
    ++s.count;
  }
  if (s.count > 0)
    s.mean_rel /= s.count;
  return s;
}

TEST (TriangleUpdate, PlaneWaveIsExact)
{
  // A plane wave T(x) = T0 + w . x is reproduced exactly when its direction lies inside
  // the face.
  const Eigen::Vector2d c (0.0, 0.0), a (1.0, 0.2), b (0.3, 1.1);
  const Eigen::Vector2d w =
      Eigen::Vector2d (-1.0, -0.9).normalized(); // arrives from inside the angle at C
  const double t0 = 5.0;
  const double ta = t0 - w.dot (c - a),
               tb = t0 - w.dot (c - b); // T(x) = t0 + w.(x - c) read at a, b
  const double cos_c = (a - c).dot (b - c) / ((a - c).norm() * (b - c).norm());
  const double tc =
      FastMarching::triangleUpdate (ta, tb, (b - c).norm(), (a - c).norm(), cos_c);
  EXPECT_NEAR (tc, t0, 1e-12);
  // Same with A and B swapped.
  EXPECT_NEAR (
      FastMarching::triangleUpdate (tb, ta, (a - c).norm(), (b - c).norm(), cos_c),
      t0,
      1e-12);
  // A wave from outside the face falls back to the edge update.
  const double far = FastMarching::triangleUpdate (0.0, 10.0, 1.0, 1.0, 0.5);
  EXPECT_DOUBLE_EQ (far, 1.0);
}

TEST (TriangleUpdate, PointSourceIsExact)
{
  // A point source S beyond AB: T(A) = |SA|, T(B) = |SB| give T(C) = |SC| exactly, in
  // either order, where the plane-wave update errs by the front's curvature.
  const Eigen::Vector2d c (0.0, 0.0), a (1.0, 0.2), b (0.3, 1.1), s (1.6, 1.9);
  const double ta = (s - a).norm(), tb = (s - b).norm();
  const double cos_c = (a - c).dot (b - c) / ((a - c).norm() * (b - c).norm());
  const double la = (a - c).norm(), lb = (b - c).norm();
  EXPECT_NEAR (
      FastMarching::pointSourceUpdate (ta, tb, lb, la, cos_c), s.norm(), 1e-12);
  EXPECT_NEAR (
      FastMarching::pointSourceUpdate (tb, ta, la, lb, cos_c), s.norm(), 1e-12);
  const double plane = FastMarching::triangleUpdate (ta, tb, lb, la, cos_c);
  EXPECT_GT (std::abs (plane - s.norm()), 1e-3);
  // A source whose ray to C misses AB (here beyond A's side): the plane-wave value.
  const Eigen::Vector2d off (3.0, -0.5);
  const double oa = (off - a).norm(), ob = (off - b).norm();
  EXPECT_DOUBLE_EQ (FastMarching::pointSourceUpdate (oa, ob, lb, la, cos_c),
                    FastMarching::triangleUpdate (oa, ob, lb, la, cos_c));
  // Circles about A and B that do not meet (|T(A) - T(B)| > |AB|): the same.
  EXPECT_DOUBLE_EQ (FastMarching::pointSourceUpdate (0.0, 10.0, 1.0, 1.0, 0.5),
                    FastMarching::triangleUpdate (0.0, 10.0, 1.0, 1.0, 0.5));
}

TEST (FastMarching, RegularPlaneMatchesEuclidean)
{
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 40);
  const int src = test::closestVertex (m, Eigen::Vector3d::Zero());
  FastMarching fmm;
  std::vector<double> d;
  ASSERT_TRUE (fmm.compute (m, src, 0.9, d));
  const auto truth = [&] (int v) { return (m.vertex (v) - m.vertex (src)).norm(); };
  const ErrorStats s = compare (m, d, truth, 0.25, 0.8);
  std::printf (
      "[ regular plane ] mean rel %.4f%%, max rel %.4f%%, max abs %.2e (%d vertices)\n",
      100 * s.mean_rel,
      100 * s.max_rel,
      s.max_abs,
      s.count);
  // The point-source update is exact on a plane (the plane-wave update's first-order
  // error decays like (h / r) log(r / h): 1.5% mean here, r / h = 5..16).
  EXPECT_GT (s.count, 700);
  EXPECT_LT (s.max_abs, 1e-12);
  // FMM never undershoots the Euclidean distance by more than round-off on a plane.
  for (int v = 0; v < m.numVertices(); ++v) {
    if (std::isfinite (d[v])) {
      EXPECT_GE (d[v], truth (v) - 1e-9);
    }
  }
  // Stop distance: everything beyond is +inf, everything final is <= stop.
  for (int v = 0; v < m.numVertices(); ++v) {
    if (std::isfinite (d[v])) {
      EXPECT_LE (d[v], 0.9);
    }
    if (truth (v) > 0.95) {
      EXPECT_FALSE (std::isfinite (d[v]));
    }
  }
}

TEST (FastMarching, AcceptedVerticesAreTheFiniteOnes)
{
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 40, 0.3, 3);
  const int src = test::closestVertex (m, Eigen::Vector3d::Zero());
  FastMarching fmm;
  std::vector<double> d;
  for (const double stop : {0.0, 0.3, 0.7}) {
    ASSERT_TRUE (fmm.compute (m, src, stop, d));
    const std::vector<int>& accepted = fmm.acceptedVertices();
    ASSERT_FALSE (accepted.empty());
    EXPECT_EQ (accepted.front(), src);
    std::vector<char> listed (m.numVertices(), 0);
    for (std::size_t i = 0; i < accepted.size(); ++i) {
      const int v = accepted[i];
      EXPECT_FALSE (listed[v]) << "vertex " << v << " accepted twice";
      listed[v] = 1;
      EXPECT_LE (d[v], stop);
    }
    // Exactly the finite values are listed: the tentative front was reset to +inf.
    int finite = 0;
    for (int v = 0; v < m.numVertices(); ++v) {
      finite += std::isfinite (d[v]);
      EXPECT_EQ (static_cast<bool> (listed[v]), std::isfinite (d[v])) << "vertex " << v;
    }
    EXPECT_EQ (finite, static_cast<int> (accepted.size()));
    EXPECT_EQ (fmm.stats().accepted, finite);
  }
}

TEST (FastMarching, PlaneWaveUpdateConvergesOnAPointSource)
{
  // KS98's plane-wave update is first order for a point source: halving h (at fixed r)
  // must shrink the error markedly.
  double previous = 1.0;
  FastMarchingSettings plane_wave;
  plane_wave.point_source = false;
  for (int n : {40, 80, 160}) {
    const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, n);
    const int src = test::closestVertex (m, Eigen::Vector3d::Zero());
    FastMarching fmm (plane_wave);
    std::vector<double> d;
    ASSERT_TRUE (fmm.compute (m, src, 0.9, d));
    const auto truth = [&] (int v) { return (m.vertex (v) - m.vertex (src)).norm(); };
    const ErrorStats s = compare (m, d, truth, 0.5, 0.8);
    std::printf ("[ convergence ] n = %d: mean rel %.4f%%\n", n, 100 * s.mean_rel);
    EXPECT_LT (s.mean_rel, 0.7 * previous);
    previous = s.mean_rel;
  }
}

TEST (FastMarching, PlaneWaveIsReproduced)
{
  // Sources on the left border with values of a plane wave T = w . x: KS98 updates are
  // exact for plane waves wherever causality holds, with unfolding also on obtuse
  // (jittered) meshes; without unfolding the obtuse corners fall back to edge updates
  // and the error is two orders of magnitude larger.
  const double angle = 0.46;
  const Eigen::Vector3d w (std::cos (angle), std::sin (angle), 0.0);
  for (double jitter : {0.0, 0.3})
    for (bool unfold : {true, false}) {
      const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 40, jitter, 3);
      std::vector<int> src;
      std::vector<double> val;
      for (int v = 0; v < m.numVertices(); ++v)
        if (m.vertex (v).x() < -0.999) {
          src.push_back (v);
          val.push_back (w.dot (m.vertex (v)) + 2.0);
        }
      FastMarchingSettings fs;
      fs.unfold_obtuse = unfold;
      fs.point_source = false; // the update that is exact for plane waves
      FastMarching fmm (fs);
      std::vector<double> d;
      ASSERT_TRUE (fmm.compute (m, src, val, 100.0, d));
      double sum = 0.0;
      int count = 0;
      for (int v = 0; v < m.numVertices(); ++v) {
        const Eigen::Vector3d& p = m.vertex (v);
        if (p.y() < -1.0 + std::tan (angle) * (p.x() + 1.0) + 0.1)
          continue; // outside the domain of dependence of the left border (influenced
                    // by the bottom border)
        sum += std::abs (d[v] - (w.dot (p) + 2.0));
        ++count;
      }
      const double mean = sum / count;
      std::printf ("[ plane wave ] jitter %.1f, unfolding %d: mean abs error %.2e\n",
                   jitter,
                   unfold,
                   mean);
      if (unfold || jitter == 0.0) {
        EXPECT_LT (mean, 3e-4);
      }
      else {
        EXPECT_GT (mean, 1e-2);
      }
    }
}

/// Plane with obtuse triangles: jittered, or sheared so that half of the angles are
/// obtuse.
void
planeWithAndWithoutUnfolding (const mesh::TriangleMesh& m,
                              const char* name,
                              double* err_on,
                              double* err_off)
{
  const int src = test::closestVertex (m, Eigen::Vector3d::Zero());
  const auto truth = [&] (int v) { return (m.vertex (v) - m.vertex (src)).norm(); };
  std::vector<double> d_on, d_off;
  FastMarchingSettings on, off;
  off.unfold_obtuse = false;
  FastMarching fmm_on (on), fmm_off (off);
  ASSERT_TRUE (fmm_on.compute (m, src, 0.8, d_on));
  ASSERT_TRUE (fmm_off.compute (m, src, 0.8, d_off));
  const ErrorStats s_on = compare (m, d_on, truth, 0.25, 0.6);
  const ErrorStats s_off = compare (m, d_off, truth, 0.25, 0.6);
  std::printf ("[ %s ] with unfolding: mean rel %.4f%%, max rel %.4f%% (%d obtuse "
               "updates, %d unfolded, "
               "%d fallbacks); without: mean rel %.4f%%, max rel %.4f%%\n",
               name,
               100 * s_on.mean_rel,
               100 * s_on.max_rel,
               fmm_on.stats().obtuse_updates,
               fmm_on.stats().unfold_success,
               fmm_on.stats().unfold_fallback,
               100 * s_off.mean_rel,
               100 * s_off.max_rel);
  EXPECT_GT (fmm_on.stats().unfold_success, 0);
  *err_on = s_on.mean_rel;
  *err_off = s_off.mean_rel;
}

TEST (FastMarching, JitteredPlaneUnfoldingHelps)
{
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 40, 0.35, 7);
  double on = 0, off = 0;
  planeWithAndWithoutUnfolding (m, "jittered plane", &on, &off);
  EXPECT_LT (on, 0.025);
  EXPECT_LT (on, 0.6 * off);
}

TEST (FastMarching, ShearedPlaneUnfoldingHelps)
{
  const mesh::TriangleMesh grid = mesh::makeGridPlane (1.5, 60);
  std::vector<Eigen::Vector3d> v = grid.vertices();
  for (auto& p : v)
    p.x() += 0.8 * p.y(); // shear: half of the right angles become obtuse (~129 deg)
  const mesh::TriangleMesh m = test::buildKeepingWinding (v, grid.faces());
  double on = 0, off = 0;
  planeWithAndWithoutUnfolding (m, "sheared plane", &on, &off);
  EXPECT_LT (on, 0.025);
  EXPECT_LT (on, 0.5 * off); // the edge fallback at obtuse corners is markedly worse
}

TEST (FastMarching, SphereMatchesGreatCircle)
{
  const double R = 1.0;
  const mesh::TriangleMesh m = mesh::makeIcosphere (R, 5);
  const int src = 0;
  const Eigen::Vector3d n0 = m.vertex (src).normalized();
  const auto truth = [&] (int v) {
    return R * std::acos (
                   std::max (-1.0, std::min (1.0, n0.dot (m.vertex (v).normalized()))));
  };
  for (const bool point_source : {true, false}) {
    FastMarchingSettings fs;
    fs.point_source = point_source;
    FastMarching fmm (fs);
    std::vector<double> d;
    ASSERT_TRUE (fmm.compute (m, src, 2.0, d));
    const ErrorStats s = compare (m, d, truth, 0.25, 1.5);
    std::printf (
        "[ sphere ] %s update: mean rel %.4f%%, max rel %.4f%% (%d vertices)\n",
        point_source ? "point-source" : "plane-wave",
        100 * s.mean_rel,
        100 * s.max_rel,
        s.count);
    EXPECT_GT (s.count, 3000);
    // The point-source update is exact on each face's plane, so what is left is the
    // curvature of the sphere across a face: 20x smaller than the plane-wave error.
    EXPECT_LT (s.mean_rel, point_source ? 0.002 : 0.02);
    EXPECT_LT (s.max_rel, point_source ? 0.005 : 0.06);
  }
}

TEST (FastMarching, CylinderMatchesUnrolledDistance)
{
  const double R = 1.0;
  const int around = 128;
  const mesh::TriangleMesh m = mesh::makeCylinder (R, 2.0, around, 80);
  const int src = test::closestVertex (m, Eigen::Vector3d (R, 0.0, 0.0));
  FastMarching fmm;
  std::vector<double> d;
  ASSERT_TRUE (fmm.compute (m, src, 2.5, d));
  const Eigen::Vector3d ps = m.vertex (src);
  // The polygonal tube has circumference 2 n R sin(pi/n): unroll with that effective
  // radius.
  const double r_eff = around * R * std::sin (M_PI / around) / M_PI;
  const auto truth = [&] (int v) {
    const Eigen::Vector3d& p = m.vertex (v);
    double dphi = std::atan2 (p.y(), p.x()) - std::atan2 (ps.y(), ps.x());
    dphi = std::remainder (dphi, 2.0 * M_PI);
    return std::hypot (r_eff * dphi, p.z() - ps.z());
  };
  const ErrorStats s = compare (m, d, truth, 0.25, 1.8);
  std::printf ("[ cylinder ] mean rel %.4f%%, max rel %.4f%% (%d vertices)\n",
               100 * s.mean_rel,
               100 * s.max_rel,
               s.count);
  // Max error along the anti-diagonal of this one-diagonal-direction grid: there the
  // KS98 plane-wave update of a curved (point-source) front is worst; it decays as 1/r
  // (4.5 % at r = 1..1.8).
  EXPECT_GT (s.count, 1000);
  EXPECT_LT (s.mean_rel, 0.025);
  EXPECT_LT (s.max_rel, 0.11);
}

TEST (FastMarching, FrontGoesAroundAHole)
{
  // Square hole [-0.2, 0.2] x [-0.1, 0.1] (on grid lines, spacing 0.025); source below
  // it.
  const double x0 = -0.2, x1 = 0.2, y0 = -0.1, y1 = 0.1;
  const mesh::TriangleMesh m =
      test::punchSquareHole (mesh::makeGridPlane (1.0, 80), x0, x1, y0, y1);
  ASSERT_GT (m.diagnostics().boundary_edges, 0u);
  const int src = test::closestVertex (m, Eigen::Vector3d (0.0, -0.3, 0.0));
  FastMarching fmm;
  std::vector<double> d;
  ASSERT_TRUE (fmm.compute (m, src, 1.2, d));
  const Eigen::Vector2d s2 = m.vertex (src).head<2>();
  int behind = 0;
  double worst_rel = 0.0, mean_rel = 0.0;
  int count = 0;
  for (int v = 0; v < m.numVertices(); ++v) {
    if (m.vertexFaces().degree (v) == 0)
      continue; // vertices of the removed interior
    const Eigen::Vector2d p = m.vertex (v).head<2>();
    const double truth = test::distanceAroundSquare (s2, p, x0, x1, y0, y1);
    if (!(truth > 0.1 && truth < 0.9))
      continue;
    ASSERT_TRUE (std::isfinite (d[v])) << "vertex behind the hole not reached";
    const double rel = std::abs (d[v] - truth) / truth;
    worst_rel = std::max (worst_rel, rel);
    mean_rel += rel;
    ++count;
    if (truth > (p - s2).norm() + 0.05) {
      ++behind;
      EXPECT_GT (d[v], (p - s2).norm() + 0.03); // the front went around, not through
    }
  }
  mean_rel /= count;
  std::printf ("[ holed plane ] mean rel %.4f%%, max rel %.4f%% (%d vertices, %d "
               "shadowed by the hole)\n",
               100 * mean_rel,
               100 * worst_rel,
               count,
               behind);
  EXPECT_GT (behind, 50);
  EXPECT_LT (mean_rel, 0.01);
  EXPECT_LT (worst_rel, 0.04);
}

TEST (FastMarching, MultipleSourcesWithInitialValues)
{
  // Two sources with offsets: T = min(|x - a| + 0.1, |x - b|) on a plane
  // (approximately).
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 40);
  const int a = test::closestVertex (m, Eigen::Vector3d (-0.5, 0.0, 0.0));
  const int b = test::closestVertex (m, Eigen::Vector3d (0.5, 0.0, 0.0));
  FastMarching fmm;
  std::vector<double> d;
  ASSERT_TRUE (
      fmm.compute (m, std::vector<int>{a, b}, std::vector<double>{0.1, 0.0}, 10.0, d));
  EXPECT_DOUBLE_EQ (d[a], 0.1);
  EXPECT_DOUBLE_EQ (d[b], 0.0);
  double worst = 0.0;
  for (int v = 0; v < m.numVertices(); ++v) {
    const double t = std::min ((m.vertex (v) - m.vertex (a)).norm() + 0.1,
                               (m.vertex (v) - m.vertex (b)).norm());
    worst = std::max (worst, std::abs (d[v] - t));
  }
  EXPECT_LT (worst, 0.03);
}

TEST (FastMarching, BadInput)
{
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 4);
  FastMarching fmm;
  std::vector<double> d;
  std::string error;
  EXPECT_FALSE (fmm.compute (m, -1, 1.0, d, &error));
  EXPECT_FALSE (error.empty());
  EXPECT_EQ (d.size(), static_cast<std::size_t> (m.numVertices()));
  EXPECT_FALSE (fmm.compute (m, m.numVertices(), 1.0, d, &error));
  EXPECT_FALSE (
      fmm.compute (m, 0, std::numeric_limits<double>::quiet_NaN(), d, &error));
  EXPECT_FALSE (
      fmm.compute (m, std::vector<int>{0}, std::vector<double>{-1.0}, 1.0, d, &error));
  EXPECT_FALSE (fmm.compute (
      m, std::vector<int>{0, 1}, std::vector<double>{0.0}, 1.0, d, &error));
  EXPECT_FALSE (
      fmm.compute (m, std::vector<int>{}, std::vector<double>{}, 1.0, d, &error));
  // An isolated vertex as source: only itself is reached.
  std::vector<Eigen::Vector3d> v = m.vertices();
  v.emplace_back (5.0, 5.0, 0.0);
  const mesh::TriangleMesh iso = test::buildKeepingWinding (v, m.faces());
  ASSERT_TRUE (fmm.compute (iso, iso.numVertices() - 1, 10.0, d, &error));
  EXPECT_EQ (d.back(), 0.0);
  EXPECT_FALSE (std::isfinite (d[0]));
}

} // namespace
} // namespace geodesic
} // namespace pcl_mchmm
