// Mesh-saliency keypoints (method.md §2.3): analytic surfaces, the fast filter against
// brute force, NMS / cap / ordering, invariances, bad input, and a TOSCA smoke test.
//
// Fast filter vs brute force (FastFilter.AgreesWithBruteForce prints these; its bounds
// are these values x ~1.5). Bumpy sphere R = 1, subdivision 5 (10,242 vertices, mr
// 0.03), 6 bumps of relative height 0.15; jittered height field with 3 bumps, 96^2
// cells over
// [-1, 1]^2. g = filtered position, M = |n . (g(sigma) - g(2 sigma))| (one scale's
// DoG).
//
//   mesh          sigma  ratio | max|dg|/sigma | max|dM|/max M | rms|dM|/max M
//   bumpy sphere   0.05   0.50 |        0.0380 |        0.0452 |       0.00582
//   bumpy sphere   0.10   0.50 |        0.0380 |        0.0279 |       0.00382
//   bumpy sphere   0.10   0.25 |        0.0125 |        0.0128 |       0.00221
//   bumpy sphere   0.20   0.50 |        0.0154 |        0.0156 |       0.00290
//   height field   0.04   0.50 |        0.0504 |        0.0418 |       0.00233
//   height field   0.08   0.50 |        0.0238 |        0.0259 |       0.00202
//
// On TOSCA centaur0 (sigma = 3 eps, ratio 0.5) the rms error of M is 3% of max M, the
// max is larger (0.5): the connected ball itself is discontinuous there (a path through
// one vertex at 5.21 vs R = 5.20 adds a whole neighbouring finger), and the cluster
// walk, which tests centroids, takes such bridges differently. Rigid motion: with a
// fixed size reference the saliency agrees to 1e-14 and the keypoints are identical.

#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/keypoints/mesh_saliency.h>
#include <pcl_mchmm/mesh/neighborhood.h>
#include <pcl_mchmm/mesh/off_io.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace {

using pcl_mchmm::keypoints::gaussianFilterPositions;
using pcl_mchmm::keypoints::MeshSaliencyDetector;
using pcl_mchmm::keypoints::SaliencyResult;
using pcl_mchmm::keypoints::SaliencySettings;
using pcl_mchmm::mesh::TriangleMesh;

/// Independent brute force: EuclideanBallCollector + std::exp, Voronoi-area weights.
std::vector<Eigen::Vector3d>
bruteForceFilter (const TriangleMesh& mesh, double sigma)
{
  pcl_mchmm::mesh::EuclideanBallCollector collector (mesh);
  std::vector<int> ball;
  std::vector<double> d2;
  std::vector<Eigen::Vector3d> out (mesh.numVertices());
  for (int v = 0; v < mesh.numVertices(); ++v) {
    collector.collect (v, 2.0 * sigma, ball, &d2);
    double sw = 0.0;
    Eigen::Vector3d sx = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < ball.size(); ++i) {
      const double k =
          mesh.vertexAreas()[ball[i]] * std::exp (-d2[i] / (2.0 * sigma * sigma));
      sw += k;
      sx += k * mesh.vertex (ball[i]);
    }
    out[v] = sw > 0.0 ? Eigen::Vector3d (sx / sw) : mesh.vertex (v);
  }
  return out;
}

struct FilterError {
  double max_g = 0.0, max_m = 0.0, rms_m = 0.0;
};

