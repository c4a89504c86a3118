// Issue #21: settings out of range are one clear error before any computing, not a NaN
// signature per keypoint with a success status.
#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/features/mchmm_estimation.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <gtest/gtest.h>

#include <functional>
#include <limits>

using namespace pcl_mchmm;

namespace {

/// setMesh with `change` applied to the default settings: false and a message naming
/// `field`, and no keypoint described.
void
expectRejected (const std::function<void (features::MCHMMSettings&)>& change,
                const std::string& field)
{
  auto mesh = std::make_shared<mesh::TriangleMesh> (mesh::makeIcosphere (1.0, 2));
  features::MCHMMSettings s;
  change (s);
  std::string error;
  features::MCHMMDescriber describer (s);
  EXPECT_FALSE (describer.setMesh (mesh, &error)) << field;
  EXPECT_NE (error.find (field), std::string::npos) << error;
  std::vector<features::KeypointDescription> out;
  describer.describe ({0, 1}, out);
  for (const auto& d : out)
    EXPECT_FALSE (d.valid);
}

} // namespace

TEST (SettingsValidation, HMMTrainingOutOfRangeIsRejectedBeforeDescribing)
{
  expectRejected ([] (auto& s) { s.hmm.max_iterations = 0; }, "max_iterations");
  expectRejected ([] (auto& s) { s.hmm.kmeans_restarts = 0; }, "kmeans_restarts");
  expectRejected ([] (auto& s) { s.hmm.restarts = 0; }, "restarts");
  expectRejected (
      [] (auto& s) { s.hmm.tolerance = std::numeric_limits<double>::quiet_NaN(); },
      "tolerance");
  // The same check, without a mesh, on the settings struct of the stage.
  hmm::HMMTrainingSettings h;
  h.max_iterations = 0;
  std::string error;
  EXPECT_FALSE (h.validate (&error));
  EXPECT_NE (error.find ("max_iterations"), std::string::npos) << error;
}

TEST (SettingsValidation, SupportRadiusMustBeFiniteAndNotAbsurdlySmall)
{
  expectRejected ([] (auto& s) { s.support_radius = 1e-30; }, "support radius");
  expectRejected (
      [] (auto& s) { s.support_radius = std::numeric_limits<double>::infinity(); },
      "support_radius");
  expectRejected (
      [] (auto& s) { s.support_ratio = std::numeric_limits<double>::quiet_NaN(); },
      "support_ratio");
  expectRejected ([] (auto& s) { s.rings.num_rings = 16; }, "rings fit in a signature");
  expectRejected ([] (auto& s) { s.rings.min_valid_rings = 0; }, "min_valid_rings");
}

TEST (SettingsValidation, DefaultsAndPresetsAreValid)
{
  std::string error;
  for (const char* preset : {"default", "paper", "v1"}) {
    features::MCHMMSettings s;
    ASSERT_TRUE (features::MCHMMSettings::fromPreset (preset, s));
    EXPECT_TRUE (s.validate (&error)) << preset << ": " << error;
  }
  hmm::HMMTrainingSettings h;
  h.tolerance = 0.0; // 0 = run every iteration: a valid choice
  EXPECT_TRUE (h.validate (&error)) << error;
}

TEST (SettingsValidation, TheFeatureReportsAnEmptyOutputOnBadSettings)
{
  pcl::PolygonMesh::Ptr polygon_mesh (new pcl::PolygonMesh);
  io::fromTriangleMesh (mesh::makeIcosphere (1.0, 2), *polygon_mesh);
  pcl::PointCloud<pcl::PointXYZ>::Ptr keypoints (new pcl::PointCloud<pcl::PointXYZ>);
  keypoints->push_back (pcl::PointXYZ (0.0f, 0.0f, 1.0f));
  MCHMMEstimation<pcl::PointXYZ> estimation;
  features::MCHMMSettings s;
  s.hmm.max_iterations = 0;
  estimation.setSettings (s);
  estimation.setInputMesh (polygon_mesh);
  estimation.setInputCloud (keypoints);
  pcl::PointCloud<MCHMMSignature> out;
  estimation.compute (out);
  EXPECT_TRUE (out.empty());
}
