#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/features/mchmm_estimation.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/registration/correspondence_estimation_mchmm.h>

#include <pcl/io/pcd_io.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>

using namespace pcl_mchmm;

namespace {

/// A closed bumpy sphere (distinct, asymmetric local shapes), small enough for a quick
/// test.
pcl::PolygonMesh::Ptr
bumpySphere (const Eigen::Isometry3d& motion = Eigen::Isometry3d::Identity())
{
  mesh::TriangleMesh m = mesh::makeBumpySphere (1.0, 4, 10, 0.25, 11);
  m.transform (motion);
  pcl::PolygonMesh::Ptr out (new pcl::PolygonMesh);
  io::fromTriangleMesh (m, *out);
  return out;
}

features::MCHMMSettings
testSettings ()
{
  features::MCHMMSettings s;
  s.support_ratio =
      0.12; // larger than the paper's 5%: the test sphere is coarse (2,562 vertices)
  return s;
}

pcl::PointCloud<MCHMMSignature>
describe (const pcl::PolygonMesh::Ptr& mesh,
          const pcl::IndicesPtr& keypoints,
          int threads)
{
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::fromPCLPointCloud2 (mesh->cloud, *cloud);
  MCHMMEstimation<pcl::PointXYZ> estimation;
  estimation.setSettings (testSettings());
  estimation.setNumberOfThreads (threads);
  estimation.setInputCloud (cloud);
  estimation.setIndices (keypoints);
  estimation.setInputMesh (mesh);
  pcl::PointCloud<MCHMMSignature> out;
  estimation.compute (out);
  return out;
}

pcl::IndicesPtr
spreadVertices (int count, int stride)
{
  pcl::IndicesPtr ids (new pcl::Indices);
  for (int i = 0; i < count; ++i)
    ids->push_back (i * stride);
  return ids;
}

} // namespace

TEST (MCHMMSignature, RegisteredWithPCLAndLosslessThroughPCD)
{
  EXPECT_EQ (pcl::getFields<MCHMMSignature>().size(), 6u);
  pcl::DefaultPointRepresentation<MCHMMSignature> representation;
  EXPECT_EQ (representation.getNumberOfDimensions(), MCHMMSignature::descriptorSize());

  const auto mesh = bumpySphere();
  const auto signatures = describe (mesh, spreadVertices (4, 601), 1);
  ASSERT_EQ (signatures.size(), 4u);
  const std::string path = ::testing::TempDir() + "signatures.pcd";
  ASSERT_EQ (pcl::io::savePCDFileBinary (path, signatures), 0);
  pcl::PointCloud<MCHMMSignature> back;
  ASSERT_EQ (pcl::io::loadPCDFile (path, back), 0);
  ASSERT_EQ (back.size(), signatures.size());
  for (std::size_t i = 0; i < back.size(); ++i)
    EXPECT_EQ (std::memcmp (&back[i], &signatures[i], sizeof (MCHMMSignature)), 0)
        << "signature " << i;
  std::remove (path.c_str());
}

TEST (MCHMMEstimation, ValidSignaturesAreConsistentModels)
{
  const auto signatures = describe (bumpySphere(), spreadVertices (6, 401), 1);
  ASSERT_EQ (signatures.size(), 6u);
  EXPECT_TRUE (signatures.is_dense);
  for (const auto& s : signatures) {
    ASSERT_TRUE (isValid (s));
    EXPECT_EQ (s.num_rings, 15.f); // a closed sphere: every ring is complete
    hmm::CircularGaussianHMM model;
    hmm::MultiSequence obs;
    ASSERT_TRUE (fromSignature (s, model, obs));
    ASSERT_EQ (obs.size(), 15u);
    // The cached self score is the model's own per-observation log-likelihood.
    EXPECT_NEAR (
        s.self_score[1], model.logLikelihood (obs, true) / (15.0 * 150.0), 1e-5);
    for (int i = 0; i < 6; ++i)
      EXPECT_NEAR (model.transition().row (i).sum(), 1.0, 1e-9);
  }
}

TEST (MCHMMEstimation, ThreadCountDoesNotChangeTheOutput)
{
  const auto mesh = bumpySphere();
  const auto one = describe (mesh, spreadVertices (6, 397), 1);
  const auto two = describe (mesh, spreadVertices (6, 397), 2);
  ASSERT_EQ (one.size(), two.size());
  for (std::size_t i = 0; i < one.size(); ++i)
    EXPECT_EQ (std::memcmp (&one[i], &two[i], sizeof (MCHMMSignature)), 0)
        << "signature " << i;
}

TEST (MCHMMEstimation, RigidlyMovedCopyMatchesItselfAtRankOne)
{
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.rotate (
      Eigen::AngleAxisd (1.1, Eigen::Vector3d (0.3, -1.0, 0.5).normalized()));
  motion.translation() << 4.0, -1.0, 2.5;
  const auto keypoints = spreadVertices (12, 211);
  const auto source = describe (bumpySphere(), keypoints, 2);
  const auto target = describe (bumpySphere (motion), keypoints, 2);
  ASSERT_EQ (source.size(), 12u);
  registration::CorrespondenceEstimationMCHMM estimation;
  estimation.setInputSource (source.makeShared());
  estimation.setInputTarget (target.makeShared());
  estimation.setNumberOfThreads (2);
  auto countCorrect = [&] (hmm::ScoreType type) {
    estimation.setScoreType (type);
    pcl::Correspondences correspondences;
    estimation.determineCorrespondences (correspondences);
    EXPECT_EQ (correspondences.size(), 12u) << hmm::toString (type);
    int correct = 0;
    for (const auto& c : correspondences)
      correct += c.index_query == c.index_match;
    return correct;
  };
  // The symmetric scores match every keypoint of the moved copy to itself.
  EXPECT_EQ (countCorrect (hmm::ScoreType::JuangRabiner), 12);
  EXPECT_EQ (countCorrect (hmm::ScoreType::Smyth), 12);
  // The one-sided score is not self-normalised: a keypoint with a tight-variance model
  // can outscore the true one (method.md §7.1); it gets 8 of 12 here (measured), which
  // is why it is not the default. It must still beat chance by far.
  EXPECT_GE (countCorrect (hmm::ScoreType::OneSided), 6);
  estimation.setScoreType (hmm::ScoreType::JuangRabiner);
  pcl::Correspondences reciprocal;
  estimation.determineReciprocalCorrespondences (reciprocal);
  EXPECT_EQ (reciprocal.size(), 12u);
}

