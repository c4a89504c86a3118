// Tests of the cluttered-scene generator: the rasteriser against analytic depth and
// coverage, occlusion against the analytic visible cap of a sphere, full hiding,
// non-intersection, ground-truth poses against the range surface, and determinism.
#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/mesh/off_io.h>
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/recognition/scene_generator.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace pcl_mchmm;
using namespace pcl_mchmm::recognition;

namespace {

constexpr double kPi = 3.14159265358979323846;

/** A camera whose pixel centres back-project to exact coordinates at z = 1000 (fx = z,
 * integer cx, cy). */
CameraIntrinsics
exactCamera ()
{
  CameraIntrinsics c;
  c.width = 640;
  c.height = 480;
  c.fx = c.fy = 1000.0;
  c.cx = 320.0;
  c.cy = 240.0;
  return c;
}

Eigen::Vector3d
backProject (const CameraIntrinsics& c, double u, double v, double z)
{
  return Eigen::Vector3d ((u - c.cx) / c.fx * z, (v - c.cy) / c.fy * z, z);
}

int
countObject (const VirtualRangeScanner& s, int id)
{
  return static_cast<int> (std::count (s.objectIds().begin(), s.objectIds().end(), id));
}

Eigen::Matrix4d
translation (const Eigen::Vector3d& t)
{
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topRightCorner<3, 1>() = t;
  return m;
}

/** Settings for analytic checks: no plane, no noise, no incidence cut. */
SceneSettings
analyticSettings ()
{
  SceneSettings s;
  s.noise_sigma = 0.0;
  s.max_incidence_deg = 90.0;
  s.render_plane = false;
  return s;
}

/** Occlusion of a sphere of radius r whose centre is at distance d, with returns only
 * where the incidence angle is below `max_incidence`: the visible part is the cap of
 * polar angle phi* (measured from the camera direction at the centre), with
 * cos(incidence) = (d cos phi - r) / |camera - point|; its area fraction is (1 - cos
 * phi*) / 2. Without the cut, cos phi* = r / d and the fraction is (1 - r/d) / 2. */
double
sphereOcclusion (double r, double d, double max_incidence_deg)
{
  const double c0 = std::cos (max_incidence_deg * kPi / 180.0);
  auto cosIncidence = [&] (double phi) {
    return (d * std::cos (phi) - r) /
           std::sqrt (r * r + d * d - 2.0 * r * d * std::cos (phi));
  };
  double lo = 0.0,
         hi = std::acos (r / d); // cosIncidence decreases from 1 to 0 on [lo, hi]
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (cosIncidence (mid) >= c0 ? lo : hi) = mid;
  }
  return 1.0 - 0.5 * (1.0 - std::cos (lo));
}

/** Distance from p to triangle (a, b, c) (Ericson, Real-Time Collision
 * Detection, 5.1.5). */
double
pointTriangleDistance (const Eigen::Vector3d& p,
                       const Eigen::Vector3d& a,
                       const Eigen::Vector3d& b,
                       const Eigen::Vector3d& c)
{
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot (ap), d2 = ac.dot (ap);
  if (d1 <= 0 && d2 <= 0)
    return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot (bp), d4 = ac.dot (bp);
  if (d3 >= 0 && d4 <= d3)
    return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0)
    return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot (cp), d6 = ac.dot (cp);
  if (d6 >= 0 && d5 <= d6)
    return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0)
    return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

/** Distance from p to the range image triangulated over its grid (each 2x2 cell split
 * in two triangles, cells with a missing corner or an edge longer than `max_edge`
 * skipped, as in a depth-jump-aware mesh), searched in a (2 w + 1)^2 window around
 * pixel (u, v). Infinity when no triangle is there. */
