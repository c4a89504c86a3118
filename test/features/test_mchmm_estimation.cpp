#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/features/mchmm_estimation.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/registration/correspondence_estimation_mchmm.h>

#include <pcl/io/pcd_io.h>

#include <gtest/gtest.h>

#include "geodesic/geodesic_test_utils.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <numeric>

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
          int threads,
          const features::MCHMMSettings& settings = testSettings())
{
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::fromPCLPointCloud2 (mesh->cloud, *cloud);
  MCHMMEstimation<pcl::PointXYZ> estimation;
  estimation.setSettings (settings);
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
  EXPECT_EQ (pcl::getFields<MCHMMSignature>().size(), 7u);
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
  // The paper preset's four rows against the default's five: an error, no matches.
  features::MCHMMSettings paper = features::MCHMMSettings::paper();
  paper.support_ratio = testSettings().support_ratio;
  const auto four_rows = describe (bumpySphere (motion), keypoints, 2, paper);
  ASSERT_EQ (four_rows.size(), 12u);
  EXPECT_EQ (four_rows[0].num_features, 4.f);
  EXPECT_EQ (source[0].num_features, 5.f);
  estimation.setInputTarget (four_rows.makeShared());
  pcl::Correspondences mixed;
  estimation.determineCorrespondences (mixed);
  EXPECT_TRUE (mixed.empty());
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

TEST (MCHMMEstimation, KeypointsFartherThanTheSupportFromTheMeshGetNaN)
{
  // A keypoint off the surface used to snap to its nearest vertex, however far, and get
  // a valid signature of a neighbourhood it is not in.
  const pcl::PolygonMesh::Ptr mesh = bumpySphere();
  pcl::PointCloud<pcl::PointXYZ> vertices;
  pcl::fromPCLPointCloud2 (mesh->cloud, vertices);
  const double d_K = 0.3;
  auto keypoints = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  const Eigen::Vector3f on = vertices[0].getVector3fMap();
  keypoints->push_back (pcl::PointXYZ (on.x(), on.y(), on.z()));     // on the mesh
  const Eigen::Vector3f near = on * (1.0f + 0.5f * d_K / on.norm()); // d_K / 2 out
  keypoints->push_back (pcl::PointXYZ (near.x(), near.y(), near.z()));
  const Eigen::Vector3f far = on * (1.0f + 3.0f * d_K / on.norm()); // 3 d_K out
  keypoints->push_back (pcl::PointXYZ (far.x(), far.y(), far.z()));
  MCHMMEstimation<pcl::PointXYZ> estimation;
  estimation.setSettings (testSettings());
  estimation.setRadiusSearch (d_K);
  estimation.setInputCloud (keypoints);
  estimation.setInputMesh (mesh);
  pcl::PointCloud<MCHMMSignature> out;
  estimation.compute (out);
  ASSERT_EQ (out.size(), 3u);
  EXPECT_TRUE (isValid (out[0]));
  EXPECT_TRUE (isValid (out[1])); // within d_K: described at its nearest vertex
  EXPECT_FALSE (isValid (out[2]));
  EXPECT_EQ (estimation.getNumberOfInvalid(), 1u);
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
  s.observations.rows[2] = geodesic::Observation::Saliency;
  features::MCHMMDescriber describer (s);
  std::string error;
  EXPECT_FALSE (describer.setMesh (mesh, &error));
  EXPECT_NE (error.find ("compute_saliency"), std::string::npos) << error;
}

/// Issue #19: the curvature is computed only where the rings need it. The descriptions
/// must be bit-identical to those from a describer whose curvature was computed on the
/// whole mesh first, and a few keypoints must leave most of the mesh uncomputed.
TEST (MCHMMDescriber, OnDemandCurvatureLeavesTheDescriptionsUnchanged)
{
  auto mesh = std::make_shared<mesh::TriangleMesh> (
      mesh::makeBumpySphere (1.0, 5, 10, 0.25, 11));
  features::MCHMMSettings s; // the default: 0.2 d_K quadric fits on the smoothed copy
  s.support_ratio = 0.1;
  const std::vector<int> vertices = {10, 2000, 7000};
  std::vector<std::vector<features::KeypointDescription>> out (2);
  for (int k = 0; k < 2; ++k) {
    features::MCHMMDescriber describer (s);
    std::string error;
    ASSERT_TRUE (describer.setMesh (mesh, &error)) << error;
    if (k == 1) {
      std::vector<int> every (mesh->numVertices());
      std::iota (every.begin(), every.end(), 0);
      ASSERT_TRUE (describer.computeCurvatureAt (every, &error)) << error;
    }
    ASSERT_TRUE (describer.describe (vertices, out[k]));
    const auto& computed = describer.curvature().computed;
    const long done = std::count (computed.begin(), computed.end(), 1);
    if (k == 0) {
      EXPECT_LT (done, mesh->numVertices() / 4) << "of " << mesh->numVertices();
      EXPECT_GT (done, 100);
    }
    else
      EXPECT_EQ (done, mesh->numVertices());
  }
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    ASSERT_TRUE (out[0][i].valid && out[1][i].valid) << out[0][i].reason;
    EXPECT_EQ (out[0][i].model.transition(), out[1][i].model.transition());
    EXPECT_EQ (out[0][i].model.means(), out[1][i].model.means());
    EXPECT_EQ (out[0][i].model.variances(), out[1][i].model.variances());
    ASSERT_EQ (out[0][i].observations.size(), out[1][i].observations.size());
    for (std::size_t r = 0; r < out[0][i].observations.size(); ++r)
      EXPECT_EQ (out[0][i].observations[r], out[1][i].observations[r]);
  }
}