TEST (MCHMMEstimation, InvalidNeighbourhoodsGiveNaNSignaturesNotCrashes)
{
  // An open square patch with a bump: at the corners the rings are quarter arcs
  // (coverage 0.25 < 0.5), so those keypoints must get NaN signatures; the centre is
  // valid.
  mesh::TriangleMesh plane = mesh::makeHeightField (1.0, 40, [] (double x, double y) {
    return 0.2 * std::exp (-8.0 * (x * x + y * y));
  });
  pcl::PolygonMesh::Ptr m (new pcl::PolygonMesh);
  io::fromTriangleMesh (plane, *m);
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::fromPCLPointCloud2 (m->cloud, *cloud);
  pcl::IndicesPtr keypoints (
      new pcl::Indices{20 * 41 + 20, 0, 40, 40 * 41 + 40}); // centre + corners
  MCHMMEstimation<pcl::PointXYZ> estimation;
  estimation.setSettings (testSettings());
  mesh::MeshBuildSettings build;
  build.orient_outward = false;
  build.viewpoint = Eigen::Vector3d (0, 0, 100);
  estimation.setMeshBuildSettings (build);
  estimation.setRadiusSearch (0.4);
  estimation.setInputCloud (cloud);
  estimation.setIndices (keypoints);
  estimation.setInputMesh (m);
  pcl::PointCloud<MCHMMSignature> out;
  estimation.compute (out);
  ASSERT_EQ (out.size(), 4u);
  EXPECT_TRUE (isValid (out[0]));
  EXPECT_FALSE (out.is_dense);
  EXPECT_EQ (estimation.getNumberOfInvalid(), 3u);
  for (int i = 1; i < 4; ++i) {
    EXPECT_FALSE (isValid (out[i]));
    EXPECT_TRUE (std::isnan (out[i].transition[0]));
  }
}

TEST (MCHMMDescriber, SkippingSaliencyLeavesTheDescriptionsUnchanged)
{
  // sv is off by default, so the saliency map only picks keypoints: a caller with its
  // own keypoints may skip it and must get bit-identical models.
  auto mesh = std::make_shared<mesh::TriangleMesh> (
      mesh::makeBumpySphere (1.0, 4, 10, 0.25, 11));
  features::MCHMMSettings s = testSettings();
  std::vector<int> vertices;
  for (int v = 0; v < mesh->numVertices(); v += 400)
    vertices.push_back (v);
  std::vector<std::vector<features::KeypointDescription>> out (2);
  for (int k = 0; k < 2; ++k) {
    s.compute_saliency = k == 0;
    features::MCHMMDescriber describer (s);
    std::string error;
    ASSERT_TRUE (describer.setMesh (mesh, &error)) << error;
    EXPECT_EQ (describer.saliency().keypoints.empty(), k == 1);
    describer.describe (vertices, out[k]);
  }
  ASSERT_EQ (out[0].size(), vertices.size());
  ASSERT_EQ (out[1].size(), vertices.size());
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    ASSERT_EQ (out[0][i].valid, out[1][i].valid);
    if (!out[0][i].valid)
      continue;
    EXPECT_EQ (out[0][i].model.transition(), out[1][i].model.transition());
    EXPECT_EQ (out[0][i].model.means(), out[1][i].model.means());
    EXPECT_EQ (out[0][i].log_likelihood, out[1][i].log_likelihood);
  }
  // The sv observation cannot be computed without the map: a clear error.
  s.compute_saliency = false;
  s.observations.use_saliency = true;
  features::MCHMMDescriber describer (s);
  std::string error;
  EXPECT_FALSE (describer.setMesh (mesh, &error));
  EXPECT_NE (error.find ("compute_saliency"), std::string::npos) << error;
}

TEST (MCHMMEstimation, BadInputGivesEmptyOutput)
{
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->emplace_back (0.f, 0.f, 0.f);
  MCHMMEstimation<pcl::PointXYZ> estimation;
  estimation.setInputCloud (cloud);
  pcl::PointCloud<MCHMMSignature> out;
  estimation.compute (out); // no mesh
  EXPECT_TRUE (out.empty());
  // Polygons that index past the surface (setSearchSurface forgotten).
  estimation.setPolygons ({pcl::Vertices()});
  std::vector<pcl::Vertices> polygons (1);
  polygons[0].vertices = {0, 1, 2};
  estimation.setPolygons (polygons);
  estimation.compute (out);
  EXPECT_TRUE (out.empty());
  // Correspondence estimation without inputs.
  registration::CorrespondenceEstimationMCHMM ce;
  pcl::Correspondences c;
  ce.determineCorrespondences (c);
  EXPECT_TRUE (c.empty());
}