/// Errors of the fast filter at (sigma, 2 sigma) against brute force.
FilterError
compareFilter (const TriangleMesh& mesh, double sigma, double ratio)
{
  const auto b1 = bruteForceFilter (mesh, sigma),
             b2 = bruteForceFilter (mesh, 2.0 * sigma);
  std::vector<Eigen::Vector3d> f1, f2;
  EXPECT_TRUE (gaussianFilterPositions (mesh, sigma, f1, ratio));
  EXPECT_TRUE (gaussianFilterPositions (mesh, 2.0 * sigma, f2, ratio));
  FilterError e;
  double max_m = 0.0, sum2 = 0.0;
  for (int v = 0; v < mesh.numVertices(); ++v) {
    const Eigen::Vector3d& n = mesh.vertexNormals()[v];
    const double mb = std::abs (n.dot (b1[v] - b2[v])),
                 mf = std::abs (n.dot (f1[v] - f2[v]));
    max_m = std::max (max_m, mb);
    e.max_m = std::max (e.max_m, std::abs (mb - mf));
    sum2 += (mb - mf) * (mb - mf);
    e.max_g = std::max (e.max_g, (b1[v] - f1[v]).norm() / sigma);
    e.max_g = std::max (e.max_g, (b2[v] - f2[v]).norm() / (2.0 * sigma));
  }
  e.max_m /= max_m;
  e.rms_m = std::sqrt (sum2 / mesh.numVertices()) / max_m;
  return e;
}

TriangleMesh
bumpySphere ()
{
  return pcl_mchmm::mesh::makeBumpySphere (1.0, 4, 6, 0.15, 7);
}

double
bump (double x, double y, double cx, double cy, double height, double width)
{
  return height * std::exp (-((x - cx) * (x - cx) + (y - cy) * (y - cy)) /
                            (2.0 * width * width));
}

/// Plane [-1, 1]^2 with Gaussian bumps at (+-0.45, +-0.45) (first `count` of them).
TriangleMesh
bumpyPlane (int count, double jitter = 0.0)
{
  const double cx[4] = {0.45, -0.45, -0.45, 0.45}, cy[4] = {0.45, 0.45, -0.45, -0.45};
  return pcl_mchmm::mesh::makeHeightField (
      1.0,
      96,
      [count, cx, cy] (double x, double y) {
        double z = 0.0;
        for (int b = 0; b < count; ++b)
          z += bump (x, y, cx[b], cy[b], 0.06 + 0.01 * b, 0.07);
        return z;
      },
      jitter,
      3);
}

// --- Fast filter
// ----------------------------------------------------------------------

TEST (FastFilter, ExactModeIsBruteForce)
{
  const TriangleMesh mesh = bumpySphere();
  for (double sigma : {0.03, 0.1}) {
    const auto brute = bruteForceFilter (mesh, sigma);
    std::vector<Eigen::Vector3d> exact;
    ASSERT_TRUE (gaussianFilterPositions (mesh, sigma, exact, 0.0));
    for (int v = 0; v < mesh.numVertices(); ++v)
      EXPECT_LT ((exact[v] - brute[v]).norm(), 1e-12) << v;
  }
}

TEST (FastFilter, AgreesWithBruteForce)
{
  struct Case {
    const char* name;
    TriangleMesh mesh;
    double sigma, ratio;
    double bound_g, bound_m_max, bound_m_rms;
  };
  // Bounds: measured (printed below) x ~1.5, rounded up.
  const TriangleMesh fine_sphere =
      pcl_mchmm::mesh::makeBumpySphere (1.0, 5, 6, 0.15, 7);
  std::vector<Case> cases = {
      {"bumpy sphere", fine_sphere, 0.05, 0.5, 0.06, 0.07, 0.009},
      {"bumpy sphere", fine_sphere, 0.10, 0.5, 0.06, 0.045, 0.006},
      {"bumpy sphere", fine_sphere, 0.10, 0.25, 0.02, 0.02, 0.0035},
      {"bumpy sphere", fine_sphere, 0.20, 0.5, 0.025, 0.025, 0.0045},
      {"height field", bumpyPlane (3, 0.3), 0.04, 0.5, 0.08, 0.065, 0.0035},
      {"height field", bumpyPlane (3, 0.3), 0.08, 0.5, 0.04, 0.04, 0.0035},
  };
  for (const Case& c : cases) {
    const FilterError e = compareFilter (c.mesh, c.sigma, c.ratio);
    std::printf (
        "  %-13s sigma %.2f ratio %.2f | max|dg|/sigma %.4f | max|dM|/maxM %.4f | "
        "rms|dM|/maxM %.5f\n",
        c.name,
        c.sigma,
        c.ratio,
        e.max_g,
        e.max_m,
        e.rms_m);
    EXPECT_LT (e.max_g, c.bound_g) << c.name << " sigma " << c.sigma;
    EXPECT_LT (e.max_m, c.bound_m_max) << c.name << " sigma " << c.sigma;
    EXPECT_LT (e.rms_m, c.bound_m_rms) << c.name << " sigma " << c.sigma;
  }
}