double
rangeSurfaceDistance (const GeneratedScene& scene,
                      const Eigen::Vector3d& p,
                      int u,
                      int v,
                      int w,
                      double max_edge)
{
  const int width = scene.camera.width, height = scene.camera.height;
  double best = std::numeric_limits<double>::infinity();
  auto at = [&] (int x, int y) -> const Eigen::Vector3d& {
    return scene.points[static_cast<std::size_t> (y) * width + x];
  };
  auto ok = [&] (const Eigen::Vector3d& a,
                 const Eigen::Vector3d& b,
                 const Eigen::Vector3d& c) {
    return a.allFinite() && b.allFinite() && c.allFinite() &&
           (a - b).norm() < max_edge && (b - c).norm() < max_edge &&
           (c - a).norm() < max_edge;
  };
  for (int y = std::max (0, v - w); y < std::min (height - 1, v + w); ++y)
    for (int x = std::max (0, u - w); x < std::min (width - 1, u + w); ++x) {
      const Eigen::Vector3d &p00 = at (x, y), &p10 = at (x + 1, y),
                            &p01 = at (x, y + 1), &p11 = at (x + 1, y + 1);
      if (ok (p00, p10, p11))
        best = std::min (best, pointTriangleDistance (p, p00, p10, p11));
      if (ok (p00, p11, p01))
        best = std::min (best, pointTriangleDistance (p, p00, p11, p01));
    }
  return best;
}

double
percentile (std::vector<double> x, double q)
{
  std::sort (x.begin(), x.end());
  return x[static_cast<std::size_t> (q * (x.size() - 1))];
}

/** Distances from the visible, camera-facing vertices of model k (posed by `pose`, the
 * rigid pose of the scaled model) to the triangulated range surface. A vertex is
 * visible when it is no deeper than the noise-free z-buffer at its pixel (+0.5 mm) and
 * its 3x3 pixel neighbourhood all shows model k. */
std::vector<double>
visibleVertexDistances (const GeneratedScene& scene,
                        const mesh::TriangleMesh& model,
                        int k,
                        const Eigen::Matrix4d& pose)
{
  const PlacedModel& m = scene.models[k];
  const CameraIntrinsics& c = scene.camera;
  const Eigen::Matrix3d r = pose.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = pose.topRightCorner<3, 1>();
  std::vector<double> distances;
  for (int i = 0; i < model.numVertices(); ++i) {
    const Eigen::Vector3d p = r * (m.scale * model.vertex (i)) + t;
    const Eigen::Vector3d n = r * model.vertexNormals()[i];
    if (!(n.dot (-p.normalized()) > 0.5))
      continue;
    const int u = static_cast<int> (std::lround (c.fx * p.x() / p.z() + c.cx));
    const int v = static_cast<int> (std::lround (c.fy * p.y() / p.z() + c.cy));
    if (u < 1 || v < 1 || u >= c.width - 1 || v >= c.height - 1)
      continue;
    bool inside = true;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        inside =
            inside &&
            scene.model_ids[static_cast<std::size_t> (v + dy) * c.width + u + dx] == k;
    if (!inside ||
        p.z() > scene.depth[static_cast<std::size_t> (v) * c.width + u] + 0.5)
      continue;
    distances.push_back (rangeSurfaceDistance (scene, p, u, v, 2, 10.0));
  }
  return distances;
}

/** Five distinct star-shaped synthetic models. */
std::vector<mesh::TriangleMesh>
syntheticLibrary ()
{
  std::vector<mesh::TriangleMesh> lib;
  for (int i = 0; i < 5; ++i)
    lib.push_back (mesh::makeBumpySphere (1.0, 3, 6, 0.25, 100 + i));
  return lib;
}

SceneGenerator
syntheticGenerator (const SceneSettings& settings)
{
  SceneGenerator g (settings);
  const auto lib = syntheticLibrary();
  for (std::size_t i = 0; i < lib.size(); ++i)
    EXPECT_TRUE (g.addModel ("bumpy" + std::to_string (i), lib[i]));
  return g;
}

template <typename T>
bool
sameBytes (const std::vector<T>& a, const std::vector<T>& b)
{
  return a.size() == b.size() &&
         std::memcmp (a.data(), b.data(), a.size() * sizeof (T)) == 0;
}

} // namespace

// === Rasteriser
// ==========================================================================================

