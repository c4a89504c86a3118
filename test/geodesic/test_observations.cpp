#include <pcl_mchmm/geodesic/observations.h>
#include <pcl_mchmm/geodesic/rings.h>
#include <pcl_mchmm/geometry/curvature.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <gtest/gtest.h>

#include "geodesic_test_utils.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace pcl_mchmm {
namespace geodesic {
namespace {

/// The unit sphere's rings at vertex 0 (d_K = 0.6) with exact radial normals: the
/// closed-form cases below.
struct SphereRings {
  const double R = 1.0;
  const mesh::TriangleMesh m = mesh::makeIcosphere (R, 4);
  KeypointRings kp;
  std::vector<Eigen::Vector3d> normals;

  bool
  compute ()
  {
    RingSettings rs;
    rs.support_radius = 0.6;
    GeodesicRingExtractor ex (m, rs);
    normals.resize (m.numVertices());
    for (int i = 0; i < m.numVertices(); ++i)
      normals[i] = m.vertex (i).normalized();
    return ex.compute (0, normals[0], kp);
  }
};

TEST (Observations, SphereMatchesClosedForm)
{
  // Sphere of radius R, exact radial normals, si = 1 (a cap), saliency = x coordinate
  // (linear: barycentric interpolation is exact). At geodesic distance d: bv = R
  // (cos(d/R) - 1) / d_K, nd = 2 sin(d / 2R).
  SphereRings sphere;
  ASSERT_TRUE (sphere.compute());
  const double R = sphere.R;
  const mesh::TriangleMesh& m = sphere.m;
  const KeypointRings& kp = sphere.kp;
  const std::vector<Eigen::Vector3d>& normals = sphere.normals;
  const int v = 0;
  const Eigen::Vector3d n0 = normals[v];
  std::vector<double> si (m.numVertices(), 1.0), sal (m.numVertices());
  for (int i = 0; i < m.numVertices(); ++i)
    sal[i] = m.vertex (i).x();
  VertexFields fields;
  fields.shape_index = &si;
  fields.normals = &normals;
  fields.saliency = &sal;
  std::vector<Eigen::MatrixXd> obs;
  std::string error;
  ASSERT_TRUE (computeObservations (m, kp, fields, ObservationSettings(), obs, &error))
      << error;
  ASSERT_EQ (obs.size(), 15u);
  double worst_bv = 0.0, worst_nd = 0.0;
  for (int r = 0; r < 15; ++r) {
    const GeodesicRing& ring = kp.rings[r];
    ASSERT_EQ (obs[r].rows(), 4);
    ASSERT_EQ (obs[r].cols(), 150);
    for (int t = 0; t < 150; ++t) {
      const RingSample& s = ring.samples[t];
      EXPECT_NEAR (obs[r](0, t), 1.0, 1e-12);
      EXPECT_NEAR (obs[r](1, t), n0.dot (s.position - m.vertex (v)) / 0.6, 1e-12);
      EXPECT_NEAR (obs[r](2, t), s.position.x(), 1e-12);
      // Against the smooth sphere at the ring's geodesic radius (includes the geodesic
      // and the chordal error of the polyhedral sphere).
      const double d = ring.radius;
      const double bv_sphere = R * (std::cos (d / R) - 1.0) / 0.6;
      worst_bv = std::max (worst_bv, std::abs (obs[r](1, t) - bv_sphere));
      worst_nd =
          std::max (worst_nd, std::abs (obs[r](3, t) - 2.0 * std::sin (d / (2 * R))));
      EXPECT_LT (obs[r](1, t), 0.0); // convex dome with outward normals: bv < 0
    }
  }
  std::printf ("[ sphere observations ] max |bv - closed form| %.2e, max |nd - closed "
               "form| %.2e\n",
               worst_bv,
               worst_nd);
  EXPECT_LT (
      worst_bv,
      5e-3); // faces lie up to ~1e-3 inside the unit sphere; ~0.5 % geodesic error
  EXPECT_LT (worst_nd, 1e-2);
}

TEST (Observations, RadialRowsOnASphereMatchClosedForm)
{
  // On a sphere of radius R, a sample at geodesic distance d from the keypoint lies at
  // chord 2 R sin(d / 2R) and height R (cos(d/R) - 1) over the keypoint's tangent
  // plane: er = 2 R sin(d / 2R) / d_r, el = R (cos(d/R) - 1) / d_r, rho = r / K; the
  // geodesic circle of radius d is 2 pi R sin(d / R) long: lr = R sin(d / R) / d.
  SphereRings sphere;
  ASSERT_TRUE (sphere.compute());
  const double R = sphere.R;
  const KeypointRings& kp = sphere.kp;
  VertexFields fields;
  fields.normals = &sphere.normals;
  ObservationSettings os;
  os.rows = {Observation::EuclideanRatio,
             Observation::RingRadius,
             Observation::Elevation,
             Observation::RingLengthRatio};
  std::vector<Eigen::MatrixXd> obs;
  std::string error;
  ASSERT_TRUE (computeObservations (sphere.m, kp, fields, os, obs, &error)) << error;
  // Errors as lengths (row x d_r) over their bound 1e-3 + 1e-2 d_r: the faces of the
  // polyhedral sphere lie up to ~1e-3 inside it, and fast marching adds up to ~1 % of
  // the distance.
  double worst_er = 0.0, worst_el = 0.0, worst_lr = 0.0;
  for (int r = 0; r < 15; ++r) {
    const double d = kp.rings[r].radius;
    // lr as a length (x 2 pi d_r) over the same bound.
    worst_lr = std::max (worst_lr,
                         std::abs (obs[r](3, 0) * d - R * std::sin (d / R)) /
                             (1e-3 + 1e-2 * d));
    for (int t = 0; t < 150; ++t) {
      EXPECT_EQ (obs[r](3, t), obs[r](3, 0)); // one value per ring
      EXPECT_NEAR (obs[r](1, t), (r + 1) / 15.0, 1e-12);
      EXPECT_LE (obs[r](0, t), 1.0 + 1e-3); // a chord is never longer than its arc
      EXPECT_LT (obs[r](2, t), 0.0);        // a cap falls away from its tangent plane
      const double bound = 1e-3 + 1e-2 * d;
      worst_er = std::max (
          worst_er,
          std::abs (obs[r](0, t) * d - 2.0 * R * std::sin (d / (2 * R))) / bound);
      worst_el = std::max (
          worst_el, std::abs (obs[r](2, t) * d - R * (std::cos (d / R) - 1.0)) / bound);
    }
  }
  std::printf ("[ sphere observations ] max |er - closed form| d_r / bound %.2f, |el - "
               "closed form| d_r / bound %.2f, |lr - closed form| d_r / bound %.2f\n",
               worst_er,
               worst_el,
               worst_lr);
  EXPECT_LT (worst_er, 1.0);
  EXPECT_LT (worst_el, 1.0);
  EXPECT_LT (worst_lr, 1.0);
}

TEST (Observations, InvariantToRigidMotionUpToCyclicShift)
{
  const mesh::TriangleMesh m = mesh::makeBumpySphere (1.0, 4, 6, 0.15, 21);
  mesh::TriangleMesh moved = m;
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() =
      Eigen::AngleAxisd (0.7, Eigen::Vector3d (1.0, 2.0, -0.5).normalized())
          .toRotationMatrix();
  motion.translation() = Eigen::Vector3d (3.0, -1.0, 2.0);
  moved.transform (motion);
  // Intrinsic per-vertex fields (same values on both meshes): a smooth "shape index"
  // and saliency.
  std::vector<double> si (m.numVertices()), sal (m.numVertices());
  for (int i = 0; i < m.numVertices(); ++i) {
    const Eigen::Vector3d& p = m.vertex (i);
    si[i] = std::tanh (2.0 * p.x() - p.y() + 0.5 * p.z());
    sal[i] = 1.0 + 0.5 * std::sin (3.0 * p.y() + p.z());
  }
  std::vector<double> sal_norm;
  ASSERT_TRUE (normalizeByMean (sal, sal_norm));
  // The two contours are identical up to round-off; only the start (e1 depends on the
  // global axes) and so the arc-length phase of the resampling differ. After the best
  // fractional cyclic shift the residual is the linear-interpolation error of
  // piecewise-smooth sequences (kinks at the original edges): below the largest step
  // between neighbouring samples, and first order in the spacing (checked with T = 150,
  // 600).
  double worst_by_t[2] = {0.0, 0.0};
  for (int pass = 0; pass < 2; ++pass) {
    RingSettings rs;
    rs.support_radius = 0.5;
    rs.samples_per_ring = pass == 0 ? 150 : 600;
    GeodesicRingExtractor ex (m, rs), ex_moved (moved, rs);
    for (int v : {0, 100, 777}) {
      KeypointRings a, b;
      ASSERT_TRUE (ex.compute (v, a));
      ASSERT_TRUE (ex_moved.compute (v, b));
      EXPECT_NEAR ((motion.linear() * a.normal).dot (b.normal), 1.0, 1e-12);
      VertexFields fa{&si, nullptr, &sal_norm}, fb{&si, nullptr, &sal_norm};
      std::vector<Eigen::MatrixXd> oa, ob;
      ASSERT_TRUE (computeObservations (m, a, fa, ObservationSettings(), oa));
      ASSERT_TRUE (computeObservations (moved, b, fb, ObservationSettings(), ob));
      ASSERT_EQ (oa.size(), ob.size());
      for (std::size_t r = 0; r < oa.size(); ++r) {
        EXPECT_NEAR (a.rings[r].length, b.rings[r].length, 1e-9 * a.rings[r].length);
        EXPECT_EQ (a.rings[r].components, b.rings[r].components);
        Eigen::MatrixXd na = oa[r], nb = ob[r];
        double max_step = 0.0;
        const int T = static_cast<int> (na.cols());
        for (int row = 0; row < 4; ++row) {
          const double range =
              std::max (1e-3, na.row (row).maxCoeff() - na.row (row).minCoeff());
          na.row (row) /= range;
          nb.row (row) /= range;
          for (int t = 0; t < T; ++t)
            max_step =
                std::max (max_step, std::abs (na (row, (t + 1) % T) - na (row, t)));
        }
        const double err = test::bestFractionalCircularMatch (na, nb);
        worst_by_t[pass] = std::max (worst_by_t[pass], err);
        EXPECT_LT (err, max_step) << "vertex " << v << " ring " << r + 1;
        // Reading it backwards (the wrong orientation) does not fit.
        if (pass == 0) {
          EXPECT_GT (test::bestCircularMatch (na, nb, true), 2 * err)
              << "vertex " << v << " ring " << r + 1;
        }
      }
    }
  }
  std::printf ("[ rigid motion ] worst max-abs difference after the best cyclic shift, "
               "in row ranges: "
               "%.4f (T = 150), %.4f (T = 600)\n",
               worst_by_t[0],
               worst_by_t[1]);
  EXPECT_LT (worst_by_t[0], 0.15);
  EXPECT_LT (worst_by_t[1], 0.04);
  EXPECT_LT (worst_by_t[1], 0.4 * worst_by_t[0]);
}

TEST (Observations, SettingsAndBadInput)
{
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 20);
  RingSettings rs;
  rs.support_radius = 0.5;
  GeodesicRingExtractor ex (m, rs);
  KeypointRings kp;
  ASSERT_TRUE (ex.compute (test::closestVertex (m, Eigen::Vector3d::Zero()), kp));
  std::vector<double> sal (m.numVertices(), 2.0), short_field (3, 0.0);
  std::vector<Eigen::MatrixXd> obs;
  std::string error;
  // No fields: si = sv = 0, bv = 0 on a plane, nd = 0 with the mesh normals.
  ASSERT_TRUE (
      computeObservations (m, kp, VertexFields(), ObservationSettings(), obs, &error));
  ASSERT_EQ (obs.size(), 15u);
  for (const auto& o : obs)
    EXPECT_LT (o.cwiseAbs().maxCoeff(), 1e-12);
  // Saliency on / off.
  VertexFields f;
  f.saliency = &sal;
  ASSERT_TRUE (computeObservations (m, kp, f, ObservationSettings(), obs));
  EXPECT_NEAR (obs[3](2, 7), 2.0, 1e-12);
  ObservationSettings off;
  off.rows[2] = Observation::Zero;
  ASSERT_TRUE (computeObservations (m, kp, f, off, obs));
  EXPECT_EQ (obs[3](2, 7), 0.0);
  // beta_scale: a tilted keypoint normal gives bv = n . (s - v) / beta_scale.
  KeypointRings tilted = kp;
  tilted.normal = Eigen::Vector3d (0.6, 0.0, 0.8);
  ObservationSettings beta;
  beta.beta_scale = 2.0;
  ASSERT_TRUE (computeObservations (m, tilted, VertexFields(), beta, obs));
  const RingSample& s = tilted.rings[4].samples[10];
  EXPECT_NEAR (obs[4](1, 10),
               tilted.normal.dot (s.position - m.vertex (tilted.vertex)) / 2.0,
               1e-12);
  EXPECT_NEAR (obs[4](3, 10), (Eigen::Vector3d::UnitZ() - tilted.normal).norm(), 1e-12);
  // Bad input.
  std::vector<double> nan_field (m.numVertices(), std::nan (""));
  VertexFields bad;
  bad.shape_index = &short_field;
  EXPECT_FALSE (computeObservations (m, kp, bad, ObservationSettings(), obs, &error));
  EXPECT_TRUE (obs.empty());
  EXPECT_FALSE (error.empty());
  bad.shape_index = &nan_field;
  EXPECT_FALSE (computeObservations (m, kp, bad, ObservationSettings(), obs, &error));
  EXPECT_FALSE (computeObservations (
      m, KeypointRings(), VertexFields(), ObservationSettings(), obs, &error));
  std::vector<double> out;
  EXPECT_FALSE (normalizeByMean (std::vector<double> (4, 0.0), out));
  ASSERT_TRUE (normalizeByMean ({1.0, 3.0}, out));
  EXPECT_DOUBLE_EQ (out[0], 0.5);
  EXPECT_DOUBLE_EQ (out[1], 1.5);
}

TEST (Observations, ChiralRowsOnATiltedPlaneMatchClosedForm)
{
  // Plane z = 0, keypoint at the origin, keypoint normal tilted to n = (0.6, 0, 0.8):
  // the rings are circles of radius d (clockwise about +z), so the chord tangent is
  // exactly the circle's clockwise tangent tau = (u_y, -u_x) at the sample's direction
  // u. Then slope = n . tau = 0.6 u_y, rslope = u' . tau with u' the unit projection of
  // u on the tilted tangent plane (0 for an untilted normal), and for the linear field
  // si = x the chord difference quotient is exact: dsi = tau_x d_K / K = u_y d_K / K.
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 40, 0.3, 7);
  RingSettings rs;
  rs.support_radius = 0.6;
  GeodesicRingExtractor ex (m, rs);
  KeypointRings kp;
  const int v = test::closestVertex (m, Eigen::Vector3d::Zero());
  ASSERT_TRUE (ex.compute (v, kp));
  kp.normal = Eigen::Vector3d (0.6, 0.0, 0.8);
  std::vector<double> si (m.numVertices());
  for (int i = 0; i < m.numVertices(); ++i)
    si[i] = m.vertex (i).x();
  VertexFields fields;
  fields.shape_index = &si;
  ObservationSettings settings;
  settings.rows = {Observation::Slope,
                   Observation::RadialSlope,
                   Observation::ShapeIndexSlope,
                   Observation::Height};
  std::vector<Eigen::MatrixXd> obs;
  std::string error;
  ASSERT_TRUE (computeObservations (m, kp, fields, settings, obs, &error)) << error;
  ASSERT_EQ (obs.size(), 15u);
  const double spacing = 0.6 / 15;
  // The two innermost rings lie in the keypoint's first faces, where the linearly
  // interpolated distance makes polygons rather than circles (see the ring tests).
  double worst[3] = {0, 0, 0};
  for (int r = 2; r < 15; ++r) {
    ASSERT_EQ (obs[r].rows(), 4);
    for (int t = 0; t < 150; ++t) {
      const Eigen::Vector3d u =
          (kp.rings[r].samples[t].position - m.vertex (v)).normalized();
      const Eigen::Vector3d tau (u.y(), -u.x(), 0.0);
      // rslope projects the radial direction on the TILTED tangent plane.
      const Eigen::Vector3d radial = u - kp.normal.dot (u) * kp.normal;
      worst[0] = std::max (worst[0], std::abs (obs[r](0, t) - 0.6 * u.y()));
      worst[1] = std::max (worst[1],
                           std::abs (obs[r](1, t) - radial.dot (tau) / radial.norm()));
      worst[2] = std::max (worst[2], std::abs (obs[r](2, t) - u.y() * spacing));
    }
  }
  std::printf ("[ tilted plane ] max error slope %.2e, rslope %.2e, dsi %.2e (d_K/K)\n",
               worst[0],
               worst[1],
               worst[2] / spacing);
  // Rings are fast-marching contours, not exact circles: the residue is their
  // wobble (a few % of a ring spacing in radius).
  EXPECT_LT (worst[0], 0.05);
  EXPECT_LT (worst[1], 0.05);
  EXPECT_LT (worst[2], 0.05 * spacing);
}