TEST (FastFilter, PlaneStaysPlanarAndSphereShrinks)
{
  // Analytic: a plane is a fixed point of the filter in its normal direction; a sphere
  // of radius R moves every vertex inward by the same amount.
  const TriangleMesh plane = pcl_mchmm::mesh::makeGridPlane (1.0, 64, 0.3, 5);
  std::vector<Eigen::Vector3d> g;
  ASSERT_TRUE (gaussianFilterPositions (plane, 0.08, g));
  for (const auto& p : g)
    EXPECT_NEAR (p.z(), 0.0, 1e-12);
  // Continuous unit sphere, t = 1 - cos(theta), chord^2 = 2t, support chord <= 2 sigma:
  // shift = int_0^{2s^2} t e^{-t/s^2} dt / int_0^{2s^2} e^{-t/s^2} dt
  //       = sigma^2 (1 - 3 e^-2) / (1 - e^-2).
  const TriangleMesh sphere = pcl_mchmm::mesh::makeIcosphere (1.0, 5);
  const double sigma = 0.1;
  const double expected =
      sigma * sigma * (1.0 - 3.0 * std::exp (-2.0)) / (1.0 - std::exp (-2.0));
  for (double ratio : {0.0, 0.5}) {
    ASSERT_TRUE (gaussianFilterPositions (sphere, sigma, g, ratio));
    double worst = 0.0;
    for (const auto& p : g)
      worst = std::max (worst, std::abs ((1.0 - p.norm()) / expected - 1.0));
    std::printf ("  sphere ratio %.1f: inward shift within %.2f%% of %.5f\n",
                 ratio,
                 100.0 * worst,
                 expected);
    EXPECT_LT (worst, 0.05);
  }
}

// --- Detector on analytic surfaces
// ------------------------------------------------------

TEST (MeshSaliency, IcosphereMapIsFlatAndHasNoKeypoints)
{
  const TriangleMesh sphere = pcl_mchmm::mesh::makeIcosphere (1.0, 4);
  MeshSaliencyDetector detector;
  SaliencyResult r;
  ASSERT_TRUE (detector.compute (sphere, r));
  ASSERT_EQ (r.saliency.size(), static_cast<std::size_t> (sphere.numVertices()));
  const auto [lo, hi] = std::minmax_element (r.saliency.begin(), r.saliency.end());
  std::printf ("  icosphere: S in [%.3f, %.3f], peak strength %.2e, W_i",
               *lo,
               *hi,
               r.peak_strength);
  for (double w : r.scale_weights)
    std::printf (" %.2e", w);
  std::printf ("\n");
  // Itti's weights see that every scale map is nearly uniform (many equal local
  // maxima), so the map is declared flat and nothing is detected, although S / max S
  // itself still shows the valence-5 / valence-6 pattern of the finest scale (sigma_1 ~
  // 0.5 mr here).
  EXPECT_LT (r.scale_weights[0], 0.1);
  for (std::size_t i = 1; i < r.scale_weights.size(); ++i)
    EXPECT_LT (r.scale_weights[i], 1e-2);
  EXPECT_LT (r.peak_strength, 0.02);
  EXPECT_TRUE (r.keypoints.empty());
}