TEST (VirtualRangeScanner, FrontoParallelTriangleHasExactDepthAndProjectedArea)
{
  const CameraIntrinsics c = exactCamera();
  VirtualRangeScanner scanner (c);
  const double z = 1000.0;
  const Eigen::Vector2d a (50.3, 40.7), b (590.1, 101.9), d (233.6, 455.2);
  scanner.addMesh ({backProject (c, a.x(), a.y(), z),
                    backProject (c, b.x(), b.y(), z),
                    backProject (c, d.x(), d.y(), z)},
                   {Eigen::Vector3i (0, 1, 2)},
                   7);
  const double area =
      0.5 * std::abs ((b - a).x() * (d - a).y() - (b - a).y() * (d - a).x());
  const int covered = countObject (scanner, 7);
  EXPECT_NEAR (covered, area, 0.005 * area);
  for (std::size_t i = 0; i < scanner.depth().size(); ++i) {
    if (scanner.objectIds()[i] == 7) {
      ASSERT_NEAR (scanner.depth()[i], z, 1e-9);
      ASSERT_EQ (scanner.faceIds()[i], 0);
    }
    else
      ASSERT_TRUE (std::isinf (scanner.depth()[i]));
  }
}

TEST (VirtualRangeScanner, TiltedPlaneGivesTheRayPlaneDepthEverywhere)
{
  const CameraIntrinsics c = CameraIntrinsics::fromFocalLength (640, 480, 1200.0);
  VirtualRangeScanner scanner (c);
  // A plane through (0, 0, 2000) tilted 30 degrees about x, as a large quad covering
  // the whole image.
  const Eigen::Vector3d n = Eigen::Vector3d (
      0.0, std::sin (30.0 * kPi / 180.0), std::cos (30.0 * kPi / 180.0));
  const Eigen::Vector3d e1 = Eigen::Vector3d::UnitX(), e2 = n.cross (e1);
  const Eigen::Vector3d o (0.0, 0.0, 2000.0);
  const double c0 = n.dot (o);
  std::vector<Eigen::Vector3d> v = {o - 3000 * e1 - 2800 * e2,
                                    o + 3000 * e1 - 2800 * e2,
                                    o + 3000 * e1 + 2800 * e2,
                                    o - 3000 * e1 + 2800 * e2};
  scanner.addMesh (v, {Eigen::Vector3i (0, 1, 2), Eigen::Vector3i (0, 2, 3)}, 0);
  ASSERT_EQ (countObject (scanner, 0), 640 * 480);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) {
      const double expected = c0 / n.dot (scanner.ray (x, y));
      ASSERT_NEAR (scanner.depth()[y * 640 + x], expected, 1e-9 * expected)
          << x << "," << y;
    }
}

TEST (VirtualRangeScanner, SharedEdgesCoverEachPixelExactlyOnce)
{
  // A square whose corners sit exactly on pixel centres, split along its diagonal: the
  // top-left rule must give exactly width * height pixels in total, and the two halves
  // must not both claim a pixel.
  const CameraIntrinsics c = exactCamera();
  const double z = 1000.0;
  const std::vector<Eigen::Vector3d> v = {backProject (c, 100, 50, z),
                                          backProject (c, 300, 50, z),
                                          backProject (c, 300, 170, z),
                                          backProject (c, 100, 170, z)};
  VirtualRangeScanner both (c), first (c), second (c);
  both.addMesh (v, {Eigen::Vector3i (0, 1, 2), Eigen::Vector3i (0, 2, 3)}, 0);
  first.addMesh (v, {Eigen::Vector3i (0, 1, 2)}, 0);
  second.addMesh (
      v, {Eigen::Vector3i (0, 3, 2)}, 0); // opposite winding: faces are two-sided
  EXPECT_EQ (countObject (both, 0), 200 * 120);
  EXPECT_EQ (countObject (first, 0) + countObject (second, 0), 200 * 120);
}