/// Issue #20: an unorganized cloud (no polygons) is triangulated by the Feature exactly
/// as the loaders triangulate a cloud file, so its signatures are those of the mesh
/// io::triangulatePointCloud makes; a second compute reuses the triangulation.
TEST (MCHMMEstimation, PointCloudSurfaceIsTriangulatedLikeACloudFile)
{
  // The sphere's vertices, shuffled so that no order of the mesh survives.
  const pcl::PolygonMesh::Ptr sphere = bumpySphere();
  pcl::PointCloud<pcl::PointXYZ> vertices;
  pcl::fromPCLPointCloud2 (sphere->cloud, vertices);
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (std::size_t i = 0; i < vertices.size(); ++i)
    cloud->push_back (vertices[(i * 7919) % vertices.size()]);
  cloud->push_back (pcl::PointXYZ (NAN, NAN, NAN)); // dropped by the triangulation
  ASSERT_EQ (std::gcd (vertices.size(), std::size_t (7919)), 1u);

  auto triangulated = pcl::make_shared<pcl::PolygonMesh>();
  ASSERT_TRUE (io::triangulatePointCloud (*cloud, *triangulated));
  auto keypoints = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (int i = 0; i < 6; ++i)
    keypoints->push_back (vertices[i * 400]);

  auto describeWith = [&] (bool from_cloud, pcl::PointCloud<MCHMMSignature>& out) {
    MCHMMEstimation<pcl::PointXYZ> estimation;
    estimation.setSettings (testSettings());
    estimation.setInputCloud (keypoints);
    if (from_cloud)
      estimation.setSearchSurface (cloud);
    else
      estimation.setInputMesh (triangulated);
    estimation.compute (out);
    if (from_cloud) { // again, on the triangulation kept from the first compute
      pcl::PointCloud<MCHMMSignature> again;
      estimation.compute (again);
      ASSERT_EQ (again.size(), out.size());
      EXPECT_EQ (std::memcmp (again.data(), out.data(), out.size() * sizeof (out[0])),
                 0);
      EXPECT_EQ (estimation.getSearchSurface()->size(), cloud->size() - 1);
    }
  };
  pcl::PointCloud<MCHMMSignature> from_cloud, from_mesh;
  describeWith (true, from_cloud);
  describeWith (false, from_mesh);
  ASSERT_EQ (from_cloud.size(), keypoints->size());
  ASSERT_EQ (from_mesh.size(), keypoints->size());
  int valid = 0;
  for (std::size_t i = 0; i < from_cloud.size(); ++i) {
    valid += std::isfinite (from_cloud[i].num_rings) ? 1 : 0;
    EXPECT_EQ (std::memcmp (&from_cloud[i], &from_mesh[i], sizeof (MCHMMSignature)), 0)
        << "keypoint " << i;
  }
  EXPECT_EQ (valid, 6);
}