TEST (MeshSaliency, SingleBumpApexIsTopKeypoint)
{
  const TriangleMesh base = pcl_mchmm::mesh::makeIcosphere (1.0, 5);
  const Eigen::Vector3d apex_dir = Eigen::Vector3d (0.3, -0.5, 0.8).normalized();
  std::vector<Eigen::Vector3d> v = base.vertices();
  for (auto& p : v)
    p *= 1.0 + 0.12 * std::exp (-(p - apex_dir).squaredNorm() / (2.0 * 0.12 * 0.12));
  TriangleMesh mesh;
  ASSERT_TRUE (mesh.build (std::move (v), base.faces()));
  MeshSaliencyDetector detector;
  SaliencyResult r;
  ASSERT_TRUE (detector.compute (mesh, r));
  ASSERT_FALSE (r.keypoints.empty());
  const Eigen::Vector3d top = mesh.vertex (r.keypoints[0]).normalized();
  EXPECT_LT ((top - apex_dir).norm(), 2.5 * mesh.meanEdgeLength());
  EXPECT_DOUBLE_EQ (r.saliency[r.keypoints[0]], 1.0);
}

TEST (MeshSaliency, PlaneWithBumpsFindsEachBumpAwayFromBorder)
{
  for (int count = 1; count <= 4; ++count) {
    const TriangleMesh mesh = bumpyPlane (count);
    MeshSaliencyDetector detector;
    detector.setSupportRadius (
        0.4); // r_nms = b = 0.2: the bumps are 0.9 apart, 0.55 from the border
    SaliencyResult r;
    ASSERT_TRUE (detector.compute (mesh, r));
    EXPECT_EQ (static_cast<int> (r.keypoints.size()), count) << count << " bumps";
    const double cx[4] = {0.45, -0.45, -0.45, 0.45}, cy[4] = {0.45, 0.45, -0.45, -0.45};
    for (int k : r.keypoints) {
      const Eigen::Vector3d& p = mesh.vertex (k);
      double best = 1e9;
      for (int b = 0; b < count; ++b)
        best = std::min (best, std::hypot (p.x() - cx[b], p.y() - cy[b]));
      EXPECT_LT (best, 0.05) << "keypoint " << k << " is not on a bump";
      EXPECT_GE (1.0 - std::max (std::abs (p.x()), std::abs (p.y())), 0.2 - 1e-9);
    }
  }
}

TEST (MeshSaliency, BorderMarginDropsBorderBump)
{
  // A bump centred 0.1 from the border (inside b = 0.2) plus one interior bump.
  const TriangleMesh mesh =
      pcl_mchmm::mesh::makeHeightField (1.0, 96, [] (double x, double y) {
        return bump (x, y, 0.9, 0.0, 0.08, 0.07) + bump (x, y, -0.3, 0.0, 0.06, 0.07);
      });
  MeshSaliencyDetector detector;
  detector.setSupportRadius (0.4);
  SaliencyResult r;
  ASSERT_TRUE (detector.compute (mesh, r));
  ASSERT_EQ (r.keypoints.size(), 1u);
  EXPECT_NEAR (mesh.vertex (r.keypoints[0]).x(), -0.3, 0.05);
  // Without the margin the border bump is found too.
  SaliencySettings s = detector.getSettings();
  s.border_margin_ratio = 0.0;
  detector.setSettings (s);
  ASSERT_TRUE (detector.compute (mesh, r));
  EXPECT_EQ (r.keypoints.size(), 2u);
}

TEST (MeshSaliency, FlatPlaneHasNoKeypoints)
{
  const TriangleMesh plane = pcl_mchmm::mesh::makeGridPlane (1.0, 40, 0.3, 2);
  MeshSaliencyDetector detector;
  SaliencyResult r;
  ASSERT_TRUE (detector.compute (plane, r));
  EXPECT_TRUE (r.keypoints.empty());
  for (double s : r.saliency)
    EXPECT_EQ (s, 0.0);
}

// --- NMS, cap, ordering
// -----------------------------------------------------------------