TEST (VirtualRangeScanner, NearerSurfaceWinsAndFarSurfacesAreCulledByTheNearPlane)
{
  const CameraIntrinsics c = exactCamera();
  VirtualRangeScanner scanner (c, 10.0);
  auto quad = [&] (double z, double half) {
    return std::vector<Eigen::Vector3d>{backProject (c, 320 - half, 240 - half, z),
                                        backProject (c, 320 + half, 240 - half, z),
                                        backProject (c, 320 + half, 240 + half, z),
                                        backProject (c, 320 - half, 240 + half, z)};
  };
  const std::vector<Eigen::Vector3i> f = {Eigen::Vector3i (0, 1, 2),
                                          Eigen::Vector3i (0, 2, 3)};
  scanner.addMesh (quad (2000, 100), f, 0);
  scanner.addMesh (quad (1000, 50), f, 1); // nearer, smaller
  scanner.addMesh (quad (5, 200), f, 2);   // in front of the near plane: skipped
  EXPECT_EQ (countObject (scanner, 1), 100 * 100);
  EXPECT_EQ (countObject (scanner, 0), 200 * 200 - 100 * 100);
  EXPECT_EQ (countObject (scanner, 2), 0);
}

// === Occlusion
// ===========================================================================================

TEST (Occlusion, FullyVisibleTiltedSquareHasZeroOcclusion)
{
  // The pixel footprint (z^2 / (fx fy) / cos incidence) must integrate to the true area
  // of a tilted surface.
  const mesh::TriangleMesh square = mesh::makeGridPlane (100.0, 20);
  SceneSettings settings = analyticSettings();
  for (double tilt : {0.0, 40.0, 70.0}) {
    SceneObject o;
    o.name = "square";
    o.mesh = &square;
    o.model_to_scene = translation (Eigen::Vector3d (60.0, -30.0, 1500.0));
    o.model_to_scene.topLeftCorner<3, 3>() =
        Eigen::AngleAxisd (tilt * kPi / 180.0, Eigen::Vector3d::UnitX())
            .toRotationMatrix();
    GeneratedScene scene;
    std::string error;
    ASSERT_TRUE (renderScene ({o}, settings, nullptr, 1, scene, &error)) << error;
    ASSERT_EQ (scene.models.size(), 1u);
    EXPECT_NEAR (scene.models[0].total_area, 200.0 * 200.0, 1e-6);
    EXPECT_NEAR (scene.models[0].occlusion, 0.0, 0.01) << "tilt " << tilt;
    EXPECT_NEAR (scene.clutter, 0.0, 0.01); // the square is the whole scene
  }
}

TEST (Occlusion, UnoccludedSphereShowsItsAnalyticCap)
{
  const double r = 100.0, d = 1800.0;
  const mesh::TriangleMesh sphere = mesh::makeIcosphere (r, 5);
  SceneObject o;
  o.name = "sphere";
  o.mesh = &sphere;
  o.model_to_scene = translation (Eigen::Vector3d (0, 0, d));
  GeneratedScene scene;
  std::string error;
  ASSERT_TRUE (renderScene ({o}, analyticSettings(), nullptr, 1, scene, &error))
      << error;
  // (1 + r/d) / 2 = 0.5278: the back is hidden, and perspective hides a little more
  // than half.
  const double expected = 0.5 * (1.0 + r / d);
  EXPECT_NEAR (sphereOcclusion (r, d, 90.0), expected, 1e-9);
  EXPECT_NEAR (scene.models[0].occlusion, expected, 0.004);
  EXPECT_GT (scene.models[0].occlusion, 0.5);
}

TEST (Occlusion, GrazingCutRemovesTheAnalyticRim)
{
  const double r = 100.0, d = 1800.0;
  const mesh::TriangleMesh sphere = mesh::makeIcosphere (r, 5);
  SceneObject o;
  o.name = "sphere";
  o.mesh = &sphere;
  o.model_to_scene = translation (Eigen::Vector3d (0, 0, d));
  SceneSettings settings = analyticSettings();
  settings.max_incidence_deg = 70.0;
  GeneratedScene scene;
  ASSERT_TRUE (renderScene ({o}, settings, nullptr, 1, scene));
  const double expected = sphereOcclusion (r, d, 70.0);
  EXPECT_GT (expected, 0.5 * (1.0 + r / d) + 0.1);
  EXPECT_NEAR (scene.models[0].occlusion, expected, 0.004);
}

