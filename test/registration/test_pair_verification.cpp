// Pair verification (issue #18 item 2) on real scans: the Stanford bunny pairs at their
// true poses pass, the same pairs with the pose rotated by 30 degrees (about the target
// view's centre, where a chance RANSAC pose would put it) or by 180 degrees are
// rejected. And a synthetic check of the free-space reasoning: a plane seen from above,
// and a copy of it moved towards the scanner is a free-space violation.

#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/stanford_conf.h>
#include <pcl_mchmm/registration/pair_verification.h>

#include <pcl/console/print.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cstdlib>
#include <iostream>

using namespace pcl_mchmm;
using namespace pcl_mchmm::registration;

namespace {

Eigen::Matrix4d
aboutPoint (double angle_deg, const Eigen::Vector3d& axis, const Eigen::Vector3d& c)
{
  Eigen::Isometry3d m =
      Eigen::Translation3d (c) *
      Eigen::AngleAxisd (angle_deg * M_PI / 180.0, axis.normalized()) *
      Eigen::Translation3d (-c);
  return m.matrix();
}

/// A wavy height field z = f(x, y) on a grid of spacing h, triangulated.
std::shared_ptr<mesh::TriangleMesh>
heightField (int n, double h)
{
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> f;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = (i - n / 2) * h, y = (j - n / 2) * h;
      v.emplace_back (x, y, 0.05 * std::sin (8.0 * x) * std::cos (6.0 * y));
    }
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      const int a = i * n + j, b = a + 1, c = a + n, d = c + 1;
      f.emplace_back (a, c, b);
      f.emplace_back (b, c, d);
    }
  auto m = std::make_shared<mesh::TriangleMesh>();
  std::string error;
  EXPECT_TRUE (m->build (v, f, mesh::MeshBuildSettings(), &error)) << error;
  return m;
}

} // namespace

TEST (PairVerification, FreeSpaceViolationsOnASyntheticSurface)
{
  // Both "views" are the same surface in the same frame, scanner 2 units above.
  auto surface = heightField (60, 0.02);
  const Eigen::Vector3d viewpoint (0.0, 0.0, 2.0);
  PairVerificationSettings settings;
  VerificationView a, b;
  std::string error;
  ASSERT_TRUE (a.setView (surface, viewpoint, settings, &error)) << error;
  ASSERT_TRUE (b.setView (surface, viewpoint, settings, &error)) << error;
  const PairVerificationResult same =
      verifyPair (a, b, Eigen::Matrix4d::Identity(), settings);
  EXPECT_TRUE (same.accepted);
  EXPECT_GT (same.consistent_fraction, 0.99);
  EXPECT_GT (same.overlap_fraction, 0.95);
  // Lifted towards the scanner by 10 tau: every point floats in the free space the
  // scanner saw through.
  Eigen::Matrix4d up = Eigen::Matrix4d::Identity();
  up (2, 3) = 10.0 * a.scan().distance();
  const PairVerificationResult lifted = verifyPair (a, b, up, settings);
  EXPECT_FALSE (lifted.accepted);
  EXPECT_LT (lifted.source_in_target.visible_fraction, 0.05);
  EXPECT_GT (lifted.source_in_target.conflicts, 1000);
  // Pushed away from the scanner: hidden behind the surface, neither support nor
  // contradiction from that side; no overlap, so rejected.
  up (2, 3) = -10.0 * a.scan().distance();
  const PairVerificationResult pushed = verifyPair (a, b, up, settings);
  EXPECT_FALSE (pushed.accepted);
  EXPECT_GT (pushed.source_in_target.occluded, 1000);
  // Bad settings fail with a message.
  settings.samples = 3;
  EXPECT_FALSE (a.setView (surface, viewpoint, settings, &error));
  EXPECT_FALSE (error.empty());
}

TEST (PairVerification, BunnyTruePosesPassRotatedPosesFail)
{
  const std::string dir = dataPath ("stanford/bunny");
  if (!fileExists (dir + "/bun.conf"))
    GTEST_SKIP() << "bunny scans not found under " << dir;
  pcl::console::setVerbosityLevel (pcl::console::L_ERROR);
  std::vector<mesh::ScanPose> conf;
  std::string error;
  ASSERT_TRUE (mesh::readStanfordConf (dir + "/bun.conf", conf, &error)) << error;
  std::vector<std::string> names = {"bun000", "bun045", "bun090", "bun315", "top3"};
  if (std::getenv ("PCL_MCHMM_ALL_BUNNY_PAIRS"))
    names = {"bun000",
             "bun045",
             "bun090",
             "bun180",
             "bun270",
             "bun315",
             "chin",
             "ear_back",
             "top2",
             "top3"};
  const int n = static_cast<int> (names.size());
  PairVerificationSettings settings;
  std::vector<std::unique_ptr<VerificationView>> views;
  std::vector<Eigen::Matrix4d> world (n);
  std::vector<Eigen::Vector3d> centres (n);
  for (int v = 0; v < n; ++v) {
    auto m = std::make_shared<mesh::TriangleMesh>();
    ASSERT_TRUE (io::loadTriangleMesh (dir + "/" + names[v] + ".ply", *m, &error))
        << error;
    views.push_back (std::make_unique<VerificationView>());
    ASSERT_TRUE (
        views.back()->setView (m, io::RangeScanSettings().viewpoint, settings, &error))
        << error;
    for (const auto& p : conf)
      if (p.file == names[v] + ".ply")
        world[v] = p.scan_to_world.matrix();
    centres[v] = Eigen::Vector3d::Zero();
    for (const auto& p : views.back()->points())
      centres[v] += p / static_cast<double> (views.back()->points().size());
  }
  int accepted_true = 0, accepted_wrong = 0, pairs = 0, overlapping = 0;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const Eigen::Matrix4d truth = world[i].inverse() * world[j];
      const PairVerificationResult t =
          verifyPair (*views[i], *views[j], truth, settings);
      ++pairs;
      // Pairs that share real surface (>= 10% of one view on the other) must pass.
      const bool overlap = t.overlap_fraction >= 0.10;
      overlapping += overlap;
      accepted_true += t.accepted;
      if (overlap)
        EXPECT_TRUE (t.accepted)
            << names[i] << "-" << names[j] << " consistent " << t.consistent_fraction
            << " overlap " << t.overlap_fraction;
      for (const double angle : {30.0, 180.0}) {
        const Eigen::Matrix4d wrong =
            aboutPoint (angle, Eigen::Vector3d (0.2, 1.0, 0.3), centres[i]) * truth;
        const PairVerificationResult w =
            verifyPair (*views[i], *views[j], wrong, settings);
        accepted_wrong += w.accepted;
        EXPECT_FALSE (w.accepted)
            << names[i] << "-" << names[j] << " at " << angle << " deg: consistent "
            << w.consistent_fraction << " overlap " << w.overlap_fraction;
        std::cout << names[i] << "-" << names[j] << " true " << t.consistent_fraction
                  << " / " << t.overlap_fraction << "  rot" << angle << " "
                  << w.consistent_fraction << " / " << w.overlap_fraction << "\n";
      }
    }
  std::cout << "true poses accepted " << accepted_true << " / " << pairs << " ("
            << overlapping << " with >= 10% overlap), wrong poses accepted "
            << accepted_wrong << " / " << 2 * pairs << "\n";
  EXPECT_EQ (accepted_wrong, 0);
}