TEST (MeshSaliency, NmsCapAndOrdering)
{
  const TriangleMesh mesh = pcl_mchmm::mesh::makeBumpySphere (1.0, 5, 40, 0.08, 11);
  MeshSaliencyDetector detector;
  detector.setThreshold (0.05);
  SaliencyResult full;
  ASSERT_TRUE (detector.compute (mesh, full));
  ASSERT_GE (full.keypoints.size(), 6u);
  const double r_nms = detector.getSettings().nms_radius_ratio * full.support_radius;
  for (std::size_t a = 0; a < full.keypoints.size(); ++a) {
    const int ka = full.keypoints[a];
    EXPECT_GE (full.saliency[ka], detector.getThreshold());
    if (a > 0) {
      const int kp = full.keypoints[a - 1];
      EXPECT_TRUE (full.saliency[kp] > full.saliency[ka] ||
                   (full.saliency[kp] == full.saliency[ka] && kp < ka));
    }
    for (std::size_t b = a + 1; b < full.keypoints.size(); ++b)
      EXPECT_GE ((mesh.vertex (ka) - mesh.vertex (full.keypoints[b])).norm(), r_nms);
  }
  detector.setMaxKeypoints (3);
  SaliencyResult capped;
  ASSERT_TRUE (detector.compute (mesh, capped));
  ASSERT_EQ (capped.keypoints.size(), 3u);
  EXPECT_TRUE (std::equal (
      capped.keypoints.begin(), capped.keypoints.end(), full.keypoints.begin()));
  EXPECT_EQ (capped.num_candidates, full.num_candidates);
}

// --- Invariances
// --------------------------------------------------------------------------

TEST (MeshSaliency, RigidMotionInvariance)
{
  const TriangleMesh mesh = pcl_mchmm::mesh::makeBumpySphere (1.0, 4, 8, 0.15, 3);
  TriangleMesh moved = mesh;
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.rotate (Eigen::AngleAxisd (0.7, Eigen::Vector3d (1, 2, 3).normalized()));
  motion.translation() = Eigen::Vector3d (5.0, -2.0, 0.5);
  moved.transform (motion);
  // The axis-aligned diagonal is not rotation invariant: fix the size reference.
  SaliencySettings settings;
  settings.diagonal = mesh.boundingBoxDiagonal();
  MeshSaliencyDetector detector (settings);
  SaliencyResult a, b;
  ASSERT_TRUE (detector.compute (mesh, a));
  ASSERT_TRUE (detector.compute (moved, b));
  ASSERT_FALSE (a.keypoints.empty());
  double max_diff = 0.0;
  for (int v = 0; v < mesh.numVertices(); ++v)
    max_diff = std::max (max_diff, std::abs (a.saliency[v] - b.saliency[v]));
  std::printf ("  rigid motion: max |dS| %.2e, %zu / %zu keypoints\n",
               max_diff,
               a.keypoints.size(),
               b.keypoints.size());
  auto strong = [] (const SaliencyResult& r) {
    std::vector<int> out;
    for (int k : r.keypoints)
      if (r.saliency[k] >= 0.5)
        out.push_back (k);
    return out;
  };
  EXPECT_EQ (a.keypoints, b.keypoints);
  EXPECT_EQ (strong (a), strong (b));
  EXPECT_LT (max_diff, 1e-9);
}

TEST (MeshSaliency, ThreadCountInvariance)
{
  const TriangleMesh mesh = pcl_mchmm::mesh::makeBumpySphere (1.0, 5, 12, 0.1, 5);
  MeshSaliencyDetector detector;
  SaliencyResult one, two, three;
  detector.setNumberOfThreads (1);
  ASSERT_TRUE (detector.compute (mesh, one));
  detector.setNumberOfThreads (2);
  ASSERT_TRUE (detector.compute (mesh, two));
  detector.setNumberOfThreads (3);
  ASSERT_TRUE (detector.compute (mesh, three));
  EXPECT_EQ (one.keypoints, two.keypoints);
  EXPECT_EQ (one.keypoints, three.keypoints);
  EXPECT_EQ (one.saliency, two.saliency); // bit-identical
  EXPECT_EQ (one.saliency, three.saliency);
  EXPECT_EQ (one.scale_weights, two.scale_weights);
}

// --- Bad input
// ------------------------------------------------------------------------------