TEST (Observations, PrincipalAngleRowsOnAPlaneMatchClosedForm)
{
  // Plane z = 0, normals +z, a constant k1 direction d = (1, 0, 0): a ring sample in
  // direction u from the keypoint has the clockwise tangent tau = (u_y, -u_x, 0), so
  // cos theta = d . tau = u_y and sin theta = (d x tau) . n = -u_x. Hence pdir =
  // sin 2 theta = -2 u_x u_y and pcos = cos 2 theta = u_y^2 - u_x^2; with d = 0 (no
  // direction) both rows are 0. The second-scale shape index si2 is a field
  // interpolated like si: linear fields (si = x, si2 = y) are reproduced exactly.
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 40, 0.3, 7);
  RingSettings rs;
  rs.support_radius = 0.6;
  GeodesicRingExtractor ex (m, rs);
  KeypointRings kp;
  const int v = test::closestVertex (m, Eigen::Vector3d::Zero());
  ASSERT_TRUE (ex.compute (v, kp));
  std::vector<Eigen::Vector3d> normals (m.numVertices(), Eigen::Vector3d::UnitZ());
  std::vector<Eigen::Vector3d> directions (m.numVertices(), Eigen::Vector3d::UnitX());
  std::vector<double> si (m.numVertices()), si2 (m.numVertices());
  for (int i = 0; i < m.numVertices(); ++i) {
    si[i] = m.vertex (i).x();
    si2[i] = m.vertex (i).y();
  }
  // One corner without a direction contributes 0 (as in pdir).
  directions[v] = Eigen::Vector3d::Zero();
  VertexFields fields;
  fields.shape_index = &si;
  fields.normals = &normals;
  fields.directions = &directions;
  fields.shape_index_2 = &si2;
  ObservationSettings settings;
  settings.rows = {Observation::PrincipalAngle,
                   Observation::PrincipalAngleCos,
                   Observation::ShapeIndex,
                   Observation::ShapeIndexCoarse};
  std::vector<Eigen::MatrixXd> obs;
  std::string error;
  ASSERT_TRUE (computeObservations (m, kp, fields, settings, obs, &error)) << error;
  ASSERT_EQ (obs.size(), 15u);
  double worst[2] = {0, 0}, worst_field = 0.0;
  // The two innermost rings lie in the keypoint's first faces (polygons, not
  // circles, and next to the corner without a direction).
  for (int r = 2; r < 15; ++r)
    for (int t = 0; t < 150; ++t) {
      const Eigen::Vector3d& p = kp.rings[r].samples[t].position;
      const Eigen::Vector3d u = (p - m.vertex (v)).normalized();
      worst[0] = std::max (worst[0], std::abs (obs[r](0, t) + 2.0 * u.x() * u.y()));
      worst[1] = std::max (worst[1],
                           std::abs (obs[r](1, t) - (u.y() * u.y() - u.x() * u.x())));
      worst_field = std::max ({worst_field,
                               std::abs (obs[r](2, t) - p.x()),
                               std::abs (obs[r](3, t) - p.y())});
    }
  std::printf (
      "[ plane principal angle ] max error pdir %.2e, pcos %.2e, fields %.2e\n",
      worst[0],
      worst[1],
      worst_field);
  // The chord tangent of a fast-marching contour wobbles by a few degrees; sin 2 theta
  // and cos 2 theta move by at most twice that.
  EXPECT_LT (worst[0], 0.1);
  EXPECT_LT (worst[1], 0.1);
  EXPECT_LT (worst_field, 1e-12);
  // Without directions, and without the second field, the rows are 0.
  fields.directions = nullptr;
  fields.shape_index_2 = nullptr;
  ASSERT_TRUE (computeObservations (m, kp, fields, settings, obs, &error)) << error;
  for (const auto& o : obs) {
    EXPECT_EQ (o.row (1).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ (o.row (3).cwiseAbs().maxCoeff(), 0.0);
  }
  // A second field of the wrong size is an error.
  std::vector<double> short_field (3, 0.0);
  fields.shape_index_2 = &short_field;
  EXPECT_FALSE (computeObservations (m, kp, fields, settings, obs, &error));
}

