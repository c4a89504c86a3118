// The recognition benchmark's scoring (evaluation/recognition_benchmark.h) on the
// synthetic scene of test_recognition (two bumpy spheres, a third model absent), with
// FPFH + SampleConsensusPrerejective: what counts as correct, what as a false positive,
// the occlusion bins and the summary.
#include <pcl_mchmm/evaluation/recognition_benchmark.h>

#include <gtest/gtest.h>

#include "recognition/recognition_test_fixture.h"

#include <sstream>

namespace {

using namespace pcl_mchmm;
using namespace pcl_mchmm::recognition_test;
using evaluation::RecognitionMethodRun;

recognition::SceneTruthInstance
instance (const std::string& name,
          double occlusion,
          const mesh::TriangleMesh& model,
          const Eigen::Matrix4d& pose)
{
  recognition::SceneTruthInstance t;
  t.name = name;
  t.occlusion = occlusion;
  t.bbox_diagonal = model.boundingBoxDiagonal();
  t.model_to_scene = pose;
  return t;
}

TEST (RecognitionBenchmark, ScoresInstancesFalsePositivesAndOcclusionBins)
{
  const Fixture& f = fixture();
  const auto fpfh = recognition::DescriptorType::FPFH;
  RecognitionMethodRun run (
      fpfh, recognition::defaultGrouping (fpfh), baselineTestSettings(), true);
  EXPECT_EQ (run.label(), "fpfh+prerejective");
  std::string error;
  for (int m = 0; m < 3; ++m)
    ASSERT_TRUE (run.recognizer().addModel (
        std::string (1, static_cast<char> ('a' + m)), f.models[m], &error))
        << error;

  // Scene 1, the true truth: both spheres correct, nothing else reported.
  recognition::SceneTruth truth;
  truth.models = {instance ("a", 0.62, *f.models[0], f.pose_a),
                  instance ("b", 0.88, *f.models[1], f.pose_b)};
  std::ostringstream log;
  ASSERT_TRUE (run.runScene ("scene_000", truth, f.scene, 0.0, &error, &log)) << error;
  ASSERT_EQ (run.instances().size(), 2u);
  for (const auto& i : run.instances()) {
    EXPECT_TRUE (i.correct) << i.name;
    EXPECT_LT (i.rot_err, 7.5);
    EXPECT_LT (i.trans_err, 0.1 * i.diag);
  }
  EXPECT_NE (log.str().find ("2/2 correct, 0 false positive(s)"), std::string::npos)
      << log.str();
  EXPECT_NE (log.str().find ("diagnose a"), std::string::npos);

  // Scene 2, a truth that moves a by 5 bbox diagonals and omits b: the a found is in a
  // wrong pose and the b found is absent, so both are false positives.
  Eigen::Matrix4d moved = f.pose_a;
  moved (0, 3) += 5.0 * f.models[0]->boundingBoxDiagonal();
  recognition::SceneTruth wrong;
  wrong.models = {instance ("a", 0.5, *f.models[0], moved)};
  ASSERT_TRUE (run.runScene ("scene_001", wrong, f.scene, 0.0, &error)) << error;
  ASSERT_EQ (run.instances().size(), 3u);
  EXPECT_FALSE (run.instances()[2].correct);
  EXPECT_GT (run.instances()[2].trans_err, 0.1 * run.instances()[2].diag);
  EXPECT_GT (run.seconds(), 0.0);

  std::vector<double> x, y;
  const nlohmann::json summary = run.finish (0.0, x, y);
  EXPECT_EQ (summary["descriptor"], "fpfh");
  EXPECT_EQ (summary["grouping"], "prerejective");
  EXPECT_EQ (summary["scenes"], 2);
  EXPECT_EQ (summary["instances"], 3);
  EXPECT_EQ (summary["false_positives"], 2);
  // <= 84%: a (0.62, right) and a (0.5, wrong); 84-92%: b (0.88, right).
  EXPECT_EQ (summary["instances_le_84"], 2);
  EXPECT_DOUBLE_EQ (summary["rate_le_84"].get<double>(), 0.5);
  EXPECT_EQ (summary["instances_84_92"], 1);
  EXPECT_DOUBLE_EQ (summary["rate_84_92"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ (summary["rate_all"].get<double>(), 2.0 / 3.0);
  // Eight 5% bins from 55% (0.5 is below them); the curve has the two non-empty ones.
  ASSERT_EQ (summary["bins"].size(), 8u);
  EXPECT_EQ (summary["bins"][1]["n"], 1); // (0.60, 0.65]
  EXPECT_EQ (summary["bins"][6]["n"], 1); // (0.85, 0.90]
  ASSERT_EQ (x.size(), 2u);
  EXPECT_NEAR (x[0], 62.5, 1e-9);
  EXPECT_NEAR (x[1], 87.5, 1e-9);
  EXPECT_DOUBLE_EQ (y[0], 100.0);
  EXPECT_DOUBLE_EQ (y[1], 100.0);
  ASSERT_EQ (summary["per_scene"].size(), 2u);
  EXPECT_EQ (summary["per_scene"][1]["reported"].size(), 2u);
  const nlohmann::json& first = summary["per_scene"][0]["instances"][0];
  EXPECT_EQ (first["model"], "a");
  EXPECT_TRUE (first["correct"].get<bool>());
  // The diagnosis of the true pose: verification accepts it and some correspondences
  // given to the grouping are geometrically right.
  EXPECT_TRUE (first["diagnosis"]["truth_accepted"].get<bool>());
  EXPECT_GT (first["diagnosis"]["correspondences_right"].get<int>(), 0);
}

TEST (RecognitionBenchmark, AnEmptySceneFailsWithItsName)
{
  const auto fpfh = recognition::DescriptorType::FPFH;
  RecognitionMethodRun run (
      fpfh, recognition::defaultGrouping (fpfh), baselineTestSettings(), false);
  std::string error;
  EXPECT_FALSE (run.runScene ("scene_empty",
                              recognition::SceneTruth(),
                              std::make_shared<mesh::TriangleMesh>(),
                              0.0,
                              &error));
  EXPECT_EQ (error.rfind ("scene_empty: ", 0), 0u) << error;
}

} // namespace