TEST (MeshSaliency, BadInput)
{
  MeshSaliencyDetector detector;
  SaliencyResult r;
  std::string error;
  EXPECT_FALSE (detector.compute (TriangleMesh(), r, &error));
  EXPECT_NE (error.find ("empty"), std::string::npos) << error;
  EXPECT_TRUE (r.saliency.empty() && r.keypoints.empty());

  const TriangleMesh mesh = bumpySphere();
  auto expectRejected = [&] (const SaliencySettings& s, const char* what) {
    MeshSaliencyDetector d (s);
    SaliencyResult out;
    std::string message;
    EXPECT_FALSE (d.compute (mesh, out, &message)) << what;
    EXPECT_FALSE (message.empty()) << what;
    EXPECT_TRUE (out.saliency.empty()) << what;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  SaliencySettings s;
  s.scales.clear();
  expectRejected (s, "no scales");
  s = SaliencySettings();
  s.scales = {1.0, -2.0};
  expectRejected (s, "negative scale");
  s.scales = {1.0, nan};
  expectRejected (s, "NaN scale");
  s = SaliencySettings();
  s.threshold = nan;
  expectRejected (s, "NaN threshold");
  s.threshold = 1.5;
  expectRejected (s, "threshold > 1");
  s = SaliencySettings();
  s.max_keypoints = 0;
  expectRejected (s, "max_keypoints 0");
  s = SaliencySettings();
  s.nms_radius_ratio = 0.0;
  expectRejected (s, "nms 0");
  s = SaliencySettings();
  s.support_ratio = -1.0;
  expectRejected (s, "support ratio < 0");
  s = SaliencySettings();
  s.eps_ratio = 0.0;
  s.eps_resolution = 0.0;
  expectRejected (s, "eps 0");
  s = SaliencySettings();
  s.cluster_spacing_ratio = 2.0;
  expectRejected (s, "cluster ratio 2");
  s = SaliencySettings();
  s.border_margin_ratio = -1.0;
  expectRejected (s, "negative margin");

  // Degenerate geometry: a single triangle (D > 0) works; zero threads mean one.
  TriangleMesh tri;
  ASSERT_TRUE (tri.build (
      {Eigen::Vector3d (0, 0, 0), Eigen::Vector3d (1, 0, 0), Eigen::Vector3d (0, 1, 0)},
      std::vector<Eigen::Vector3i>{Eigen::Vector3i (0, 1, 2)}));
  detector.setNumberOfThreads (0);
  EXPECT_TRUE (detector.compute (tri, r, &error)) << error;
  for (double x : r.saliency)
    EXPECT_TRUE (std::isfinite (x));

  std::vector<Eigen::Vector3d> g;
  EXPECT_FALSE (gaussianFilterPositions (TriangleMesh(), 1.0, g));
  EXPECT_FALSE (gaussianFilterPositions (mesh, 0.0, g));
  EXPECT_FALSE (gaussianFilterPositions (mesh, nan, g));
  EXPECT_FALSE (gaussianFilterPositions (mesh, 1.0, g, -0.5));
}

// --- TOSCA smoke test
// ---------------------------------------------------------------------------

/// Loads tosca/NAME.off into `mesh`; false (the caller skips) when the data is absent.
bool
loadTosca (const std::string& name, TriangleMesh& mesh)
{
  const std::string path = pcl_mchmm::dataPath ("tosca/" + name + ".off");
  if (!pcl_mchmm::fileExists (path))
    return false;
  pcl_mchmm::mesh::PolygonSoup soup;
  std::string error;
  EXPECT_TRUE (pcl_mchmm::mesh::readOFF (path, soup, &error)) << error;
  EXPECT_TRUE (mesh.build (std::move (soup.vertices), soup.polygons, {}, &error))
      << error;
  return true;
}

TEST (MeshSaliency, ToscaCentaurIsWellSpread)
{
  TriangleMesh mesh;
  if (!loadTosca ("centaur0", mesh))
    GTEST_SKIP() << "TOSCA data not found (set PCL_MCHMM_DATA_DIR)";
  ASSERT_FALSE (mesh.empty());
  std::string error;
  // The calibration (bench_keypoints --calibration) was made with the paper's
  // axis-aligned box: 75 of 120 candidates, min distance 0.52 d_K.
  SaliencySettings calibration;
  calibration.diagonal_box = pcl_mchmm::mesh::BoundingBoxType::AxisAligned;
  MeshSaliencyDetector detector (calibration);
  detector.setNumberOfThreads (2);
  SaliencyResult r;
  ASSERT_TRUE (detector.compute (mesh, r, &error)) << error;
  EXPECT_EQ (r.keypoints.size(), 75u);
  double min_dist = 1e9;
  for (std::size_t a = 0; a < r.keypoints.size(); ++a)
    for (std::size_t b = a + 1; b < r.keypoints.size(); ++b)
      min_dist = std::min (
          min_dist,
          (mesh.vertex (r.keypoints[a]) - mesh.vertex (r.keypoints[b])).norm());
  EXPECT_GE (min_dist, 0.5 * r.support_radius);
}

TEST (MeshSaliency, ToscaCatKeypointsAreInvariantToRotation)
{
  // Issue #20: with the axis-aligned box, rotating cat0 changed d_K (11.18 -> 11.45)
  // and the keypoints (43 -> 41). The default principal-axes box must give the same
  // d_K and the same keypoint vertices for every rotation.
  TriangleMesh mesh;
  if (!loadTosca ("cat0", mesh))
    GTEST_SKIP() << "TOSCA data not found (set PCL_MCHMM_DATA_DIR)";
  ASSERT_FALSE (mesh.empty());
  std::string error;
  MeshSaliencyDetector detector;
  detector.setNumberOfThreads (2);
  SaliencyResult reference;
  ASSERT_TRUE (detector.compute (mesh, reference, &error)) << error;
  ASSERT_GT (reference.keypoints.size(), 10u);
  // MCHMMSettings resolve d_K from the same box (MCHMMEstimation and the apps do so).
  pcl_mchmm::features::MCHMMSettings settings;
  const double d_k = pcl_mchmm::features::resolveSupportRadius (settings, mesh);
  EXPECT_NEAR (d_k / reference.support_radius, 1.0, 1e-12);
  std::cout << "cat0: d_K " << d_k << " (principal axes; axis-aligned "
            << 0.05 * mesh.boundingBoxDiagonal() << "), " << reference.keypoints.size()
            << " keypoints\n";

  std::mt19937_64 rng (2011);
  std::normal_distribution<double> gauss;
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::Matrix3d r =
        Eigen::Quaterniond (gauss (rng), gauss (rng), gauss (rng), gauss (rng))
            .normalized()
            .toRotationMatrix();
    std::vector<Eigen::Vector3d> v = mesh.vertices();
    for (auto& p : v)
      p = r * p + Eigen::Vector3d (5.0, -20.0, 3.0);
    TriangleMesh rotated;
    ASSERT_TRUE (rotated.build (std::move (v), mesh.faces(), {}, &error)) << error;
    SaliencyResult moved;
    ASSERT_TRUE (detector.compute (rotated, moved, &error)) << error;
    EXPECT_NEAR (moved.support_radius / reference.support_radius, 1.0, 1e-9)
        << "rotation " << trial;
    EXPECT_EQ (moved.keypoints, reference.keypoints) << "rotation " << trial;
    double max_difference = 0.0;
    for (int v = 0; v < mesh.numVertices(); ++v)
      max_difference = std::max (max_difference,
                                 std::abs (moved.saliency[v] - reference.saliency[v]));
    EXPECT_LT (max_difference, 1e-9) << "rotation " << trial;
    pcl_mchmm::features::MCHMMSettings rotated_settings;
    EXPECT_NEAR (pcl_mchmm::features::resolveSupportRadius (rotated_settings, rotated) /
                     d_k,
                 1.0,
                 1e-9);
    EXPECT_NEAR (
        rotated_settings.saliency.diagonal / settings.saliency.diagonal, 1.0, 1e-9);
    // The paper's axis-aligned box, for the record: it moves with the rotation.
    SaliencySettings aabb;
    aabb.diagonal_box = pcl_mchmm::mesh::BoundingBoxType::AxisAligned;
    MeshSaliencyDetector aabb_detector (aabb);
    aabb_detector.setNumberOfThreads (2);
    SaliencyResult aabb_result;
    ASSERT_TRUE (aabb_detector.compute (rotated, aabb_result, &error)) << error;
    std::cout << "  rotation " << trial << ": d_K " << moved.support_radius << ", "
              << moved.keypoints.size() << " keypoints (axis-aligned: d_K "
              << aabb_result.support_radius << ", " << aabb_result.keypoints.size()
              << " keypoints)\n";
  }
}

} // namespace