/// A surface that cannot be triangulated (all points on one line) gives an empty
/// output, not a crash.
TEST (MCHMMEstimation, UntriangulableCloudGivesEmptyOutput)
{
  auto line = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (int i = 0; i < 50; ++i)
    line->emplace_back (0.01f * i, 0.f, 0.f);
  MCHMMEstimation<pcl::PointXYZ> estimation;
  estimation.setInputCloud (line);
  pcl::PointCloud<MCHMMSignature> out;
  estimation.compute (out);
  EXPECT_TRUE (out.empty());
}

TEST (MCHMMEstimation, BadInputGivesEmptyOutput)
{
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->emplace_back (0.f, 0.f, 0.f);
  MCHMMEstimation<pcl::PointXYZ> estimation;
  estimation.setInputCloud (cloud);
  pcl::PointCloud<MCHMMSignature> out;
  estimation.compute (out); // no mesh, and one point cannot be triangulated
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

namespace {

/// JR distances of the HMM of `vertex` on `mesh` to the same vertex on a rigidly moved
/// copy and on the mirror image x -> -x (faces re-wound, so normals stay outward).
std::pair<double, double>
rotatedAndMirroredDistance (const features::MCHMMSettings& settings, int vertex)
{
  const mesh::TriangleMesh m = mesh::makeBumpySphere (1.0, 4, 10, 0.25, 11);
  mesh::TriangleMesh rotated = m;
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() =
      Eigen::AngleAxisd (1.1, Eigen::Vector3d (0.3, -1.0, 0.4).normalized())
          .toRotationMatrix();
  rotated.transform (motion);
  const mesh::TriangleMesh mirrored = geodesic::test::mirrorX (m);
  std::vector<features::KeypointDescription> d[3];
  int k = 0;
  for (const mesh::TriangleMesh* mesh :
       std::initializer_list<const mesh::TriangleMesh*>{&m, &rotated, &mirrored}) {
    features::MCHMMDescriber describer (settings);
    EXPECT_TRUE (describer.setMesh (std::make_shared<mesh::TriangleMesh> (*mesh)));
    describer.describe ({vertex}, d[k]);
    EXPECT_TRUE (d[k][0].valid) << d[k][0].reason;
    ++k;
  }
  const hmm::JuangRabinerDistance jr;
  return {
      jr (d[0][0].model, d[0][0].observations, d[1][0].model, d[1][0].observations),
      jr (d[0][0].model, d[0][0].observations, d[2][0].model, d[2][0].observations)};
}

} // namespace

TEST (MCHMMDescriber, DefaultObservationsTellAKeypointFromItsMirrorImage)
{
  // The paper's observations are reflection-invariant: the mirrored keypoint's rings
  // are the same sequences reversed, and its HMM is mostly as close as a rotated
  // copy's. The ring slope flips under a reflection.
  features::MCHMMSettings paper = features::MCHMMSettings::paper(), chiral = paper;
  chiral.observations.rows = {geodesic::Observation::ShapeIndex,
                              geodesic::Observation::Height,
                              geodesic::Observation::Slope,
                              geodesic::Observation::NormalDisplacement};
  paper.support_ratio = chiral.support_ratio = 0.12;
  paper.compute_saliency = chiral.compute_saliency = false;
  paper.observations.rows[2] = geodesic::Observation::Zero; // no saliency map here
  // A vertex "tells" its mirror image when the JR distance to it exceeds 10x that to
  // the rotated copy (the resampling noise of the same shape).
  int paper_tells = 0, chiral_tells = 0, count = 0;
  for (int vertex = 100; vertex < 2562; vertex += 300, ++count) {
    const auto [paper_rotated, paper_mirrored] =
        rotatedAndMirroredDistance (paper, vertex);
    const auto [chiral_rotated, chiral_mirrored] =
        rotatedAndMirroredDistance (chiral, vertex);
    std::printf ("[ mirror ] vertex %d: JR to the rotated / mirrored copy: reflection-"
                 "invariant rows %.4f / %.4f, with the slope %.4f / %.4f\n",
                 vertex,
                 paper_rotated,
                 paper_mirrored,
                 chiral_rotated,
                 chiral_mirrored);
    paper_tells += paper_mirrored > 10.0 * std::max (paper_rotated, 1e-3);
    chiral_tells += chiral_mirrored > 10.0 * std::max (chiral_rotated, 1e-3);
  }
  // Measured: 1 of 9 with the paper's rows (vertex 1900, where the reversed order alone
  // shows), 7 of 9 with the slope (100 and 2200 sit on near-symmetric spots).
  EXPECT_LE (paper_tells, 1);
  EXPECT_GE (chiral_tells, count - 2);
}

TEST (MCHMMDescriber, SecondShapeIndexOnACylinderMatchesClosedForm)
{
  // A cylinder of radius 1 with outward normals has kappa1 = 1, kappa2 = 0 at any
  // scale, so both quadric fits give the shape index of a ridge, (2/pi) atan2(1, 1) =
  // 0.5, and so does the si2 row on every ring of a keypoint away from the ends. The
  // second fit is made only when a row asks for it.
  auto mesh =
      std::make_shared<mesh::TriangleMesh> (mesh::makeCylinder (1.0, 3.0, 96, 145));
  features::MCHMMSettings s;
  s.compute_saliency = false;
  s.smoothing_scale = 0.0;
  s.support_radius = 0.5;
  s.curvature_radius_ratio = 0.3;
  s.second_curvature_radius_ratio = 0.8;
  {
    features::MCHMMDescriber describer (s);
    ASSERT_TRUE (describer.setMesh (mesh));
    EXPECT_TRUE (describer.secondCurvature().shape_index.empty());
  }
  s.observations.rows = {geodesic::Observation::ShapeIndex,
                         geodesic::Observation::Slope,
                         geodesic::Observation::PrincipalAngle,
                         geodesic::Observation::ShapeIndexCoarse};
  features::MCHMMDescriber describer (s);
  std::string error;
  ASSERT_TRUE (describer.setMesh (mesh, &error)) << error;
  std::vector<int> every (mesh->numVertices());
  std::iota (every.begin(), every.end(), 0);
  ASSERT_TRUE (describer.computeCurvatureAt (every, &error)) << error;
  const auto& si = describer.curvature().shape_index;
  const auto& si2 = describer.secondCurvature().shape_index;
  ASSERT_EQ (si2.size(), static_cast<std::size_t> (mesh->numVertices()));
  double worst_field = 0.0;
  std::vector<int> middle;
  for (int v = 0; v < mesh->numVertices(); ++v)
    if (std::abs (mesh->vertex (v).z()) < 1.5) { // 1.5 from the ends: > d_K + radius
      worst_field =
          std::max ({worst_field, std::abs (si[v] - 0.5), std::abs (si2[v] - 0.5)});
      if (v % 997 == 0)
        middle.push_back (v);
    }
  std::vector<features::KeypointDescription> d;
  ASSERT_FALSE (middle.empty());
  describer.describe (middle, d);
  double worst_row = 0.0;
  for (const auto& k : d) {
    ASSERT_TRUE (k.valid) << k.reason;
    for (const auto& o : k.observations)
      worst_row = std::max (worst_row, (o.row (3).array() - 0.5).abs().maxCoeff());
  }
  std::printf ("[ cylinder si2 ] max |si - 0.5| and |si2 - 0.5| %.2e, si2 row %.2e\n",
               worst_field,
               worst_row);
  EXPECT_LT (worst_field, 0.01);
  EXPECT_LT (worst_row, 0.01);
  // A non-positive second radius is refused.
  s.second_curvature_radius_ratio = 0.0;
  features::MCHMMDescriber bad (s);
  EXPECT_FALSE (bad.setMesh (mesh, &error));
}

TEST (MCHMMDescriber, UnresolvedSupportRadiusIgnoresRotation)
{
  // setMesh on settings with support_radius 0 takes d_K from the principal-axes box,
  // as resolveSupportRadius does; the paper preset keeps the paper's axis-aligned box.
  const mesh::TriangleMesh m = mesh::makeBumpySphere (1.0, 3, 10, 0.25, 11);
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd (0.9, Eigen::Vector3d (1.0, -2.0, 0.5).normalized())
          .toRotationMatrix();
  std::vector<Eigen::Vector3d> v = m.vertices();
  for (auto& p : v)
    p = r * p;
  mesh::TriangleMesh turned;
  std::string error;
  ASSERT_TRUE (turned.build (std::move (v), m.faces(), {}, &error)) << error;
  features::MCHMMSettings s;
  s.compute_saliency = false;
  s.smoothing_scale = 0.0;
  const features::MCHMMSettings paper = features::MCHMMSettings::paper();
  double d[2][2];
  for (int k = 0; k < 2; ++k) {
    const mesh::TriangleMesh& mesh = k == 0 ? m : turned;
    features::MCHMMDescriber a (s), b (paper);
    ASSERT_TRUE (a.setMesh (std::make_shared<mesh::TriangleMesh> (mesh), &error))
        << error;
    ASSERT_TRUE (b.setMesh (std::make_shared<mesh::TriangleMesh> (mesh), &error))
        << error;
    d[k][0] = a.supportRadius();
    d[k][1] = b.supportRadius();
    features::MCHMMSettings resolved = s;
    EXPECT_DOUBLE_EQ (features::resolveSupportRadius (resolved, mesh), d[k][0]);
    EXPECT_DOUBLE_EQ (d[k][1], 0.05 * mesh.boundingBoxDiagonal());
  }
  EXPECT_NEAR (d[1][0] / d[0][0], 1.0, 1e-9);
  EXPECT_GT (std::abs (d[1][1] / d[0][1] - 1.0), 1e-3); // the axis-aligned box turns
}

/// The caches key on descriptionFingerprint: any setting that changes a description
/// must change it, a thread count must not.
TEST (MCHMMSettings, FingerprintFollowsEverySettingButThreads)
{
  const features::MCHMMSettings base;
  const auto fingerprint = [] (const features::MCHMMSettings& s) {
    return features::descriptionFingerprint (s);
  };
  features::MCHMMSettings same = base;
  same.num_threads = 7;
  same.curvature.num_threads = 7;
  EXPECT_EQ (fingerprint (same), fingerprint (base));
  const std::vector<std::function<void (features::MCHMMSettings&)>> changes = {
      [] (auto& s) { s.rings.num_rings = 10; },
      [] (auto& s) { s.rings.circular_contours = !s.rings.circular_contours; },
      [] (auto& s) { s.rings.refinement_grading *= 2.0; },
      [] (auto& s) { s.hmm.num_states = 5; },
      [] (auto& s) { s.hmm.variance_floor_absolute *= 2.0; },
      [] (auto& s) { s.saliency.scales.push_back (5.0); },
      [] (auto& s) { s.observations.rows[1] = geodesic::Observation::Height; },
      [] (auto& s) { s.smoothing_scale += 1.0; },
      [] (auto& s) { s.curvature_radius_ratio += 0.1; },
      [] (auto& s) { s.seed = std::uint64_t (1) << 60; }, // beyond a double's 53 bits
      [] (auto& s) { s.seed = (std::uint64_t (1) << 60) + 1; }};
  std::vector<std::vector<std::pair<std::string, double>>> seen = {fingerprint (base)};
  for (const auto& change : changes) {
    features::MCHMMSettings s = base;
    change (s);
    const auto f = fingerprint (s);
    for (const auto& other : seen)
      EXPECT_NE (f, other);
    seen.push_back (f);
  }
}

TEST (MCHMMSettings, Presets)
{
  features::MCHMMSettings s;
  ASSERT_TRUE (features::MCHMMSettings::fromPreset ("paper", s));
  EXPECT_EQ (geodesic::toString (s.observations.rows), "si,bv,sv,nd");
  EXPECT_TRUE (s.observations.usesSaliency());
  ASSERT_TRUE (features::MCHMMSettings::fromPreset ("default", s));
  // The documented v2 default (README, docs/results.md).
  EXPECT_EQ (geodesic::toString (s.observations.rows), "si,slope,pdir,nd,dsi");
  EXPECT_EQ (s.observations.tangent_span, 2.0);
  EXPECT_EQ (s.smoothing_scale, 8.0);
  EXPECT_EQ (s.curvature_radius_ratio, 0.2);
  EXPECT_EQ (s.hmm.kmeans_restarts, 1);
  EXPECT_EQ (s.hmm.tolerance, 5e-3);
  ASSERT_TRUE (features::MCHMMSettings::fromPreset ("v1", s));
  EXPECT_EQ (geodesic::toString (s.observations.rows), "si,bv,0,nd");
  // The paper and v1 presets keep the first wave's training.
  EXPECT_EQ (s.hmm.kmeans_restarts, 10);
  EXPECT_EQ (s.hmm.tolerance, 1e-6);
  EXPECT_FALSE (features::MCHMMSettings::fromPreset ("v3", s));
}

TEST (MCHMMSettings, PaperPresetOutputIsPinned)
{
  // The paper preset reproduces the paper's observation set; its TOSCA figures are in
  // docs/results.md. This pins its output on a small mesh, so that work on the default
  // descriptor cannot move it unnoticed (values from this code at the v2 change, equal
  // to v1's with saliency on).
  features::MCHMMSettings s = features::MCHMMSettings::paper();
  s.support_ratio = 0.12;
  features::MCHMMDescriber describer (s);
  ASSERT_TRUE (describer.setMesh (std::make_shared<mesh::TriangleMesh> (
      mesh::makeBumpySphere (1.0, 4, 10, 0.25, 11))));
  std::vector<features::KeypointDescription> d;
  describer.describe ({100, 1500}, d);
  ASSERT_TRUE (d[0].valid && d[1].valid);
  const double pinned[2] = {9.2010779903, 6.8011118159};
  for (int k = 0; k < 2; ++k) {
    const double per_observation =
        d[k].log_likelihood / (d[k].observations.size() * 150.0);
    std::printf ("[ paper pin ] vertex %d: %.10f nats per observation\n",
                 d[k].vertex,
                 per_observation);
    EXPECT_NEAR (per_observation, pinned[k], 1e-6 * std::abs (pinned[k]));
    EXPECT_EQ (d[k].observations.front().rows(), 4);
  }
}

TEST (MCHMMEstimation, SettingsTheSignatureCannotHoldGiveEmptyOutput)
{
  auto mesh = bumpySphere();
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::fromPCLPointCloud2 (mesh->cloud, *cloud);
  MCHMMEstimation<pcl::PointXYZ> estimation;
  features::MCHMMSettings s = testSettings();
  s.observations.rows.push_back (geodesic::Observation::Slope); // 6 rows
  estimation.setSettings (s);
  estimation.setInputCloud (cloud);
  estimation.setIndices (spreadVertices (3, 100));
  estimation.setInputMesh (mesh);
  pcl::PointCloud<MCHMMSignature> out;
  estimation.compute (out);
  EXPECT_TRUE (out.empty());
}

TEST (MCHMMDescriber, SmoothedCopyKeepsKeypointsAndDenoisesTheRings)
{
  // Rings and observations come from a Taubin-smoothed copy; the keypoints (saliency of
  // the mesh itself) do not move. On a noisy sphere (vertex noise of half an edge) the
  // smoothed copy's rings lie at their geodesic radius, and bv and nd come closer to
  // the closed forms of method.md §5 than on the raw noisy mesh.
  const mesh::TriangleMesh clean = mesh::makeIcosphere (1.0, 5);
  auto noisy = std::make_shared<mesh::TriangleMesh> (
      mesh::addVertexNoise (clean, 0.5 * clean.meanEdgeLength(), 3));
  features::MCHMMSettings raw = features::MCHMMSettings::paper(), smooth = raw;
  raw.support_radius = smooth.support_radius = 0.6;
  raw.observations.rows = smooth.observations.rows = {
      geodesic::Observation::Height, geodesic::Observation::NormalDisplacement};
  smooth.smoothing_scale = 6.0;
  features::MCHMMDescriber a (raw), b (smooth);
  ASSERT_TRUE (a.setMesh (noisy));
  ASSERT_TRUE (b.setMesh (noisy));
  EXPECT_EQ (a.smoothingIterations(), 0);
  EXPECT_GT (b.smoothingIterations(), 0);
  EXPECT_EQ (a.saliency().keypoints, b.saliency().keypoints);
  std::vector<features::KeypointDescription> da, db;
  a.describe ({0}, da);
  b.describe ({0}, db);
  ASSERT_TRUE (da[0].valid && db[0].valid);
  auto error = [] (const features::KeypointDescription& d, int row) {
    double sum = 0.0;
    int n = 0;
    for (std::size_t r = 0; r < d.observations.size(); ++r) {
      // Ring r + 1 at geodesic distance (r + 1) d_K / 15 on the unit sphere.
      const double dist = 0.6 * (r + 1) / 15.0;
      const double truth =
          row == 0 ? (std::cos (dist) - 1.0) / 0.6 : 2.0 * std::sin (dist / 2.0);
      for (int t = 0; t < d.observations[r].cols(); ++t, ++n)
        sum += std::pow (d.observations[r](row, t) - truth, 2);
    }
    return std::sqrt (sum / n);
  };
  std::printf ("[ smoothed copy ] %d Taubin iterations; RMS error against the sphere: "
               "bv %.4f raw, %.4f smoothed; nd %.4f raw, %.4f smoothed\n",
               b.smoothingIterations(),
               error (da[0], 0),
               error (db[0], 0),
               error (da[0], 1),
               error (db[0], 1));
  // Where the rings lie: the true geodesic distance of each sample from the keypoint
  // (great-circle angle on the unit sphere) against the ring's d_r. Fast marching on
  // the rough copy measures zig-zag paths, so its rings sit too close to the keypoint.
  auto ringBias = [&] (features::MCHMMDescriber& describer) {
    geodesic::KeypointRings rings;
    EXPECT_TRUE (describer.rings (0, rings));
    const Eigen::Vector3d key = clean.vertex (0).normalized();
    double sum = 0.0;
    int n = 0;
    for (const auto& ring : rings.rings)
      for (const auto& sample : ring.samples) {
        // The sample's position on the clean sphere: same face and barycentric weights.
        const Eigen::Vector3i& corners = noisy->face (sample.face);
        const Eigen::Vector3d p = sample.barycentric[0] * clean.vertex (corners[0]) +
                                  sample.barycentric[1] * clean.vertex (corners[1]) +
                                  sample.barycentric[2] * clean.vertex (corners[2]);
        sum += std::acos (std::min (1.0, p.normalized().dot (key))) / ring.radius - 1.0;
        ++n;
      }
    return sum / n;
  };
  const double bias_raw = ringBias (a), bias_smoothed = ringBias (b);
  std::printf ("[ smoothed copy ] mean relative ring radius error %.3f raw, %.3f "
               "smoothed\n",
               bias_raw,
               bias_smoothed);
  // Measured: -0.26 raw (the rings shrink by a quarter), -0.01 smoothed; bv and nd
  // errors drop by ~30% (the rest is the noise left in the keypoint normal).
  EXPECT_LT (bias_raw, -0.15);
  EXPECT_LT (std::abs (bias_smoothed), 0.03);
  EXPECT_LT (error (db[0], 0), 0.8 * error (da[0], 0));
  EXPECT_LT (error (db[0], 1), 0.8 * error (da[0], 1));
  features::MCHMMSettings bad = smooth;
  bad.smoothing_scale = -1.0;
  features::MCHMMDescriber c (bad);
  std::string why;
  EXPECT_FALSE (c.setMesh (noisy, &why));
  EXPECT_NE (why.find ("smoothing_scale"), std::string::npos) << why;
}