TEST (Observations, ChiralRowsFlipUnderAReflection)
{
  // A reflection maps the rings of a vertex to the mirrored rings read backwards (the
  // clockwise order reverses). Every row but the chiral ones is then the same sequence
  // reversed; slope, rslope, dsi and pdir are that sequence reversed AND negated.
  const mesh::TriangleMesh m = mesh::makeBumpySphere (1.0, 4, 6, 0.15, 21);
  const mesh::TriangleMesh mirrored = test::mirrorX (m);
  std::vector<double> si (m.numVertices());
  for (int i = 0; i < m.numVertices(); ++i) {
    const Eigen::Vector3d& p = m.vertex (i);
    si[i] = std::tanh (2.0 * p.x() - p.y() + 0.5 * p.z());
  }
  // Principal directions and normals from each mesh's own quadric fit.
  geometry::CurvatureField curvature, curvature_mirrored;
  ASSERT_TRUE (
      geometry::computeCurvature (m, geometry::CurvatureSettings(), curvature));
  ASSERT_TRUE (geometry::computeCurvature (
      mirrored, geometry::CurvatureSettings(), curvature_mirrored));
  ObservationSettings settings;
  settings.rows = {Observation::ShapeIndex,
                   Observation::Height,
                   Observation::NormalDisplacement,
                   Observation::Slope,
                   Observation::RadialSlope,
                   Observation::ShapeIndexSlope,
                   Observation::PrincipalAngle,
                   Observation::PrincipalAngleCos};
  // pcos (cos 2 theta) is the same under a reflection: theta changes sign.
  const std::vector<double> sign = {1, 1, 1, -1, -1, -1, -1, 1};
  RingSettings rs;
  rs.support_radius = 0.5;
  GeodesicRingExtractor ex (m, rs), ex_mirrored (mirrored, rs);
  double worst = 0.0, worst_unflipped = 0.0;
  for (int v : {0, 100, 777}) {
    KeypointRings a, b;
    ASSERT_TRUE (ex.compute (v, a));
    ASSERT_TRUE (ex_mirrored.compute (v, b));
    VertexFields f{&si, &curvature.normals, nullptr, &curvature.directions};
    VertexFields fm{
        &si, &curvature_mirrored.normals, nullptr, &curvature_mirrored.directions};
    std::vector<Eigen::MatrixXd> oa, ob;
    ASSERT_TRUE (computeObservations (m, a, f, settings, oa));
    ASSERT_TRUE (computeObservations (mirrored, b, fm, settings, ob));
    ASSERT_EQ (oa.size(), ob.size());
    for (std::size_t r = 0; r < oa.size(); ++r) {
      // The mirrored rings are the same polylines (the march is exactly symmetric), but
      // sampled from another start, so samples sit elsewhere on each facet: as in the
      // rigid-motion test, the residue after the best fractional shift is bounded by
      // the largest step between neighbouring samples of a row.
      EXPECT_NEAR (a.rings[r].length, b.rings[r].length, 1e-9 * a.rings[r].length);
      const int T = static_cast<int> (oa[r].cols());
      Eigen::MatrixXd na = oa[r], reversed (na.rows(), T), unflipped (na.rows(), T);
      for (int t = 0; t < T; ++t)
        unflipped.col (t) = ob[r].col (T - 1 - t);
      double max_step = 0.0;
      for (int row = 0; row < na.rows(); ++row) {
        const double range =
            std::max (1e-3, na.row (row).maxCoeff() - na.row (row).minCoeff());
        na.row (row) /= range;
        unflipped.row (row) /= range;
        reversed.row (row) = sign[row] * unflipped.row (row);
        for (int t = 0; t < T; ++t)
          max_step =
              std::max (max_step, std::abs (na (row, (t + 1) % T) - na (row, t)));
      }
      const double err = test::bestFractionalCircularMatch (na, reversed);
      EXPECT_LT (err, max_step) << "vertex " << v << " ring " << r + 1;
      worst = std::max (worst, err);
      // Without the sign flip the chiral rows do not fit: they carry the handedness.
      worst_unflipped =
          std::max (worst_unflipped,
                    test::bestFractionalCircularMatch (na.middleRows (3, 4),
                                                       unflipped.middleRows (3, 4)));
    }
  }
  std::printf ("[ reflection ] worst max-abs difference in row ranges: %.4f flipped, "
               "%.4f unflipped\n",
               worst,
               worst_unflipped);
  EXPECT_LT (worst, 0.5);
  EXPECT_GT (worst_unflipped, 2 * worst);
}

