// The multi-view registration run (evaluation/multiview_registration.h) end to end on
// a small synthetic case: three rigidly moved copies of one surface with a ground
// truth, registered by FPFH on the MC-HMM keypoints, must come back at the true poses,
// and the report must say so in every form it gives (JSON, CSV, poses).
#include <pcl_mchmm/evaluation/multiview_registration.h>
#include <pcl_mchmm/mesh/off_io.h>
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/mesh/stanford_conf.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <filesystem>
#include <sstream>

namespace {

using namespace pcl_mchmm;
using namespace pcl_mchmm::evaluation;

class SyntheticViews : public ::testing::Test {
protected:
  void
  SetUp () override
  {
    // One folder per test: ctest runs the tests of this fixture in parallel
    // processes, and a shared folder is removed under a running test.
    dir_ = ::testing::TempDir() + "multiview_registration_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::create_directories (dir_);
    const mesh::TriangleMesh surface = mesh::makeBumpySphere (0.1, 4, 10, 0.25, 5);
    std::vector<mesh::ScanPose> truth;
    for (int v = 0; v < 3; ++v) {
      // world_from_view: a turn about a tilted axis and a shift (metres: the data
      // unit).
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.rotate (
          Eigen::AngleAxisd (0.6 * v, Eigen::Vector3d (0.3, 1.0, 0.2).normalized()));
      pose.pretranslate (Eigen::Vector3d (0.02 * v, -0.01 * v, 0.03));
      mesh::PolygonSoup soup;
      for (const auto& p : surface.vertices())
        soup.vertices.push_back (pose.inverse() * p);
      for (const auto& f : surface.faces())
        soup.polygons.push_back ({f[0], f[1], f[2]});
      const std::string name = "view" + std::to_string (v) + ".off";
      ASSERT_TRUE (mesh::writeOFF (dir_ + "/" + name, soup));
      paths_.push_back (dir_ + "/" + name);
      truth.push_back ({name, pose});
    }
    ASSERT_TRUE (mesh::writeStanfordConf (dir_ + "/truth.conf", truth));
    settings_.conf_path = dir_ + "/truth.conf";
    settings_.descriptor.num_threads = 1;
    settings_.descriptor.support_radius = 0.04;
  }
  void
  TearDown () override
  {
    std::filesystem::remove_all (dir_);
  }
  std::string dir_;
  std::vector<std::string> paths_;
  MultiviewSettings settings_;
};

/// Issue #21: absolute gates at the wrong scale. Data said to be in nanometres (voxel
/// and gates a billion units wide) or in kilometres (gates of 2e-4 d_K) is refused
/// with a message naming --unit-mm, not registered with meaningless ICP.
TEST_F (SyntheticViews, UnitsThatMakeTheIcpGatesMeaninglessAreRefused)
{
  for (const double unit_mm : {1e-6, 1e6}) {
    MultiviewSettings settings = settings_;
    settings.unit_mm = unit_mm;
    MultiviewData data;
    std::string error;
    EXPECT_FALSE (loadMultiview (paths_, settings, data, &error)) << unit_mm;
    EXPECT_NE (error.find ("--unit-mm"), std::string::npos) << error;
  }
}

TEST_F (SyntheticViews, FPFHRecoversTheTruePoses)
{
  MultiviewData data;
  std::string error;
  std::ostringstream log;
  ASSERT_TRUE (loadMultiview (paths_, settings_, data, &error, &log)) << error;
  EXPECT_TRUE (data.have_gt);
  EXPECT_DOUBLE_EQ (data.d_k, 0.04);
  // Every pair of three views, target i < source j.
  ASSERT_EQ (data.pair_list,
             (std::vector<std::pair<int, int>>{{0, 1}, {0, 2}, {1, 2}}));
  // Whole copies of one surface: the true overlap is (nearly) complete.
  for (double overlap : data.gt_overlap)
    EXPECT_GT (overlap, 0.9);

  MultiviewRun run;
  ASSERT_TRUE (registerMultiview ("fpfh", data, run, &error, &log)) << error;
  ASSERT_EQ (run.records.size(), 3u);
  for (const auto& rec : run.records) {
    EXPECT_TRUE (rec.converged) << rec.message;
    EXPECT_GT (rec.inliers, 10);
  }
  const MultiviewReport report = evaluateMultiview (data, run);
  EXPECT_EQ (report.reached, 3);
  EXPECT_EQ (report.overlapping_pairs, 3);
  EXPECT_EQ (report.overlapping_ok, 3);
  EXPECT_EQ (report.wrong_kept, 0);
  ASSERT_TRUE (report.has_view_errors);
  EXPECT_LT (report.max_rot, 0.5);      // degrees
  EXPECT_LT (report.max_centroid, 2.0); // mm, at d_K = 40 mm
  // The poses it reports are the truth's.
  ASSERT_EQ (report.conf.size(), 3u);
  for (int v = 0; v < 3; ++v)
    EXPECT_LT (mesh::rotationErrorDegrees (report.world_poses[v].topLeftCorner<3, 3>(),
                                           data.views[v].gt.topLeftCorner<3, 3>()),
               0.5)
        << "view " << v;
  // The summary: one entry per pair and per view, the figures above in "global".
  const nlohmann::json& s = report.summary;
  EXPECT_EQ (s["views"], 3);
  EXPECT_EQ (s["method"], "fpfh");
  EXPECT_EQ (s["pairs"].size(), 3u);
  EXPECT_EQ (s["per_view"].size(), 3u);
  EXPECT_EQ (s["global"]["reached_views"], 3);
  EXPECT_EQ (s["global"]["overlapping_pairs_within_5deg"], 3);
  EXPECT_EQ (report.global, s["global"]);
  EXPECT_DOUBLE_EQ (s["inlier_threshold"].get<double>(), 0.25 * 0.04);
  EXPECT_EQ (s["pairs"][0]["pair"], "view0.off-view1.off");
  // pairs.csv: a header and one line per pair.
  EXPECT_EQ (std::count (report.pairs_csv.begin(), report.pairs_csv.end(), '\n'), 4);
  EXPECT_EQ (report.pairs_csv.rfind ("pair,target,source,gt_overlap", 0), 0u);
}

/// Issue #18: Open3D's pipeline as a baseline in the same harness. It must find the
/// true poses on the easy case, fill the records and graph that evaluateMultiview
/// reads, and refuse settings it cannot run with.
TEST_F (SyntheticViews, Open3DBaselineRecoversTheTruePoses)
{
  MultiviewData data;
  std::string error;
  ASSERT_TRUE (loadMultiview (paths_, settings_, data, &error)) << error;
  MultiviewRun run;
#ifdef PCL_MCHMM_HAVE_OPEN3D
  ASSERT_TRUE (registerMultiview ("open3d", data, run, &error)) << error;
  ASSERT_EQ (run.records.size(), 3u);
  for (const auto& rec : run.records) {
    EXPECT_TRUE (rec.converged) << rec.message;
    EXPECT_TRUE (rec.refined) << rec.message;
  }
  const MultiviewReport report = evaluateMultiview (data, run);
  EXPECT_EQ (report.reached, 3);
  EXPECT_EQ (report.overlapping_ok, 3); // RANSAC poses within 5 degrees
  EXPECT_EQ (report.wrong_kept, 0);
  EXPECT_EQ (report.edges_kept, 3); // no true edge pruned by the pose graph
  ASSERT_TRUE (report.has_view_errors);
  EXPECT_LT (report.max_rot, 0.5);      // degrees
  EXPECT_LT (report.max_centroid, 2.0); // mm, at d_K = 40 mm
  EXPECT_EQ (report.summary["method"], "open3d");

  data.settings.open3d.voxel_ratio = 0.0;
  EXPECT_FALSE (registerMultiview ("open3d", data, run, &error));
  EXPECT_NE (error.find ("voxel_ratio"), std::string::npos) << error;
#else
  EXPECT_FALSE (registerMultiview ("open3d", data, run, &error));
  EXPECT_NE (error.find ("no Open3D"), std::string::npos) << error;
#endif
}

/// Issue #18: a first view that registers with nothing (here a flat patch in place of
/// view0) must not leave the others unreached: the graph starts from another view, the
/// report says which, and the errors are measured in that view's frame.
TEST_F (SyntheticViews, AFirstViewThatMatchesNothingDoesNotCutOffTheOthers)
{
  mesh::PolygonSoup plane;
  const mesh::TriangleMesh flat = mesh::makeGridPlane (0.1, 40, 0.0, 1);
  for (const auto& p : flat.vertices())
    plane.vertices.push_back (p);
  for (const auto& f : flat.faces())
    plane.polygons.push_back ({f[0], f[1], f[2]});
  // Under a new name (the views of earlier tests in this process are registered as
  // inputs, which no writer may replace), with view0's ground-truth pose.
  std::string error;
  const std::string plane_path = dir_ + "/plane0.off";
  ASSERT_TRUE (mesh::writeOFF (plane_path, plane, &error)) << error;
  std::vector<mesh::ScanPose> truth;
  ASSERT_TRUE (mesh::readStanfordConf (settings_.conf_path, truth, &error)) << error;
  ASSERT_EQ (truth.front().file, "view0.off");
  truth.front().file = "plane0.off";
  MultiviewSettings settings = settings_;
  settings.conf_path = dir_ + "/cut.conf";
  ASSERT_TRUE (mesh::writeStanfordConf (settings.conf_path, truth));
  std::vector<std::string> paths = paths_;
  paths[0] = plane_path;
  MultiviewData data;
  ASSERT_TRUE (loadMultiview (paths, settings, data, &error)) << error;
  MultiviewRun run;
  ASSERT_TRUE (registerMultiview ("fpfh", data, run, &error)) << error;
  const MultiviewReport report = evaluateMultiview (data, run);
  EXPECT_EQ (report.reached, 2);
  EXPECT_FALSE (run.graph.reached[0]);
  EXPECT_EQ (report.global["reference_view"], "view1.off");
  EXPECT_EQ (run.graph.reference, 1);
  ASSERT_TRUE (report.has_view_errors);
  EXPECT_LT (report.max_rot, 0.5); // degrees
}

TEST_F (SyntheticViews, FailuresSayWhy)
{
  MultiviewData data;
  std::string error;
  std::vector<std::string> paths = paths_;
  paths.push_back (dir_ + "/missing.off");
  EXPECT_FALSE (loadMultiview (paths, settings_, data, &error));
  EXPECT_NE (error.find ("missing.off"), std::string::npos) << error;
  ASSERT_TRUE (loadMultiview (paths_, settings_, data, &error)) << error;
  MultiviewRun run;
  EXPECT_FALSE (registerMultiview ("nope", data, run, &error));
  EXPECT_NE (error.find ("unknown method nope"), std::string::npos) << error;
  EXPECT_TRUE (isMultiviewMethod ("prerejective"));
  EXPECT_FALSE (isMultiviewMethod ("nope"));
}

} // namespace
