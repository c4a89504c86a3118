// The TOSCA protocol (evaluation/tosca_protocol.h): the result JSON's structure and
// arithmetic on hand-filled results, and a small synthetic end-to-end run, where a pose
// identical to the reference must rank every true correspondent first.
#include <pcl_mchmm/evaluation/tosca_protocol.h>
#include <pcl_mchmm/mesh/off_io.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <sstream>

namespace {

using namespace pcl_mchmm;
using namespace pcl_mchmm::evaluation;

ClassResult
handResult (std::vector<double> primary, std::vector<double> other)
{
  ClassResult r;
  r.keypoints = static_cast<int> (primary.size());
  r.valid_reference = r.keypoints - 1;
  r.support_radius = 2.5;
  r.curves["l2"] = std::move (primary);
  r.curves["other"] = std::move (other);
  return r;
}

TEST (ToscaProtocol, ClassJsonReadsTheCurveAndClampsShortOnes)
{
  ClassResult r = handResult ({0.5, 0.6, 0.7}, {0.1, 0.2, 0.3});
  r.match_seconds = 1.5;
  const nlohmann::json c = classJson (r, "l2");
  EXPECT_EQ (c["keypoints"], 3);
  EXPECT_EQ (c["valid_reference_keypoints"], 2);
  EXPECT_DOUBLE_EQ (c["support_radius"].get<double>(), 2.5);
  EXPECT_DOUBLE_EQ (c["p1"].get<double>(), 0.5);
  // Three keypoints: P@5 and P@15 are the curve's last value.
  EXPECT_DOUBLE_EQ (c["p5"].get<double>(), 0.7);
  EXPECT_DOUBLE_EQ (c["p15"].get<double>(), 0.7);
  EXPECT_EQ (c["curve"].size(), 3u);
  EXPECT_DOUBLE_EQ (classJson (r, "other")["p1"].get<double>(), 0.1);
  // The twin diagnostic only when it was computed.
  EXPECT_FALSE (classJsonWithTwins (r, "l2").contains ("keypoints_with_mirror_twin"));
  r.keypoints_with_mirror_twin = 2;
  r.rank1_misses = 4;
  r.rank1_misses_to_mirror_twin = 1;
  const nlohmann::json t = classJsonWithTwins (r, "l2");
  EXPECT_EQ (t["keypoints_with_mirror_twin"], 2);
  EXPECT_EQ (t["rank1_misses"], 4);
  EXPECT_EQ (t["rank1_misses_to_mirror_twin"], 1);
}

TEST (ToscaProtocol, ResultJsonAveragesClassesAndReportsEveryVariant)
{
  ToscaSettings settings;
  settings.csls_k = 5;
  settings.radius_scales.scale["shot"] = 0.6;
  DescriptorRun run;
  run.engine = makeEngine ("shot", settings.descriptor, settings.score);
  ASSERT_TRUE (run.engine);
  std::vector<double> a (20, 1.0), b (20, 0.5);
  a[0] = 0.2;
  b[0] = 0.4;
  run.results["cat"] = handResult (a, b);
  run.results["dog"] = handResult (b, a);
  run.order = {"cat", "dog"};
  run.describe_seconds = 2.0;
  run.described = 4;
  const nlohmann::json out = resultJson (run, settings);
  EXPECT_EQ (out["descriptor"], "shot");
  EXPECT_EQ (out["score"], "l2");
  EXPECT_EQ (out["normalized"], false);
  EXPECT_EQ (out["classes"].size(), 2u);
  EXPECT_DOUBLE_EQ (out["mean"]["p1"].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ (out["mean"]["p5"].get<double>(), 0.75);
  // Only the engine's variants ("l2") enter the ablation.
  EXPECT_EQ (out["ablation"].size(), 1u);
  EXPECT_DOUBLE_EQ (out["ablation"]["l2"]["p1"].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ (out["seconds"]["describe_ms_per_keypoint"].get<double>(), 500.0);
  EXPECT_DOUBLE_EQ (out["settings"]["radius_scale"].get<double>(), 0.6);
  EXPECT_EQ (out["settings"]["csls_k"], 5);
  EXPECT_TRUE (out["settings"].contains ("baseline_smoothing")); // not MC-HMM
  EXPECT_EQ (out["settings"]["support_box"], "aabb"); // the protocol's default box
  EXPECT_FALSE (out.contains ("noise_levels"));

  std::vector<DescriptorRun> runs;
  runs.push_back (std::move (run));
  const std::string table = markdownTable (runs, false);
  EXPECT_NE (table.find ("| shot | l2 | 0.20 / 1.00 / 1.00 | 0.40 / 0.50 / 0.50 | "
                         "**0.30** / 0.75 / 0.75 | 500.0 |"),
             std::string::npos)
      << table;
}

class SyntheticClass : public ::testing::Test {
protected:
  void
  SetUp () override
  {
    // One folder per test: ctest runs the tests of this fixture in parallel
    // processes, and a shared folder is removed under a running test.
    dir_ = ::testing::TempDir() + "tosca_protocol_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::create_directories (dir_);
    const mesh::TriangleMesh blob = mesh::makeBumpySphere (1.0, 3, 8, 0.25, 3);
    write (blob, dir_ + "/blob0.off");
    write (blob, dir_ + "/blob1.off");
    write (mesh::makeIcosphere (1.0, 1), dir_ + "/other0.off");
    write (mesh::makeIcosphere (1.0, 2), dir_ + "/other1.off");
    settings_.data_dir = dir_;
    settings_.classes = {"blob"};
    settings_.descriptors = {"fpfh"};
    settings_.descriptor.num_threads = 1;
    // d_K: a fifth of the sphere, so that every FPFH sees a few hundred vertices.
    settings_.descriptor.support_radius = 0.4;
  }
  void
  TearDown () override
  {
    std::filesystem::remove_all (dir_);
  }
  static void
  write (const mesh::TriangleMesh& m, const std::string& path)
  {
    mesh::PolygonSoup soup;
    soup.vertices = m.vertices();
    for (const auto& f : m.faces())
      soup.polygons.push_back ({f[0], f[1], f[2]});
    ASSERT_TRUE (mesh::writeOFF (path, soup));
  }
  std::string dir_;
  ToscaSettings settings_;
};

TEST_F (SyntheticClass, PoseFilesAreSortedByPoseNumber)
{
  write (mesh::makeIcosphere (1.0, 0), dir_ + "/blob10.off");
  const auto poses = poseFiles (dir_, "blob");
  ASSERT_EQ (poses.size(), 3u);
  EXPECT_EQ (poses[0].first, 0);
  EXPECT_EQ (poses[1].first, 1);
  EXPECT_EQ (poses[2].first, 10);
  EXPECT_EQ (poses[2].second, dir_ + "/blob10.off");
  EXPECT_TRUE (poseFiles (dir_, "nothing").empty());
}

TEST_F (SyntheticClass, AnIdenticalPoseRanksEveryCorrespondentFirst)
{
  std::vector<DescriptorRun> runs;
  std::string error;
  std::ostringstream log;
  ASSERT_TRUE (runToscaProtocol (settings_, runs, &error, &log)) << error;
  ASSERT_EQ (runs.size(), 1u);
  const DescriptorRun& run = runs[0];
  ASSERT_EQ (run.order, (std::vector<std::string>{"blob"}));
  const ClassResult& r = run.results.at ("blob");
  ASSERT_GT (r.valid_reference, 1);
  EXPECT_EQ (r.tests, 1);
  ASSERT_EQ (r.curves.at ("l2").size(), static_cast<std::size_t> (r.keypoints));
  // precision(1) = 1: every valid keypoint's own copy costs 0, nothing else does.
  EXPECT_DOUBLE_EQ (r.curves.at ("l2")[0], 1.0);
  EXPECT_EQ (r.rank1_misses, 0);
  EXPECT_GE (r.keypoints_with_mirror_twin, 0);
  EXPECT_EQ (run.described, 2u * r.keypoints);
  EXPECT_NE (log.str().find ("[blob] reference"), std::string::npos);
  const nlohmann::json out = resultJson (run, settings_);
  EXPECT_DOUBLE_EQ (out["mean"]["p1"].get<double>(), 1.0);
}

TEST_F (SyntheticClass, NoiseModeRanksNoisyCopiesOfTheReference)
{
  settings_.noise_levels = {"0", "0.05"};
  settings_.noise_class = "blob";
  std::vector<DescriptorRun> runs;
  std::string error;
  ASSERT_TRUE (runToscaProtocol (settings_, runs, &error)) << error;
  const DescriptorRun& run = runs[0];
  ASSERT_EQ (run.order, (std::vector<std::string>{"sigma0", "sigma0.05"}));
  EXPECT_DOUBLE_EQ (run.results.at ("sigma0").curves.at ("l2")[0], 1.0);
  EXPECT_EQ (run.results.at ("sigma0").keypoints_with_mirror_twin, -1);
  ASSERT_EQ (run.noise_levels.size(), 2u);
  EXPECT_DOUBLE_EQ (run.noise_levels[1]["sigma"].get<double>(), 0.05);
  EXPECT_DOUBLE_EQ (run.noise_levels[0]["mean"]["p1"].get<double>(), 1.0);
  EXPECT_TRUE (resultJson (run, settings_).contains ("noise_levels"));
}

TEST_F (SyntheticClass, FailuresSayWhy)
{
  std::vector<DescriptorRun> runs;
  std::string error;
  settings_.classes = {"missing"};
  EXPECT_FALSE (runToscaProtocol (settings_, runs, &error));
  EXPECT_NE (error.find ("no missing poses"), std::string::npos) << error;
  settings_.classes = {"other"}; // poses of different vertex counts
  EXPECT_FALSE (runToscaProtocol (settings_, runs, &error));
  EXPECT_NE (error.find ("must share vertex indexing"), std::string::npos) << error;
  settings_.classes = {"blob"};
  settings_.descriptors = {"nope"};
  EXPECT_FALSE (runToscaProtocol (settings_, runs, &error));
  EXPECT_NE (error.find ("unknown descriptor nope"), std::string::npos) << error;
}

} // namespace