TEST (MeshSaliency, CoverageFillsASparseViewUpToTheTargetDensity)
{
  // Two bumps on a 2 x 2 plane: the maxima alone give 2 keypoints. With a coverage
  // density the view gets ceil(density * eligible area / d_K^2) keypoints, the maxima
  // first, then points at least r_fill = sqrt(0.5 / density) d_K from every other.
  const TriangleMesh mesh = bumpyPlane (2);
  const double d_k = 0.4;
  SaliencySettings s;
  s.support_radius = d_k; // border margin 0.2: eligible area 1.6^2 = 2.56
  MeshSaliencyDetector detector;
  detector.setSettings (s);
  SaliencyResult plain;
  ASSERT_TRUE (detector.compute (mesh, plain));
  ASSERT_EQ (plain.keypoints.size(), 2u);
  EXPECT_EQ (plain.num_coverage, 0);

  s.coverage_density = 1.0;
  detector.setSettings (s);
  SaliencyResult covered;
  ASSERT_TRUE (detector.compute (mesh, covered));
  EXPECT_NEAR (covered.eligible_area, 2.56, 0.1);
  const int target = static_cast<int> (
      std::ceil (s.coverage_density * covered.eligible_area / (d_k * d_k)));
  EXPECT_EQ (static_cast<int> (covered.keypoints.size()), target);
  EXPECT_EQ (covered.num_coverage, target - 2);
  // The maxima come first and unchanged.
  EXPECT_EQ (covered.keypoints[0], plain.keypoints[0]);
  EXPECT_EQ (covered.keypoints[1], plain.keypoints[1]);
  const double r_fill = std::sqrt (0.5 / s.coverage_density) * d_k;
  const double h = mesh.meanEdgeLength();
  for (std::size_t a = 2; a < covered.keypoints.size(); ++a) {
    const Eigen::Vector3d& p = mesh.vertex (covered.keypoints[a]);
    // Outside the border margin.
    EXPECT_GE (1.0 - std::max (std::abs (p.x()), std::abs (p.y())), 0.5 * d_k - 1e-9);
    for (std::size_t b = 0; b < a; ++b)
      EXPECT_GT ((p - mesh.vertex (covered.keypoints[b])).norm(), r_fill - h)
          << a << " " << b;
  }
  // The cap still holds, and the result does not depend on the thread count.
  s.max_keypoints = 5;
  detector.setSettings (s);
  ASSERT_TRUE (detector.compute (mesh, covered));
  EXPECT_EQ (covered.keypoints.size(), 5u);
  s.max_keypoints = 75;
  s.num_threads = 2;
  detector.setSettings (s);
  SaliencyResult two;
  ASSERT_TRUE (detector.compute (mesh, two));
  s.num_threads = 1;
  detector.setSettings (s);
  ASSERT_TRUE (detector.compute (mesh, covered));
  EXPECT_EQ (two.keypoints, covered.keypoints);
  // A negative or non-finite density is rejected.
  s.coverage_density = -1.0;
  detector.setSettings (s);
  EXPECT_FALSE (detector.compute (mesh, covered));
}
