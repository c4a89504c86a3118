// Curvature and shape index against analytic surfaces (method.md §3.3-3.4).
//
// Measured shape-index RMSE against the analytic truth (Curvature.NoiseTable prints it;
// the bounds in kNoiseCases are these values x 1.05 + 0.003). Meshes: icosphere R = 2,
// subdivision 4 (R = 13 mr); open cylinder R = 1, 96 x 64 (R = 14 mr, |z| < 1.4
// scored); saddle z = (x^2 - y^2)/2 on a jittered 64^2 grid over [-1, 1]^2 (|x|, |y| <
// 0.6 scored); torus R = 2, r = 0.75, 128 x 48 (r = 6.7 mr). Noise: i.i.d. Gaussian per
// coordinate, sigma = factor x the clean mean edge length, seed 42. The fit radius is a
// multiple of the *noisy* mesh's mean edge length (which grows with the noise: x1.2 at
// 0.5), and the truth is taken at the clean vertex positions. Quadric = default
// settings (6-parameter fit, smoothed initial normal, one re-fit); Rusinkiewicz and
// Meyer use the 1-ring. SI RMSE can exceed 1 where the sign flips (SI in [-1, 1]).
//
//   surface   sigma/mr | Quadric r=2mr | Quadric r=4mr | Rusinkiewicz | Meyer
//   sphere        0.00 |        0.0001 |        0.0002 |       0.0043 | 0.0000
//   sphere        0.10 |        0.4989 |        0.0535 |       0.4597 | 0.9711
//   sphere        0.25 |        0.8023 |        0.1005 |       0.8561 | 1.0703
//   sphere        0.50 |        0.7854 |        0.0849 |       1.0619 | 1.1384
//   cylinder      0.00 |        0.0000 |        0.0001 |       0.0000 | 0.0000
//   cylinder      0.10 |        0.4203 |        0.0684 |       0.4472 | 0.6420
//   cylinder      0.25 |        0.5734 |        0.1265 |       0.6040 | 0.6996
//   cylinder      0.50 |        0.5582 |        0.1141 |       0.7096 | 0.7766
//   saddle        0.00 |        0.0011 |        0.0011 |       0.0180 | 0.0173
//   saddle        0.10 |        0.4568 |        0.0981 |       0.4660 | 0.5328
//   saddle        0.25 |        0.4959 |        0.1691 |       0.4942 | 0.5860
//   saddle        0.50 |        0.4689 |        0.1493 |       0.5658 | 0.6632
//   torus         0.00 |        0.0042 |        0.0089 |       0.0008 | 0.0003
//   torus         0.10 |        0.2523 |        0.0306 |       0.2840 | 0.5730
//   torus         0.25 |        0.4238 |        0.0560 |       0.5120 | 0.6652
//   torus         0.50 |        0.4062 |        0.0550 |       0.6735 | 0.7519
//
// Reading: on clean meshes every estimator is within 0.02. With noise of 0.1 mr or
// more, 1-ring estimators (and the quadric at the default 2 mr) are dominated by noise
// on meshes this fine; the quadric at r = 4 mr keeps SI RMSE <= 0.17 up to 0.5 mr. Use
// radius_factor 3..4 on noisy data.

#include <pcl_mchmm/geometry/curvature.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

