#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/mesh/smoothing.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

namespace pcl_mchmm {
namespace mesh {
namespace {

double
radialRms (const TriangleMesh& m, double radius)
{
  double sum = 0.0;
  for (const auto& p : m.vertices())
    sum += (p.norm() - radius) * (p.norm() - radius);
  return std::sqrt (sum / m.numVertices());
}

TEST (TaubinSmoothing, RemovesNoiseWithoutShrinkingASphere)
{
  const TriangleMesh sphere = makeIcosphere (1.0, 4);
  const double edge = sphere.meanEdgeLength();
  const TriangleMesh noisy = addVertexNoise (sphere, 0.3 * edge, 5);
  TaubinSettings settings;
  settings.iterations = 10;
  TriangleMesh smoothed;
  std::string error;
  ASSERT_TRUE (smoothTaubin (noisy, settings, smoothed, &error)) << error;
  ASSERT_EQ (smoothed.numVertices(), noisy.numVertices());
  ASSERT_EQ (smoothed.numFaces(), noisy.numFaces());
  EXPECT_EQ (smoothed.faces(), noisy.faces());
  // Distance to the true sphere: the noise (0.3 edge per axis) drops by > 2.5x, and the
  // mean radius stays within 1% (plain Laplacian smoothing shrinks by several %).
  const double before = radialRms (noisy, 1.0), after = radialRms (smoothed, 1.0);
  double mean_radius = 0.0;
  for (const auto& p : smoothed.vertices())
    mean_radius += p.norm() / smoothed.numVertices();
  std::printf ("[ taubin ] radial RMS %.4f -> %.4f, mean radius %.4f\n",
               before,
               after,
               mean_radius);
  EXPECT_LT (after, before / 2.5);
  EXPECT_NEAR (mean_radius, 1.0, 0.01);
  // The same copy on two threads, to the bit.
  TriangleMesh threaded;
  settings.num_threads = 2;
  ASSERT_TRUE (smoothTaubin (noisy, settings, threaded));
  EXPECT_EQ (threaded.vertices(), smoothed.vertices());
  settings.num_threads = 1;
  // Zero iterations: the same positions.
  settings.iterations = 0;
  ASSERT_TRUE (smoothTaubin (noisy, settings, smoothed));
  EXPECT_EQ (smoothed.vertices(), noisy.vertices());
}

TEST (TaubinSmoothing, BordersMoveAlongTheBorderOnly)
{
  // A noisy-in-z grid plane: interior vertices flatten; border vertices average their
  // two border neighbours only, so a straight border stays on its line (y = -1 here)
  // and the interior does not pull it inwards. Only the corners round off, and that
  // fades along the border (below 2e-3 half a side away).
  const TriangleMesh plane = makeGridPlane (1.0, 20);
  std::vector<Eigen::Vector3d> v = plane.vertices();
  for (std::size_t i = 0; i < v.size(); ++i)
    v[i].z() = 0.02 * std::sin (17.0 * i);
  TriangleMesh bumpy;
  ASSERT_TRUE (bumpy.build (v, plane.faces(), plane.settings()));
  TaubinSettings settings;
  settings.iterations = 20;
  TriangleMesh smoothed;
  ASSERT_TRUE (smoothTaubin (bumpy, settings, smoothed));
  double z_before = 0.0, z_after = 0.0;
  for (int i = 0; i < bumpy.numVertices(); ++i) {
    if (bumpy.isBoundaryVertex (i)) {
      if (std::abs (bumpy.vertex (i).y() + 1.0) < 1e-12 &&
          std::abs (bumpy.vertex (i).x()) < 0.5) {
        EXPECT_NEAR (smoothed.vertex (i).y(), -1.0, 2e-3) << i;
      }
      continue;
    }
    z_before = std::max (z_before, std::abs (bumpy.vertex (i).z()));
    z_after = std::max (z_after, std::abs (smoothed.vertex (i).z()));
  }
  EXPECT_LT (z_after, 0.5 * z_before);
}

TEST (TaubinSmoothing, BadInput)
{
  const TriangleMesh sphere = makeIcosphere (1.0, 2);
  TriangleMesh out;
  std::string error;
  TaubinSettings bad;
  bad.iterations = -1;
  EXPECT_FALSE (smoothTaubin (sphere, bad, out, &error));
  EXPECT_NE (error.find ("smoothTaubin"), std::string::npos);
  bad = TaubinSettings();
  bad.mu = -0.4; // |mu| <= lambda: shrinks
  EXPECT_FALSE (smoothTaubin (sphere, bad, out, &error));
  bad = TaubinSettings();
  bad.lambda = std::nan ("");
  EXPECT_FALSE (smoothTaubin (sphere, bad, out, &error));
  EXPECT_FALSE (smoothTaubin (TriangleMesh(), TaubinSettings(), out, &error));
  EXPECT_TRUE (out.empty());
}

} // namespace
} // namespace mesh
} // namespace pcl_mchmm