TEST (Occlusion, ModelHiddenBehindALargerOneIsFullyOccluded)
{
  const mesh::TriangleMesh small = mesh::makeIcosphere (50.0, 3),
                           large = mesh::makeIcosphere (200.0, 3);
  SceneObject front, back;
  front.name = "large";
  front.mesh = &large;
  front.model_to_scene = translation (Eigen::Vector3d (0, 0, 1800));
  back.name = "small";
  back.mesh = &small;
  back.model_to_scene = translation (Eigen::Vector3d (10, -5, 2500));
  GeneratedScene scene;
  ASSERT_TRUE (renderScene ({back, front}, analyticSettings(), nullptr, 1, scene));
  EXPECT_EQ (scene.models[0].visible_points, 0);
  EXPECT_DOUBLE_EQ (scene.models[0].occlusion, 1.0);
  EXPECT_NEAR (scene.models[1].occlusion, 0.5 * (1.0 + 200.0 / 1800.0), 0.006);
  // Mian's per-model clutter: everything that is not the model.
  EXPECT_DOUBLE_EQ (scene.models[1].clutter, 0.0);
  EXPECT_DOUBLE_EQ (scene.models[0].clutter, 1.0);
}

TEST (Occlusion, PlaneAddsClutterAndNoiseStaysOnTheRay)
{
  const mesh::TriangleMesh sphere = mesh::makeIcosphere (100.0, 4);
  SceneGenerator g (SceneSettings{});
  const Eigen::Matrix4d plane = g.planeToScene();
  SceneObject o;
  o.name = "sphere";
  o.mesh = &sphere;
  Eigen::Matrix4d on_table = translation (Eigen::Vector3d (0, 0, 100.0));
  o.model_to_scene = plane * on_table;
  SceneSettings settings; // defaults: noise 0.3 mm, plane rendered
  GeneratedScene scene;
  ASSERT_TRUE (renderScene ({o}, settings, &plane, 5, scene));
  EXPECT_TRUE (scene.has_plane);
  EXPECT_GT (scene.clutter, 0.5);
  EXPECT_LT (scene.clutter, 1.0);
  EXPECT_NEAR (scene.clutter, scene.models[0].clutter, 1e-12);
  // Noise is along each ray: the point's direction is the pixel's ray, its range
  // deviates by ~sigma.
  VirtualRangeScanner probe (scene.camera);
  double sum2 = 0.0;
  int n = 0;
  for (int v = 0; v < scene.camera.height; ++v)
    for (int u = 0; u < scene.camera.width; ++u) {
      const std::size_t i = static_cast<std::size_t> (v) * scene.camera.width + u;
      if (!scene.points[i].allFinite())
        continue;
      const Eigen::Vector3d ray = probe.ray (u, v);
      ASSERT_LT ((scene.points[i].normalized() - ray.normalized()).norm(), 1e-9);
      const double dr = scene.points[i].norm() - scene.depth[i] * ray.norm();
      sum2 += dr * dr;
      ++n;
    }
  ASSERT_GT (n, 1000);
  EXPECT_NEAR (std::sqrt (sum2 / n), 0.3, 0.01);
}

// === Generator
// ===========================================================================================