namespace {

using pcl_mchmm::geometry::computeCurvature;
using pcl_mchmm::geometry::CurvatureField;
using pcl_mchmm::geometry::CurvatureMethod;
using pcl_mchmm::geometry::CurvatureSettings;
using pcl_mchmm::geometry::shapeIndex;
using pcl_mchmm::mesh::TriangleMesh;

const char*
methodName (CurvatureMethod m)
{
  return m == CurvatureMethod::Quadric        ? "Quadric"
         : m == CurvatureMethod::Rusinkiewicz ? "Rusink."
                                              : "Meyer";
}

/// An analytic test surface: the clean mesh, which vertices to score (away from
/// borders), and the true principal curvatures (k1 >= k2, convex positive) of each
/// clean vertex.
struct Surface {
  std::string name;
  TriangleMesh mesh;
  std::function<bool (const Eigen::Vector3d&)> interior;
  std::function<void (const Eigen::Vector3d&, double&, double&)> truth;
};

Surface
sphere ()
{
  return {"sphere",
          pcl_mchmm::mesh::makeIcosphere (2.0, 4),
          [] (const Eigen::Vector3d&) { return true; },
          [] (const Eigen::Vector3d&, double& k1, double& k2) { k1 = k2 = 0.5; }};
}

Surface
cylinder ()
{
  return {"cylinder",
          pcl_mchmm::mesh::makeCylinder (1.0, 2.0, 96, 64),
          [] (const Eigen::Vector3d& p) { return std::abs (p.z()) < 1.4; },
          [] (const Eigen::Vector3d&, double& k1, double& k2) {
            k1 = 1.0;
            k2 = 0.0;
          }};
}

/// z = (x^2 - y^2) / 2 with normals towards +z. With upward normal the textbook mean
/// curvature is H = (y^2 - x^2) / (2 (1 + r^2)^1.5); convex-positive flips its sign. K
/// = -1 / (1 + r^2)^2.
Surface
saddle ()
{
  auto f = [] (double x, double y) { return 0.5 * (x * x - y * y); };
  return {"saddle",
          pcl_mchmm::mesh::makeHeightField (1.0, 64, f, 0.2, 7),
          [] (const Eigen::Vector3d& p) {
            return std::abs (p.x()) < 0.6 && std::abs (p.y()) < 0.6;
          },
          [] (const Eigen::Vector3d& p, double& k1, double& k2) {
            const double x = p.x(), y = p.y(), q = 1.0 + x * x + y * y;
            const double h = (x * x - y * y) / (2.0 * std::pow (q, 1.5)),
                         g = -1.0 / (q * q);
            const double d = std::sqrt (std::max (h * h - g, 0.0));
            k1 = h + d;
            k2 = h - d;
          }};
}

/// Torus R = 2, r = 0.75: meridian curvature 1/r, parallel curvature cos(v) / (R + r
/// cos(v)), both convex-positive for outward normals (outer equator convex, inner
/// equator a saddle).
Surface
torus ()
{
  return {"torus",
          pcl_mchmm::mesh::makeTorus (2.0, 0.75, 128, 48),
          [] (const Eigen::Vector3d&) { return true; },
          [] (const Eigen::Vector3d& p, double& k1, double& k2) {
            const double rho = std::hypot (p.x(), p.y());
            const double v = std::atan2 (p.z(), rho - 2.0);
            k1 = 1.0 / 0.75;
            k2 = std::cos (v) / (2.0 + 0.75 * std::cos (v));
          }};
}

struct Stats {
  double si_rmse = 0.0, k_rmse = 0.0, si_mean = 0.0, k1_mean = 0.0, k2_mean = 0.0;
  int count = 0, failed = 0;
};

/// Scores `field` (computed on a possibly noisy copy) against the truth at the clean
/// vertex positions.
Stats
score (const Surface& s, const CurvatureField& field)
{
  Stats st;
  double se_si = 0.0, se_k = 0.0;
  for (int v = 0; v < s.mesh.numVertices(); ++v) {
    const Eigen::Vector3d& p = s.mesh.vertex (v);
    if (!s.interior (p))
      continue;
    double t1, t2;
    s.truth (p, t1, t2);
    const double si = shapeIndex (t1, t2);
    se_si += (field.shape_index[v] - si) * (field.shape_index[v] - si);
    se_k += 0.5 * ((field.k1[v] - t1) * (field.k1[v] - t1) +
                   (field.k2[v] - t2) * (field.k2[v] - t2));
    st.si_mean += field.shape_index[v];
    st.k1_mean += field.k1[v];
    st.k2_mean += field.k2[v];
    st.failed += field.valid[v] == 0;
    ++st.count;
  }
  st.si_rmse = std::sqrt (se_si / st.count);
  st.k_rmse = std::sqrt (se_k / st.count);
  st.si_mean /= st.count;
  st.k1_mean /= st.count;
  st.k2_mean /= st.count;
  return st;
}

CurvatureField
run (const TriangleMesh& mesh,
     CurvatureMethod method,
     int threads = 1,
     double radius_factor = 2.0)
{
  CurvatureSettings settings;
  settings.method = method;
  settings.num_threads = threads;
  settings.radius_factor = radius_factor;
  CurvatureField field;
  std::string error;
  EXPECT_TRUE (computeCurvature (mesh, settings, field, &error)) << error;
  return field;
}

void
expectFinite (const CurvatureField& f)
{
  for (std::size_t v = 0; v < f.k1.size(); ++v) {
    ASSERT_TRUE (std::isfinite (f.k1[v]) && std::isfinite (f.k2[v]) &&
                 std::isfinite (f.shape_index[v]))
        << "vertex " << v;
    ASSERT_GE (f.k1[v], f.k2[v]);
    ASSERT_TRUE (f.normals[v].allFinite());
  }
}

// --- shape index
// ---------------------------------------------------------------------------------------

TEST (ShapeIndex, KoenderinkTable)
{
  EXPECT_NEAR (shapeIndex (1.0, 1.0), 1.0, 1e-15);                     // cap
  EXPECT_NEAR (shapeIndex (1.0, std::tan (M_PI / 8.0)), 0.75, 1e-12);  // dome
  EXPECT_NEAR (shapeIndex (1.0, 0.0), 0.5, 1e-15);                     // ridge
  EXPECT_NEAR (shapeIndex (1.0, -std::tan (M_PI / 8.0)), 0.25, 1e-12); // saddle ridge
  EXPECT_NEAR (shapeIndex (1.0, -1.0), 0.0, 1e-15); // symmetric saddle
  EXPECT_NEAR (shapeIndex (std::tan (M_PI / 8.0), -1.0), -0.25, 1e-12);  // saddle rut
  EXPECT_NEAR (shapeIndex (0.0, -1.0), -0.5, 1e-15);                     // rut
  EXPECT_NEAR (shapeIndex (-std::tan (M_PI / 8.0), -1.0), -0.75, 1e-12); // trough
  EXPECT_NEAR (shapeIndex (-1.0, -1.0), -1.0, 1e-15);                    // cup
  EXPECT_EQ (shapeIndex (0.0, 0.0), 0.0);                                // planar point
  // Scale invariant, argument order irrelevant, sign flip negates.
  EXPECT_DOUBLE_EQ (shapeIndex (3.0, 1.0), shapeIndex (0.3, 0.1));
  EXPECT_DOUBLE_EQ (shapeIndex (1.0, 3.0), shapeIndex (3.0, 1.0));
  EXPECT_DOUBLE_EQ (shapeIndex (-1.0, -3.0), -shapeIndex (3.0, 1.0));
  EXPECT_EQ (shapeIndex (NAN, 1.0), 0.0);
}

// --- clean analytic surfaces
// ---------------------------------------------------------------------------

TEST (Curvature, SphereConvexPositiveAndFlipped)
{
  const Surface s = sphere();
  for (CurvatureMethod m : {CurvatureMethod::Quadric,
                            CurvatureMethod::Rusinkiewicz,
                            CurvatureMethod::Meyer}) {
    SCOPED_TRACE (methodName (m));
    const CurvatureField f = run (s.mesh, m);
    expectFinite (f);
    EXPECT_EQ (f.failed_vertices, 0);
    const Stats st = score (s, f);
    EXPECT_NEAR (st.k1_mean, 0.5, 0.01);
    EXPECT_NEAR (st.k2_mean, 0.5, 0.01);
    EXPECT_LT (st.k_rmse, 0.02);
    EXPECT_GT (st.si_mean, 0.99);
    EXPECT_LT (st.si_rmse, 0.02);

    TriangleMesh flipped = s.mesh;
    flipped.flipOrientation();
    const CurvatureField g = run (flipped, m);
    double si_mean = 0.0, k_mean = 0.0;
    for (int v = 0; v < flipped.numVertices(); ++v) {
      si_mean += g.shape_index[v];
      k_mean += 0.5 * (g.k1[v] + g.k2[v]);
      // The sign flips exactly: k1(flipped) = -k2(original).
      EXPECT_NEAR (g.k1[v], -f.k2[v], 1e-9);
      EXPECT_NEAR (g.shape_index[v], -f.shape_index[v], 1e-9);
    }
    EXPECT_LT (si_mean / flipped.numVertices(), -0.99);
    EXPECT_NEAR (k_mean / flipped.numVertices(), -0.5, 0.01);
  }
}

TEST (Curvature, QuadricNormalsMatchSphere)
{
  const TriangleMesh mesh = pcl_mchmm::mesh::makeIcosphere (2.0, 4);
  const CurvatureField f = run (mesh, CurvatureMethod::Quadric);
  double worst = 0.0;
  for (int v = 0; v < mesh.numVertices(); ++v) {
    EXPECT_NEAR (f.normals[v].norm(), 1.0, 1e-12);
    worst = std::max (
        worst,
        std::acos (std::min (1.0, f.normals[v].dot (mesh.vertex (v).normalized()))));
  }
  EXPECT_LT (worst, 1e-3); // radians; outward and radial
}

TEST (Curvature, CylinderRidge)
{
  const Surface s = cylinder();
  for (CurvatureMethod m : {CurvatureMethod::Quadric,
                            CurvatureMethod::Rusinkiewicz,
                            CurvatureMethod::Meyer}) {
    SCOPED_TRACE (methodName (m));
    const CurvatureField f = run (s.mesh, m);
    expectFinite (f);
    const Stats st = score (s, f);
    EXPECT_NEAR (st.k1_mean, 1.0, 0.01);
    EXPECT_NEAR (st.k2_mean, 0.0, 0.01);
    EXPECT_NEAR (st.si_mean, 0.5, 0.01);
    EXPECT_LT (st.si_rmse, 0.01);
    EXPECT_EQ (st.failed, 0);

    // Inside-out cylinder (a rut): k1 ~ 0, k2 ~ -1. Catches ordering by |k| instead of
    // by value (trimesh2's diagonalize_curv), which would give k1 = -1, k2 = 0.
    TriangleMesh flipped = s.mesh;
    flipped.flipOrientation();
    const Stats sf = score (s, run (flipped, m));
    EXPECT_NEAR (sf.k1_mean, 0.0, 0.01);
    EXPECT_NEAR (sf.k2_mean, -1.0, 0.01);
    EXPECT_NEAR (sf.si_mean, -0.5, 0.01);
  }
}

TEST (Curvature, PrincipalDirectionsOfCylinderAndSaddle)
{
  // Quadric fit: k1's direction is the circumferential one on a convex cylinder about
  // z, and y on the saddle z = (x^2 - y^2) / 2 at the origin (k1 = +1, convex-positive:
  // along y the surface bends away from its +z normal).
  const Surface cyl = cylinder();
  const CurvatureField f = run (cyl.mesh, CurvatureMethod::Quadric);
  ASSERT_EQ (f.directions.size(), static_cast<std::size_t> (cyl.mesh.numVertices()));
  double worst = 0.0;
  for (int v = 0; v < cyl.mesh.numVertices(); ++v) {
    const Eigen::Vector3d& p = cyl.mesh.vertex (v);
    if (!cyl.interior (p))
      continue;
    const Eigen::Vector3d around = Eigen::Vector3d (-p.y(), p.x(), 0.0).normalized();
    ASSERT_NEAR (f.directions[v].norm(), 1.0, 1e-9);
    worst = std::max (worst, 1.0 - std::abs (f.directions[v].dot (around)));
  }
  EXPECT_LT (worst, 1e-4); // |cos| > 0.9999: within 0.8 degrees
  const Surface sad = saddle();
  const CurvatureField g = run (sad.mesh, CurvatureMethod::Quadric);
  int origin = 0;
  for (int v = 0; v < sad.mesh.numVertices(); ++v)
    if (sad.mesh.vertex (v).norm() < sad.mesh.vertex (origin).norm())
      origin = v;
  EXPECT_GT (std::abs (g.directions[origin].y()), 0.99);
  // The 1-ring methods give none.
  for (const auto& d : run (cyl.mesh, CurvatureMethod::Rusinkiewicz).directions)
    ASSERT_TRUE (d.isZero());
}

TEST (Curvature, SaddleAtOrigin)
{
  const Surface s = saddle();
  int origin = 0;
  for (int v = 0; v < s.mesh.numVertices(); ++v)
    if (s.mesh.vertex (v).squaredNorm() < s.mesh.vertex (origin).squaredNorm())
      origin = v;
  ASSERT_LT (s.mesh.vertex (origin).head<2>().norm(),
             0.01); // jittered by at most 0.2 spacing
  double t1, t2;
  s.truth (s.mesh.vertex (origin), t1, t2);
  ASSERT_NEAR (t1, 1.0, 1e-4);
  ASSERT_NEAR (t2, -1.0, 1e-4);
  for (CurvatureMethod m : {CurvatureMethod::Quadric,
                            CurvatureMethod::Rusinkiewicz,
                            CurvatureMethod::Meyer}) {
    SCOPED_TRACE (methodName (m));
    const CurvatureField f = run (s.mesh, m);
    expectFinite (f);
    // Quadric fits a quadric to a quadric: exact but for the initial-frame tilt that
    // stays below the re-fit threshold (measured 4e-5); the 1-ring methods are not
    // exact.
    const double tol = m == CurvatureMethod::Quadric ? 2e-4 : 0.1;
    EXPECT_NEAR (f.k1[origin], t1, tol);
    EXPECT_NEAR (f.k2[origin], t2, tol);
    EXPECT_NEAR (f.shape_index[origin], shapeIndex (t1, t2), tol);
    const Stats st = score (s, f);
    EXPECT_LT (st.si_rmse, m == CurvatureMethod::Quadric ? 0.005 : 0.05);
  }
}

TEST (Curvature, TorusAnalytic)
{
  const Surface s = torus();
  for (CurvatureMethod m : {CurvatureMethod::Quadric,
                            CurvatureMethod::Rusinkiewicz,
                            CurvatureMethod::Meyer}) {
    SCOPED_TRACE (methodName (m));
    const CurvatureField f = run (s.mesh, m);
    expectFinite (f);
    const Stats st = score (s, f);
    EXPECT_LT (st.k_rmse, 0.05);
    EXPECT_LT (st.si_rmse, 0.02);
    // Outer equator convex (SI in (0.5, 1)), inner equator a saddle (SI < 0.25).
    for (int v = 0; v < s.mesh.numVertices(); ++v) {
      const Eigen::Vector3d& p = s.mesh.vertex (v);
      if (std::abs (p.z()) > 1e-9)
        continue;
      if (std::hypot (p.x(), p.y()) > 2.0)
        EXPECT_NEAR (f.shape_index[v], shapeIndex (1.0 / 0.75, 1.0 / 2.75), 0.02);
      else
        EXPECT_NEAR (f.shape_index[v], shapeIndex (1.0 / 0.75, -1.0 / 1.25), 0.02);
    }
  }
}

// --- noise
// -----------------------------------------------------------------------------------------------

struct NoiseCase {
  const char* surface;
  double noise; ///< sigma / mean edge length
  CurvatureMethod method;
  double radius_factor; ///< Quadric only
  double si_rmse_bound;
};

// Bounds set slightly above the values measured with the fixed seeds below (see the
// table at the top).
const NoiseCase kNoiseCases[] = {
    {"sphere", 0.0, CurvatureMethod::Quadric, 2.0, 0.004},
    {"sphere", 0.0, CurvatureMethod::Quadric, 4.0, 0.004},
    {"sphere", 0.0, CurvatureMethod::Rusinkiewicz, 2.0, 0.008},
    {"sphere", 0.0, CurvatureMethod::Meyer, 2.0, 0.003},
    {"sphere", 0.1, CurvatureMethod::Quadric, 2.0, 0.527},
    {"sphere", 0.1, CurvatureMethod::Quadric, 4.0, 0.060},
    {"sphere", 0.1, CurvatureMethod::Rusinkiewicz, 2.0, 0.486},
    {"sphere", 0.1, CurvatureMethod::Meyer, 2.0, 1.023},
    {"sphere", 0.25, CurvatureMethod::Quadric, 2.0, 0.846},
    {"sphere", 0.25, CurvatureMethod::Quadric, 4.0, 0.109},
    {"sphere", 0.25, CurvatureMethod::Rusinkiewicz, 2.0, 0.902},
    {"sphere", 0.25, CurvatureMethod::Meyer, 2.0, 1.127},
    {"sphere", 0.5, CurvatureMethod::Quadric, 2.0, 0.828},
    {"sphere", 0.5, CurvatureMethod::Quadric, 4.0, 0.093},
    {"sphere", 0.5, CurvatureMethod::Rusinkiewicz, 2.0, 1.118},
    {"sphere", 0.5, CurvatureMethod::Meyer, 2.0, 1.199},
    {"cylinder", 0.0, CurvatureMethod::Quadric, 2.0, 0.003},
    {"cylinder", 0.0, CurvatureMethod::Quadric, 4.0, 0.004},
    {"cylinder", 0.0, CurvatureMethod::Rusinkiewicz, 2.0, 0.003},
    {"cylinder", 0.0, CurvatureMethod::Meyer, 2.0, 0.003},
    {"cylinder", 0.1, CurvatureMethod::Quadric, 2.0, 0.445},
    {"cylinder", 0.1, CurvatureMethod::Quadric, 4.0, 0.075},
    {"cylinder", 0.1, CurvatureMethod::Rusinkiewicz, 2.0, 0.473},
    {"cylinder", 0.1, CurvatureMethod::Meyer, 2.0, 0.678},
    {"cylinder", 0.25, CurvatureMethod::Quadric, 2.0, 0.606},
    {"cylinder", 0.25, CurvatureMethod::Quadric, 4.0, 0.136},
    {"cylinder", 0.25, CurvatureMethod::Rusinkiewicz, 2.0, 0.638},
    {"cylinder", 0.25, CurvatureMethod::Meyer, 2.0, 0.738},
    {"cylinder", 0.5, CurvatureMethod::Quadric, 2.0, 0.590},
    {"cylinder", 0.5, CurvatureMethod::Quadric, 4.0, 0.123},
    {"cylinder", 0.5, CurvatureMethod::Rusinkiewicz, 2.0, 0.749},
    {"cylinder", 0.5, CurvatureMethod::Meyer, 2.0, 0.819},
    {"saddle", 0.0, CurvatureMethod::Quadric, 2.0, 0.005},
    {"saddle", 0.0, CurvatureMethod::Quadric, 4.0, 0.005},
    {"saddle", 0.0, CurvatureMethod::Rusinkiewicz, 2.0, 0.022},
    {"saddle", 0.0, CurvatureMethod::Meyer, 2.0, 0.022},
    {"saddle", 0.1, CurvatureMethod::Quadric, 2.0, 0.483},
    {"saddle", 0.1, CurvatureMethod::Quadric, 4.0, 0.107},
    {"saddle", 0.1, CurvatureMethod::Rusinkiewicz, 2.0, 0.493},
    {"saddle", 0.1, CurvatureMethod::Meyer, 2.0, 0.563},
    {"saddle", 0.25, CurvatureMethod::Quadric, 2.0, 0.524},
    {"saddle", 0.25, CurvatureMethod::Quadric, 4.0, 0.181},
    {"saddle", 0.25, CurvatureMethod::Rusinkiewicz, 2.0, 0.522},
    {"saddle", 0.25, CurvatureMethod::Meyer, 2.0, 0.619},
    {"saddle", 0.5, CurvatureMethod::Quadric, 2.0, 0.496},
    {"saddle", 0.5, CurvatureMethod::Quadric, 4.0, 0.160},
    {"saddle", 0.5, CurvatureMethod::Rusinkiewicz, 2.0, 0.598},
    {"saddle", 0.5, CurvatureMethod::Meyer, 2.0, 0.700},
    {"torus", 0.0, CurvatureMethod::Quadric, 2.0, 0.008},
    {"torus", 0.0, CurvatureMethod::Quadric, 4.0, 0.013},
    {"torus", 0.0, CurvatureMethod::Rusinkiewicz, 2.0, 0.004},
    {"torus", 0.0, CurvatureMethod::Meyer, 2.0, 0.004},
    {"torus", 0.1, CurvatureMethod::Quadric, 2.0, 0.268},
    {"torus", 0.1, CurvatureMethod::Quadric, 4.0, 0.036},
    {"torus", 0.1, CurvatureMethod::Rusinkiewicz, 2.0, 0.302},
    {"torus", 0.1, CurvatureMethod::Meyer, 2.0, 0.605},
    {"torus", 0.25, CurvatureMethod::Quadric, 2.0, 0.448},
    {"torus", 0.25, CurvatureMethod::Quadric, 4.0, 0.062},
    {"torus", 0.25, CurvatureMethod::Rusinkiewicz, 2.0, 0.541},
    {"torus", 0.25, CurvatureMethod::Meyer, 2.0, 0.702},
    {"torus", 0.5, CurvatureMethod::Quadric, 2.0, 0.430},
    {"torus", 0.5, CurvatureMethod::Quadric, 4.0, 0.061},
    {"torus", 0.5, CurvatureMethod::Rusinkiewicz, 2.0, 0.711},
    {"torus", 0.5, CurvatureMethod::Meyer, 2.0, 0.793},
};

TEST (Curvature, NoiseTable)
{
  const Surface surfaces[] = {sphere(), cylinder(), saddle(), torus()};
  std::printf ("%-9s %-6s %-8s %4s %9s %9s %7s\n",
               "surface",
               "noise",
               "method",
               "r/mr",
               "SI RMSE",
               "k RMSE",
               "failed");
  for (const NoiseCase& c : kNoiseCases) {
    const Surface* s = nullptr;
    for (const Surface& t : surfaces)
      if (t.name == c.surface)
        s = &t;
    ASSERT_NE (s, nullptr);
    const TriangleMesh noisy =
        c.noise > 0.0 ? pcl_mchmm::mesh::addVertexNoise (
                            s->mesh, c.noise * s->mesh.meanEdgeLength(), 42)
                      : s->mesh;
    const CurvatureField f = run (noisy, c.method, 1, c.radius_factor);
    expectFinite (f);
    const Stats st = score (*s, f);
    std::printf ("%-9s %-6.2f %-8s %4.1f %9.4f %9.4f %7d\n",
                 c.surface,
                 c.noise,
                 methodName (c.method),
                 c.method == CurvatureMethod::Quadric ? c.radius_factor : 0.0,
                 st.si_rmse,
                 st.k_rmse,
                 st.failed);
    EXPECT_LT (st.si_rmse, c.si_rmse_bound)
        << c.surface << " noise " << c.noise << " " << methodName (c.method);
  }
}

// --- invariances
// -----------------------------------------------------------------------------------------

TEST (Curvature, ThreadCountInvariance)
{
  const TriangleMesh noisy = pcl_mchmm::mesh::addVertexNoise (torus().mesh, 0.02, 3);
  for (CurvatureMethod m : {CurvatureMethod::Quadric,
                            CurvatureMethod::Rusinkiewicz,
                            CurvatureMethod::Meyer}) {
    SCOPED_TRACE (methodName (m));
    const CurvatureField a = run (noisy, m, 1), b = run (noisy, m, 2);
    ASSERT_EQ (a.k1.size(), b.k1.size());
    const std::size_t n = a.k1.size();
    EXPECT_EQ (0, std::memcmp (a.k1.data(), b.k1.data(), n * sizeof (double)));
    EXPECT_EQ (0, std::memcmp (a.k2.data(), b.k2.data(), n * sizeof (double)));
    EXPECT_EQ (
        0,
        std::memcmp (a.shape_index.data(), b.shape_index.data(), n * sizeof (double)));
    for (std::size_t v = 0; v < n; ++v)
      ASSERT_TRUE (a.normals[v] == b.normals[v]);
  }
}

/// Issue #19: the describer computes the curvature only at the vertices its rings
/// cross. A subset must give exactly the whole-mesh values there, mark what it
/// computed, cost nothing for vertices already done, and refuse an index out of range
/// without touching the field.
TEST (Curvature, SubsetIsBitIdenticalToTheWholeMesh)
{
  const TriangleMesh noisy = pcl_mchmm::mesh::addVertexNoise (torus().mesh, 0.02, 3);
  for (CurvatureMethod m : {CurvatureMethod::Quadric, CurvatureMethod::Rusinkiewicz}) {
    SCOPED_TRACE (methodName (m));
    const CurvatureField whole = run (noisy, m, 2);
    CurvatureSettings settings;
    settings.method = m;
    settings.num_threads = 2;
    CurvatureField part;
    std::vector<int> first, second;
    for (int v = 0; v < noisy.numVertices(); v += 7)
      first.push_back (v);
    for (int v = 0; v < noisy.numVertices(); v += 5)
      second.push_back (v);
    ASSERT_TRUE (computeCurvatureAt (noisy, settings, first, part));
    ASSERT_TRUE (computeCurvatureAt (noisy, settings, second, part));
    int computed = 0;
    for (int v = 0; v < noisy.numVertices(); ++v) {
      const bool wanted = v % 7 == 0 || v % 5 == 0;
      ASSERT_EQ (part.computed[v], wanted ? 1 : 0) << v;
      computed += wanted;
      if (!wanted) {
        EXPECT_EQ (part.shape_index[v], 0.0);
        EXPECT_EQ (part.valid[v], 0);
        continue;
      }
      ASSERT_EQ (part.k1[v], whole.k1[v]) << v;
      ASSERT_EQ (part.k2[v], whole.k2[v]) << v;
      ASSERT_EQ (part.shape_index[v], whole.shape_index[v]) << v;
      ASSERT_TRUE (part.normals[v] == whole.normals[v]) << v;
      ASSERT_TRUE (part.directions[v] == whole.directions[v]) << v;
      ASSERT_EQ (part.valid[v], whole.valid[v]) << v;
    }
    EXPECT_LT (computed, noisy.numVertices() / 2);
    EXPECT_EQ (whole.computed, std::vector<std::uint8_t> (noisy.numVertices(), 1));
    std::string error;
    const CurvatureField before = part;
    EXPECT_FALSE (
        computeCurvatureAt (noisy, settings, {noisy.numVertices()}, part, &error));
    EXPECT_NE (error.find ("not in the mesh"), std::string::npos) << error;
    EXPECT_EQ (part.computed, before.computed);
  }
}

TEST (Curvature, RigidMotionInvariance)
{
  const TriangleMesh noisy = pcl_mchmm::mesh::addVertexNoise (torus().mesh, 0.02, 5);
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.rotate (
      Eigen::AngleAxisd (0.7, Eigen::Vector3d (1.0, -2.0, 0.5).normalized()));
  motion.translation() = Eigen::Vector3d (3.0, -1.5, 10.0);
  TriangleMesh moved = noisy;
  moved.transform (motion);
  for (CurvatureMethod m : {CurvatureMethod::Quadric,
                            CurvatureMethod::Rusinkiewicz,
                            CurvatureMethod::Meyer}) {
    SCOPED_TRACE (methodName (m));
    const CurvatureField a = run (noisy, m), b = run (moved, m);
    for (int v = 0; v < noisy.numVertices(); ++v) {
      ASSERT_NEAR (a.k1[v], b.k1[v], 1e-8) << v;
      ASSERT_NEAR (a.k2[v], b.k2[v], 1e-8) << v;
      ASSERT_NEAR (a.shape_index[v], b.shape_index[v], 1e-8) << v;
      ASSERT_LT ((motion.linear() * a.normals[v] - b.normals[v]).norm(), 1e-8) << v;
    }
  }
}

TEST (Curvature, ScaleCovariance)
{
  const TriangleMesh noisy = pcl_mchmm::mesh::addVertexNoise (torus().mesh, 0.02, 9);
  std::vector<Eigen::Vector3d> scaled = noisy.vertices();
  for (auto& p : scaled)
    p *= 10.0;
  TriangleMesh big;
  ASSERT_TRUE (big.build (scaled, noisy.faces()));
  for (CurvatureMethod m : {CurvatureMethod::Quadric,
                            CurvatureMethod::Rusinkiewicz,
                            CurvatureMethod::Meyer}) {
    SCOPED_TRACE (methodName (m));
    const CurvatureField a = run (noisy, m), b = run (big, m);
    for (int v = 0; v < noisy.numVertices(); ++v) {
      ASSERT_NEAR (a.k1[v], 10.0 * b.k1[v], 1e-8) << v;
      ASSERT_NEAR (a.k2[v], 10.0 * b.k2[v], 1e-8) << v;
      ASSERT_NEAR (a.shape_index[v], b.shape_index[v], 1e-8) << v;
    }
  }
}

// --- settings and bad input
// ------------------------------------------------------------------------------

TEST (Curvature, AbsoluteRadiusAndNoRefinement)
{
  const TriangleMesh mesh = pcl_mchmm::mesh::makeIcosphere (2.0, 4);
  CurvatureSettings settings;
  settings.radius = 0.5; // ~3.6 mean edge lengths
  settings.refine_normals = false;
  CurvatureField f;
  ASSERT_TRUE (computeCurvature (mesh, settings, f));
  EXPECT_DOUBLE_EQ (f.radius, 0.5);
  for (int v = 0; v < mesh.numVertices(); ++v) {
    // A quadric cannot follow the sphere's quartic term: a truncation bias of ~1.4 % at
    // r = R / 4 (measured max 0.0069 with the offset term, 0.0055 through the seed).
    EXPECT_NEAR (f.k1[v], 0.5, 0.008);
    EXPECT_NEAR (f.k2[v], 0.5, 0.008);
    EXPECT_EQ (f.normals[v], mesh.vertexNormals()[v]); // mesh normal when not refined
  }
  // The 5-parameter fit of method.md §3.3 (quadric through the seed) is as accurate on
  // a clean sphere.
  settings.fit_offset = false;
  ASSERT_TRUE (computeCurvature (mesh, settings, f));
  for (int v = 0; v < mesh.numVertices(); ++v)
    EXPECT_NEAR (0.5 * (f.k1[v] + f.k2[v]), 0.5, 0.007);
}

TEST (Curvature, PlanarGuard)
{
  const TriangleMesh plane = pcl_mchmm::mesh::makeGridPlane (1.0, 20, 0.2, 3);
  for (CurvatureMethod m : {CurvatureMethod::Quadric, CurvatureMethod::Rusinkiewicz}) {
    const CurvatureField f = run (plane, m);
    for (int v = 0; v < plane.numVertices(); ++v) {
      EXPECT_NEAR (f.k1[v], 0.0, 1e-9);
      EXPECT_NEAR (f.k2[v], 0.0, 1e-9);
      EXPECT_EQ (f.shape_index[v], 0.0);
      EXPECT_NEAR (f.normals[v].z(), 1.0, 1e-12);
    }
  }
}

TEST (Curvature, BadInputFailsCleanly)
{
  TriangleMesh empty;
  CurvatureField f;
  f.k1.assign (3, 1.0);
  std::string error;
  EXPECT_FALSE (computeCurvature (empty, CurvatureSettings(), f, &error));
  EXPECT_NE (error.find ("empty"), std::string::npos);
  EXPECT_TRUE (f.k1.empty());

  const TriangleMesh mesh = pcl_mchmm::mesh::makeIcosphere (1.0, 1);
  CurvatureSettings bad;
  bad.radius = -1.0;
  EXPECT_FALSE (computeCurvature (mesh, bad, f, &error));
  bad = CurvatureSettings();
  bad.radius_factor = 0.0;
  EXPECT_FALSE (computeCurvature (mesh, bad, f, &error));
  bad.radius_factor = NAN;
  EXPECT_FALSE (computeCurvature (mesh, bad, f, &error));
  bad = CurvatureSettings();
  bad.planar_guard = -1.0;
  EXPECT_FALSE (computeCurvature (mesh, bad, f, &error));
  EXPECT_FALSE (error.empty());
}

TEST (Curvature, IsolatedAndSingularVerticesAreCounted)
{
  // An icosphere, plus a lone triangle (3 vertices: the 5-parameter quadric is singular
  // there) and an isolated vertex (no faces at all).
  const TriangleMesh sphere_mesh = pcl_mchmm::mesh::makeIcosphere (1.0, 2);
  std::vector<Eigen::Vector3d> v = sphere_mesh.vertices();
  std::vector<Eigen::Vector3i> f = sphere_mesh.faces();
  const int base = static_cast<int> (v.size());
  v.emplace_back (5.0, 0.0, 0.0);
  v.emplace_back (5.1, 0.0, 0.0);
  v.emplace_back (5.0, 0.1, 0.0);
  v.emplace_back (-7.0, 0.0, 0.0); // isolated
  f.emplace_back (base, base + 1, base + 2);
  TriangleMesh mesh;
  ASSERT_TRUE (mesh.build (v, f));
  ASSERT_EQ (mesh.numVertices(), base + 4);

  CurvatureField q = run (mesh, CurvatureMethod::Quadric);
  expectFinite (q);
  EXPECT_EQ (q.failed_vertices, 4);
  for (int i = base; i < base + 4; ++i) {
    EXPECT_EQ (q.valid[i], 0);
    EXPECT_EQ (q.k1[i], 0.0);
    EXPECT_EQ (q.k2[i], 0.0);
    EXPECT_EQ (q.shape_index[i], 0.0);
    EXPECT_EQ (q.normals[i], mesh.vertexNormals()[i]);
  }
  for (int i = 0; i < base; ++i)
    EXPECT_EQ (q.valid[i], 1);

  // Rusinkiewicz handles the lone flat triangle (k = 0) and fails only the isolated
  // vertex; Meyer fails the boundary triangle's corners too.
  const CurvatureField r = run (mesh, CurvatureMethod::Rusinkiewicz);
  expectFinite (r);
  EXPECT_EQ (r.failed_vertices, 1);
  EXPECT_EQ (r.valid[base + 3], 0);
  const CurvatureField m = run (mesh, CurvatureMethod::Meyer);
  expectFinite (m);
  EXPECT_EQ (m.failed_vertices, 4);
}

} // namespace