TEST (Observations, RowNames)
{
  std::vector<Observation> rows;
  ASSERT_TRUE (parseObservationList ("si,bv,slope,nd", rows));
  ASSERT_EQ (rows.size(), 4u);
  EXPECT_EQ (rows[2], Observation::Slope);
  EXPECT_EQ (toString (rows), "si,bv,slope,nd");
  for (const char* name : {"0",
                           "si",
                           "bv",
                           "sv",
                           "nd",
                           "slope",
                           "rslope",
                           "dsi",
                           "rho",
                           "pdir",
                           "er",
                           "el",
                           "pcos",
                           "si2",
                           "lr"}) {
    Observation o;
    ASSERT_TRUE (parseObservation (name, o)) << name;
    EXPECT_EQ (toString (o), name);
  }
  // The help text's list is the parser's: every name in it parses.
  const std::string all = observationNames();
  std::vector<Observation> every;
  std::string spaced = all;
  spaced.erase (std::remove (spaced.begin(), spaced.end(), ' '), spaced.end());
  ASSERT_TRUE (parseObservationList (spaced, every)) << all;
  EXPECT_EQ (every.size(), 15u);
  std::string error;
  EXPECT_FALSE (parseObservationList ("si,,nd", rows, &error));
  EXPECT_FALSE (parseObservationList ("si,curl", rows, &error));
  EXPECT_NE (error.find ("curl"), std::string::npos);
  EXPECT_EQ (rows.size(), 4u); // unchanged on failure
  EXPECT_NE (observationRowsCode ({Observation::Slope, Observation::Height}),
             observationRowsCode ({Observation::Height, Observation::Slope}));
  ObservationSettings s;
  EXPECT_TRUE (s.usesSaliency());
  s.rows = {Observation::ShapeIndex};
  EXPECT_FALSE (s.usesSaliency());
}

} // namespace
} // namespace geodesic
} // namespace pcl_mchmm