TEST (SceneGenerator, PlacesDistinctScaledNonIntersectingModelsOnThePlane)
{
  // Icospheres: exact non-intersection truth (centre distance >= sum of inradii) and
  // exact contact truth.
  SceneSettings settings;
  EXPECT_EQ (settings.min_diagonal, kDefaultModelDiagonal); // one size by default
  EXPECT_EQ (settings.max_diagonal, kDefaultModelDiagonal);
  settings.min_diagonal = 150.0; // UWA's size range, to test the sampling
  settings.max_diagonal = 400.0;
  SceneGenerator g (settings);
  const mesh::TriangleMesh sphere = mesh::makeIcosphere (1.0, 3);
  for (int i = 0; i < 5; ++i)
    ASSERT_TRUE (g.addModel ("s" + std::to_string (i), sphere));
  double inradius = 1.0; // nearest face plane to the centre (unit sphere)
  for (int f = 0; f < sphere.numFaces(); ++f)
    inradius = std::min (
        inradius,
        std::abs (sphere.faceNormals()[f].dot (sphere.vertex (sphere.face (f)[0]))));
  const Eigen::Matrix4d scene_to_plane = g.planeToScene().inverse();
  int touching = 0;
  for (int index = 0; index < 4; ++index) {
    GeneratedScene scene;
    std::string error;
    ASSERT_TRUE (g.generate (index, scene, &error)) << error;
    ASSERT_GE (scene.models.size(), 4u);
    ASSERT_LE (scene.models.size(), 5u);
    std::vector<int> seen;
    for (const auto& m : scene.models) {
      seen.push_back (m.library_index);
      const double diagonal = m.scale * sphere.boundingBoxDiagonal();
      EXPECT_GE (diagonal, 150.0 - 1e-9);
      EXPECT_LE (diagonal, 400.0 + 1e-9);
      const Eigen::Matrix3d r = m.model_to_scene.topLeftCorner<3, 3>();
      EXPECT_LT ((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-12);
      EXPECT_NEAR (r.determinant(), 1.0, 1e-12);
      EXPECT_GE (m.occlusion, 0.0);
      EXPECT_LE (m.occlusion, settings.max_occlusion);
      EXPECT_GT (m.visible_points, 0);
      // Resting on the table: lowest vertex at z = 0 of the plane frame.
      double zmin = 1e300;
      const Eigen::Matrix4d to_plane = scene_to_plane * m.similarity();
      for (const auto& p : sphere.vertices())
        zmin = std::min (
            zmin,
            (to_plane.topLeftCorner<3, 3>() * p + to_plane.topRightCorner<3, 1>()).z());
      EXPECT_NEAR (zmin, 0.0, 1e-6);
    }
    std::sort (seen.begin(), seen.end());
    EXPECT_TRUE (std::adjacent_find (seen.begin(), seen.end()) == seen.end())
        << "a model placed twice";
    for (std::size_t a = 0; a < scene.models.size(); ++a)
      for (std::size_t b = a + 1; b < scene.models.size(); ++b) {
        const auto &ma = scene.models[a], &mb = scene.models[b];
        const double dist = (ma.model_to_scene.topRightCorner<3, 1>() -
                             mb.model_to_scene.topRightCorner<3, 1>())
                                .norm();
        EXPECT_GE (dist, inradius * (ma.scale + mb.scale))
            << "models " << a << " and " << b << " intersect";
        if (dist < ma.scale + mb.scale + 3.0 * settings.collision_voxel)
          ++touching;
      }
  }
  EXPECT_GT (touching, 4) << "models are expected to be packed against one another";
}

TEST (SceneGenerator, GroundTruthPosesMapModelVerticesOntoTheRangeSurface)
{
  SceneSettings settings;
  SceneGenerator g = syntheticGenerator (settings);
  const auto lib = syntheticLibrary();
  GeneratedScene scene;
  std::string error;
  ASSERT_TRUE (g.generate (2, scene, &error)) << error;
  int checked_models = 0;
  for (int k = 0; k < static_cast<int> (scene.models.size()); ++k) {
    const PlacedModel& m = scene.models[k];
    const mesh::TriangleMesh& model = lib[m.library_index];
    const std::vector<double> d =
        visibleVertexDistances (scene, model, k, m.model_to_scene);
    if (d.size() < 50)
      continue; // too hidden to judge
    ++checked_models;
    EXPECT_LT (percentile (d, 0.5), 0.3) << m.name;
    EXPECT_LT (percentile (d, 0.95), 0.9) << m.name;
    // A pose 1.5 mm off along the optical axis must fail the same check: the test has
    // teeth. (These models are near-spheres, so a rotation about their centre would
    // hardly show; see RealLibraryScene.)
    Eigen::Matrix4d wrong = m.model_to_scene;
    wrong (2, 3) += 1.5;
    const std::vector<double> dw = visibleVertexDistances (scene, model, k, wrong);
    if (dw.size() >= 50) {
      EXPECT_GT (percentile (dw, 0.5), 0.9) << m.name;
    }
  }
  EXPECT_GE (checked_models, 2);

  // Conversely every range point labelled with a model lies on its labelled face, up to
  // the noise.
  for (std::size_t i = 0; i < scene.points.size(); ++i) {
    const int k = scene.model_ids[i];
    if (k < 0)
      continue;
    const PlacedModel& m = scene.models[k];
    const mesh::TriangleMesh& model = lib[m.library_index];
    const Eigen::Matrix3d r = m.model_to_scene.topLeftCorner<3, 3>();
    const Eigen::Vector3d n = r * model.faceNormals()[scene.face_ids[i]];
    const Eigen::Vector3d a =
        r * (m.scale * model.vertex (model.face (scene.face_ids[i])[0])) +
        m.model_to_scene.topRightCorner<3, 1>();
    ASSERT_LT (std::abs (n.dot (scene.points[i] - a)), 5.0 * settings.noise_sigma);
  }
}

TEST (SceneGenerator, SameSeedGivesIdenticalScenesAndOtherSeedsDiffer)
{
  SceneSettings settings;
  settings.seed = 11;
  SceneGenerator a = syntheticGenerator (settings), b = syntheticGenerator (settings);
  GeneratedScene warmup, sa, sb;
  ASSERT_TRUE (
      b.generate (0, warmup)); // scene 3 must not depend on what was generated before
  ASSERT_TRUE (a.generate (3, sa));
  ASSERT_TRUE (b.generate (3, sb));
  EXPECT_TRUE (sameBytes (sa.points, sb.points));
  EXPECT_TRUE (sameBytes (sa.model_ids, sb.model_ids));
  EXPECT_TRUE (sameBytes (sa.depth, sb.depth));
  ASSERT_EQ (sa.models.size(), sb.models.size());
  for (std::size_t k = 0; k < sa.models.size(); ++k) {
    EXPECT_EQ (sa.models[k].name, sb.models[k].name);
    EXPECT_EQ (std::memcmp (sa.models[k].model_to_scene.data(),
                            sb.models[k].model_to_scene.data(),
                            16 * sizeof (double)),
               0);
    EXPECT_EQ (sa.models[k].occlusion, sb.models[k].occlusion);
  }
  EXPECT_EQ (sa.clutter, sb.clutter);

  settings.seed = 12;
  SceneGenerator c = syntheticGenerator (settings);
  GeneratedScene sc, s4;
  ASSERT_TRUE (c.generate (3, sc));
  EXPECT_FALSE (sameBytes (sa.points, sc.points));
  ASSERT_TRUE (a.generate (4, s4));
  EXPECT_FALSE (sameBytes (sa.points, s4.points));
}

TEST (SceneGenerator, BadInputIsRejectedWithAMessage)
{
  std::string error;
  SceneGenerator empty;
  GeneratedScene scene;
  EXPECT_FALSE (empty.generate (0, scene, &error));
  EXPECT_NE (error.find ("empty"), std::string::npos);
  EXPECT_FALSE (empty.addModel ("nothing", mesh::TriangleMesh(), &error));
  EXPECT_NE (error.find ("nothing"), std::string::npos);

  SceneSettings bad;
  bad.min_models = 6;
  EXPECT_FALSE (bad.validate (&error));
  EXPECT_NE (error.find ("models per scene"), std::string::npos);
  bad = SceneSettings();
  bad.min_diagonal = 500.0;
  EXPECT_FALSE (bad.validate (&error));
  bad = SceneSettings();
  bad.noise_sigma = std::nan ("");
  EXPECT_FALSE (bad.validate (&error));
  SceneGenerator g = syntheticGenerator (bad);
  EXPECT_FALSE (g.generate (0, scene, &error));

  SceneObject null_mesh;
  EXPECT_FALSE (renderScene ({null_mesh}, SceneSettings(), nullptr, 1, scene, &error));
  const mesh::TriangleMesh sphere = mesh::makeIcosphere (1.0, 1);
  SceneObject sheared;
  sheared.mesh = &sphere;
  sheared.model_to_scene (0, 1) = 0.5;
  EXPECT_FALSE (renderScene ({sheared}, SceneSettings(), nullptr, 1, scene, &error));
  EXPECT_NE (error.find ("rigid"), std::string::npos);

  // An impossible scene (150-400 mm models on a 100 mm table) fails cleanly instead of
  // looping.
  SceneSettings huge;
  huge.plane_size = 100.0;
  huge.placement_attempts = 3;
  huge.scene_restarts = 2;
  SceneGenerator h = syntheticGenerator (huge);
  EXPECT_FALSE (h.generate (0, scene, &error));
  EXPECT_NE (error.find ("restarts"), std::string::npos);
}

TEST (SceneGenerator, RealLibraryScene)
{
  // dino.off is COFF, which mesh::readOFF rejects; the app converts it, this test uses
  // the plain OFF ones.
  const std::vector<std::string> names = {"armadillo", "bull", "homer"};
  SceneGenerator g;
  std::vector<mesh::TriangleMesh> meshes;
  for (const auto& n : names) {
    const std::string path = dataPath ("models/" + n + ".off");
    if (!fileExists (path))
      GTEST_SKIP() << "data not found: " << path << " (set PCL_MCHMM_DATA_DIR)";
    mesh::PolygonSoup soup;
    std::string error;
    ASSERT_TRUE (mesh::readOFF (path, soup, &error)) << error;
    mesh::TriangleMesh m;
    ASSERT_TRUE (
        m.build (soup.vertices, soup.polygons, mesh::MeshBuildSettings(), &error))
        << error;
    meshes.push_back (std::move (m));
    ASSERT_TRUE (g.addModel (n, meshes.back()));
  }
  GeneratedScene scene;
  std::string error;
  ASSERT_TRUE (g.generate (0, scene, &error)) << error;
  EXPECT_EQ (scene.models.size(),
             3u); // a library smaller than min_models gives all its models
  int checked = 0;
  for (int k = 0; k < static_cast<int> (scene.models.size()); ++k) {
    const PlacedModel& m = scene.models[k];
    EXPECT_GT (m.occlusion, 0.5)
        << m.name; // at least the back and the bottom are hidden
    const std::vector<double> d =
        visibleVertexDistances (scene, meshes[m.library_index], k, m.model_to_scene);
    if (d.size() < 50)
      continue;
    ++checked;
    EXPECT_LT (percentile (d, 0.5), 0.35) << m.name;
    EXPECT_LT (percentile (d, 0.9), 1.0) << m.name;
    // Turned by 2 degrees about its centre, the model no longer lies on the scan.
    Eigen::Matrix4d wrong = m.model_to_scene;
    const Eigen::Vector3d centre =
        m.model_to_scene.topLeftCorner<3, 3>() *
            (m.scale * meshes[m.library_index].boundingBox().center()) +
        m.model_to_scene.topRightCorner<3, 1>();
    const Eigen::Matrix3d turn =
        Eigen::AngleAxisd (2.0 * kPi / 180.0, Eigen::Vector3d (1, 1, 1).normalized())
            .toRotationMatrix();
    wrong.topLeftCorner<3, 3>() = turn * m.model_to_scene.topLeftCorner<3, 3>();
    wrong.topRightCorner<3, 1>() =
        turn * (m.model_to_scene.topRightCorner<3, 1>() - centre) + centre;
    const std::vector<double> dw =
        visibleVertexDistances (scene, meshes[m.library_index], k, wrong);
    if (dw.size() >= 50) {
      EXPECT_GT (percentile (dw, 0.9), 1.0) << m.name;
    }
  }
  EXPECT_GE (checked, 2);
}
