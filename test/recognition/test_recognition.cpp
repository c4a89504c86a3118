// Tests of recognition by fitting (issue #7) on a small synthetic range scene: two
// moved bumpy spheres (25 bumps each) rendered by the virtual scanner (partial, noisy
// views), a third library model that is absent. Checks the recovered poses against the
// ground truth, that the absent model is not reported, and that the MC-HMM
// correspondences drive PCL's GeometricConsistencyGrouping and Hough3DGrouping to the
// right pose (proper rotation, never the identity "failure" pose of pcl_notes §3.5
// Gotcha 1).
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/recognition/recognition_by_fitting.h>
#include <pcl_mchmm/recognition/scene_generator.h>

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/recognition/cg/geometric_consistency.h>

#include <gtest/gtest.h>

#include "recognition/recognition_test_fixture.h"

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <random>

using namespace pcl_mchmm;
using namespace pcl_mchmm::recognition;
using namespace pcl_mchmm::recognition_test;

namespace {

/// Every second vertex of `mesh` and its normal (verification / ICP samples).
void
everySecondVertex (const mesh::TriangleMesh& mesh,
                   std::vector<Eigen::Vector3d>& points,
                   std::vector<Eigen::Vector3d>& normals)
{
  for (int i = 0; i < mesh.numVertices(); i += 2) {
    points.push_back (mesh.vertex (i));
    normals.push_back (mesh.vertexNormals()[i]);
  }
}

void
expectPose (const Eigen::Matrix4d& estimate,
            const Eigen::Matrix4d& truth,
            double max_deg,
            double max_t)
{
  double r, t;
  poseError (estimate, truth, r, t);
  EXPECT_LT (r, max_deg);
  EXPECT_LT (t, max_t);
  const double det = estimate.topLeftCorner<3, 3>().determinant();
  EXPECT_GT (det, 0.999);
  EXPECT_FALSE (estimate.isIdentity (1e-6)); // Gotcha 1
}

} // namespace

TEST (RecognitionByFitting, FindsBothObjectsAndNotTheAbsentOne)
{
  const Fixture& f = fixture();
  ASSERT_GT (f.scene->numVertices(), 1000);
  RecognitionByFitting rec;
  rec.setSettings (testSettings());
  std::string error;
  for (int m = 0; m < 3; ++m)
    ASSERT_TRUE (rec.addModel (
        std::string (1, static_cast<char> ('a' + m)), f.models[m], &error))
        << error;
  ASSERT_TRUE (rec.setScene (f.scene, &error)) << error;
  std::vector<RecognitionHypothesis> found;
  ASSERT_TRUE (rec.recognize (found, &error)) << error;
  ASSERT_EQ (found.size(), 2u);
  for (const auto& h : found) {
    ASSERT_NE (h.name, "c") << "the absent model was reported";
    expectPose (h.pose, h.name == "a" ? f.pose_a : f.pose_b, 3.0, 2.0);
    EXPECT_TRUE (h.verification.accepted);
    EXPECT_GT (h.verification.visible_fraction, 0.9);
  }
}

TEST (RecognitionByFitting, VerifierRejectsWrongPoseAndAcceptsTrueOne)
{
  const Fixture& f = fixture();
  RecognitionSettings s = testSettings();
  SceneVerifier v;
  std::string error;
  ASSERT_TRUE (v.setScene (f.scene, s.verification, &error)) << error;
  std::vector<Eigen::Vector3d> pts, nrm;
  everySecondVertex (*f.models[0], pts, nrm);
  const VerificationResult good = v.verify (pts, nrm, f.pose_a);
  EXPECT_TRUE (good.accepted);
  EXPECT_GT (good.visible_fraction, 0.95);
  // Pushed 30 mm towards the camera: the scanner saw the sphere's surface behind it.
  Eigen::Matrix4d near = f.pose_a;
  near (2, 3) -= 30.0;
  const VerificationResult bad = v.verify (pts, nrm, near);
  EXPECT_FALSE (bad.accepted);
  EXPECT_LT (bad.visible_fraction, 0.2);
  // The wrong model at the right place.
  std::vector<Eigen::Vector3d> pc, nc;
  everySecondVertex (*f.models[2], pc, nc);
  EXPECT_LT (v.verify (pc, nc, f.pose_a).inliers, good.inliers);
}

TEST (RecognitionByFitting, IcpEarlyExitStopsOnlyHopelessPoses)
{
  const Fixture& f = fixture();
  const RecognitionSettings s = testSettings();
  SceneVerifier v;
  std::string error;
  ASSERT_TRUE (v.setScene (f.scene, s.verification, &error)) << error;
  std::vector<Eigen::Vector3d> pts, nrm;
  everySecondVertex (*f.models[0], pts, nrm);
  const double gate = s.support_radius;
  // A RANSAC-like start 3 deg and 2 mm off: it passes the check, so the early exit
  // changes nothing (same pose, bit for bit) and ICP brings it closer to the truth.
  const Eigen::Matrix4d start =
      f.pose_a * pose (0.3, 1, 0.2, 3, Eigen::Vector3d (2, 0, 0)); // about the model
  const Eigen::Matrix4d full = v.icp (pts, nrm, start, gate, 25);
  const Eigen::Matrix4d checked = v.icp (pts, nrm, start, gate, 25, 10, 0.4);
  EXPECT_EQ (checked, full);
  expectPose (checked, f.pose_a, 1.5, 1.0); // from 3 deg and 2 mm
  EXPECT_TRUE (v.verify (pts, nrm, checked).accepted);
  // The wrong model at that place: hopeless from the start, so a check after 2
  // iterations stops it (its pose differs from the full run's) and it is rejected.
  std::vector<Eigen::Vector3d> pc, nc;
  everySecondVertex (*f.models[2], pc, nc);
  Eigen::Matrix4d near = f.pose_a;
  near (2, 3) -= 30.0; // in front of the sphere the scanner saw
  const Eigen::Matrix4d wrong_full = v.icp (pc, nc, near, gate, 25);
  const Eigen::Matrix4d wrong_checked = v.icp (pc, nc, near, gate, 25, 2, 0.4);
  EXPECT_FALSE (wrong_checked.isApprox (wrong_full, 1e-9));
  EXPECT_FALSE (v.verify (pc, nc, wrong_checked).accepted);
  EXPECT_FALSE (v.verify (pc, nc, wrong_full).accepted);
}

// SceneVerifier's ICP and verification ask KdTreeFLANN::radiusSearch for one neighbour
// (a bounded search prunes far branches, which halves their time) and rely on it being
// the nearest scene vertex whenever that lies within the radius, and on no answer
// otherwise. PCL does not document which neighbour max_nn = 1 keeps, so check it
// against brute force on the test scene.
TEST (RecognitionByFitting, BoundedNeighbourSearchKeepsTheNearestVertex)
{
  const Fixture& f = fixture();
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  for (int v = 0; v < f.scene->numVertices(); ++v)
    cloud->push_back (pcl::PointXYZ (static_cast<float> (f.scene->vertex (v).x()),
                                     static_cast<float> (f.scene->vertex (v).y()),
                                     static_cast<float> (f.scene->vertex (v).z())));
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud (cloud);
  std::mt19937 rng (7);
  std::uniform_int_distribution<int> pick (0, f.scene->numVertices() - 1);
  std::normal_distribution<float> offset (0.0f, 3.0f);
  const double radius = 2.0;
  int found = 0, empty = 0;
  for (int k = 0; k < 2000; ++k) {
    pcl::PointXYZ q = (*cloud)[pick (rng)];
    q.x += offset (rng);
    q.y += offset (rng);
    q.z += offset (rng);
    int best = -1;
    float best_d2 = std::numeric_limits<float>::infinity();
    for (std::size_t i = 0; i < cloud->size(); ++i) {
      const float d2 =
          ((*cloud)[i].getVector3fMap() - q.getVector3fMap()).squaredNorm();
      if (d2 < best_d2) {
        best_d2 = d2;
        best = static_cast<int> (i);
      }
    }
    pcl::Indices idx;
    std::vector<float> d2;
    const int n = tree.radiusSearch (q, radius, idx, d2, 1);
    if (best_d2 < radius * radius) {
      ASSERT_EQ (n, 1);
      EXPECT_FLOAT_EQ (d2[0], best_d2);
      EXPECT_EQ (idx[0], best);
      ++found;
    }
    else {
      EXPECT_EQ (n, 0);
      ++empty;
    }
  }
  // Both branches were exercised.
  EXPECT_GT (found, 200);
  EXPECT_GT (empty, 200);
}

TEST (RecognitionByFitting, CorrespondencesDrivePclGrouping)
{
  const Fixture& f = fixture();
  for (GroupingType g : {GroupingType::GC, GroupingType::Hough}) {
    RecognitionByFitting rec;
    RecognitionSettings s = testSettings();
    rec.setSettings (s);
    rec.setGrouping (g);
    std::string error;
    ASSERT_TRUE (rec.addModel ("a", f.models[0], &error)) << error;
    ASSERT_TRUE (rec.addModel ("b", f.models[1], &error)) << error;
    ASSERT_TRUE (rec.setScene (f.scene, &error)) << error;
    pcl::Correspondences corr;
    ASSERT_TRUE (rec.correspondences (0, corr));
    ASSERT_GE (corr.size(), 5u);
    for (const auto& c : corr) { // PCL's convention: query = model, match = scene
      ASSERT_LT (c.index_query, static_cast<int> (rec.model (0).keypoints.size()));
      ASSERT_LT (c.index_match, static_cast<int> (rec.sceneKeypoints().size()));
    }
    if (g == GroupingType::GC) {
      // The raw PCL stage, before any ICP: the correspondences go in unchanged.
      pcl::PointCloud<pcl::PointXYZ>::Ptr mk (new pcl::PointCloud<pcl::PointXYZ>),
          sk (new pcl::PointCloud<pcl::PointXYZ>);
      for (const auto& p : rec.model (0).keypoints)
        mk->push_back (pcl::PointXYZ (p.x(), p.y(), p.z()));
      for (const auto& p : rec.sceneKeypoints())
        sk->push_back (pcl::PointXYZ (p.x(), p.y(), p.z()));
      pcl::GeometricConsistencyGrouping<pcl::PointXYZ, pcl::PointXYZ> gc;
      gc.setGCSize (0.5 * s.support_radius);
      gc.setGCThreshold (4);
      gc.setInputCloud (mk);
      gc.setSceneCloud (sk);
      gc.setModelSceneCorrespondences (
          pcl::CorrespondencesConstPtr (new pcl::Correspondences (corr)));
      std::vector<Eigen::Matrix4f, Eigen::aligned_allocator<Eigen::Matrix4f>> poses;
      std::vector<pcl::Correspondences> clusters;
      ASSERT_TRUE (gc.recognize (poses, clusters));
      ASSERT_GE (poses.size(), 1u);
      std::size_t best = 0;
      for (std::size_t k = 1; k < clusters.size(); ++k)
        if (clusters[k].size() > clusters[best].size())
          best = k;
      expectPose (poses[best].cast<double>(), f.pose_a, 6.0, 5.0);
    }
    std::vector<RecognitionHypothesis> found;
    ASSERT_TRUE (rec.recognize (found, &error)) << error;
    ASSERT_GE (found.size(), 1u) << toString (g);
    for (const auto& h : found)
      expectPose (h.pose, h.name == "a" ? f.pose_a : f.pose_b, 3.0, 2.0);
  }
}

TEST (RecognitionByFitting, SceneGridSkipsTheSupportPlaneAndTheBorders)
{
  // A bumpy sphere (radius 40 mm, bumps up to ~+-30%) held 70 mm above the centre of a
  // 300 mm square table with an open border.
  const mesh::TriangleMesh table = mesh::makeGridPlane (150.0, 120);
  const mesh::TriangleMesh ball = mesh::makeBumpySphere (40.0, 4, 25, 0.15, 11);
  std::vector<Eigen::Vector3d> v = table.vertices();
  std::vector<Eigen::Vector3i> faces = table.faces();
  const int offset = static_cast<int> (v.size());
  for (const auto& p : ball.vertices())
    v.push_back (p + Eigen::Vector3d (0, 0, 70.0));
  for (const Eigen::Vector3i& f : ball.faces())
    faces.push_back (f.array() + offset);
  auto scene = std::make_shared<mesh::TriangleMesh>();
  std::string error;
  ASSERT_TRUE (scene->build (v, faces, mesh::MeshBuildSettings(), &error)) << error;
  RecognitionSettings s;
  s.support_radius = 10.0;
  s.scene_keypoint_spacing = 1.5; // 15 mm grid: ~80 points on the ball, fast
  s.descriptor.hmm.max_iterations = 30;
  RecognitionByFitting rec;
  rec.setSettings (s);
  ASSERT_TRUE (rec.setScene (scene, &error)) << error;
  const auto& kp = rec.sceneKeypoints();
  ASSERT_GE (kp.size(), 20u);
  for (const auto& p : kp) // table vertices are at z = 0 exactly, the ball's > 10 mm
    EXPECT_GT (p.z(), 10.0);
  // Without the plane filter the table's grid points come back (its interior is
  // valid ground for rings), but never its border vertices or their neighbours.
  s.support_plane_distance_ratio = 0.0;
  rec.setSettings (s);
  ASSERT_TRUE (rec.setScene (scene, &error)) << error;
  int on_table = 0;
  for (const auto& p : rec.sceneKeypoints()) {
    on_table += std::abs (p.z()) < 1e-9;
    EXPECT_LT (std::max (std::abs (p.x()), std::abs (p.y())), 150.0 - 2.4);
  }
  EXPECT_GT (on_table, 10);
}

TEST (RecognitionByFitting, ModelCacheRoundTripsAndRejectsOtherSettingsOrCorruption)
{
  const Fixture& f = fixture();
  RecognitionSettings s = testSettings();
  RecognitionByFitting rec;
  rec.setSettings (s);
  std::string error;
  ASSERT_TRUE (rec.addModel ("a", f.models[0], &error)) << error;
  const std::string path = ::testing::TempDir() + "/mchmm_model_cache_test.pcd";
  ASSERT_TRUE (rec.saveModel (0, path, &error)) << error;
  for (const char* tmp : {".tmp", ".meta.tmp", ".keypoints.pcd.tmp"}) // atomic writes
    EXPECT_FALSE (std::ifstream (path + tmp).good()) << tmp;
  RecognitionByFitting again;
  again.setSettings (s);
  ASSERT_TRUE (again.loadModel ("a", f.models[0], path, &error)) << error;
  ASSERT_EQ (again.model (0).keypoints.size(), rec.model (0).keypoints.size());
  for (std::size_t i = 0; i < rec.model (0).keypoints.size(); ++i) {
    EXPECT_LT ((again.model (0).keypoints[i] - rec.model (0).keypoints[i]).norm(),
               1e-4);
    EXPECT_EQ (again.model (0).mchmm[i].observations.size(),
               rec.model (0).mchmm[i].observations.size());
  }
  // A cache of other settings is refused, so a changed default never reuses stale
  // descriptors.
  s.descriptor.curvature_radius_ratio = 0.3;
  RecognitionByFitting other;
  other.setSettings (s);
  EXPECT_FALSE (other.loadModel ("a", f.models[0], path, &error));
  EXPECT_NE (error.find ("other settings"), std::string::npos) << error;
  EXPECT_EQ (other.numModels(), 0);
  // Issue #21: a cache whose content changed after the save (one byte of the signature
  // data, which still parses as a PCD) is refused too, so the caller describes the
  // model again instead of matching against garbage.
  {
    std::fstream file (path, std::ios::in | std::ios::out | std::ios::binary);
    file.seekg (-5, std::ios::end);
    const char c = static_cast<char> (file.get());
    file.seekp (-5, std::ios::end);
    file.put (static_cast<char> (c ^ 0x40));
  }
  RecognitionByFitting corrupted;
  corrupted.setSettings (testSettings());
  EXPECT_FALSE (corrupted.loadModel ("a", f.models[0], path, &error));
  EXPECT_NE (error.find ("checksum"), std::string::npos) << error;
  EXPECT_EQ (corrupted.numModels(), 0);
}

TEST (RecognitionByFitting, CoarseModelsAreDescribedOnTheirSplitCopy)
{
  // A 5.6 mm-edge sphere with edges limited to 0.3 d_K = 3 mm: the library model is
  // the split copy (same surface), its keypoints are vertices of that copy, and its
  // cache is refused under another limit. SHOT keeps the mesh as given.
  auto coarse = std::make_shared<mesh::TriangleMesh> (
      mesh::makeBumpySphere (40.0, 3, 25, 0.15, 11));
  RecognitionSettings s = testSettings();
  s.model_max_edge_ratio = 0.3;
  RecognitionByFitting rec;
  rec.setSettings (s);
  std::string error;
  ASSERT_TRUE (rec.addModel ("a", coarse, &error)) << error;
  const mesh::TriangleMesh& split = *rec.model (0).mesh;
  EXPECT_GT (split.numVertices(), 3 * coarse->numVertices());
  for (int e = 0; e < split.numEdges(); ++e)
    EXPECT_LE ((split.vertex (split.edges()[e][0]) - split.vertex (split.edges()[e][1]))
                   .norm(),
               3.0 + 1e-9);
  EXPECT_NEAR (split.totalArea(), coarse->totalArea(), 1e-9 * coarse->totalArea());
  for (std::size_t i = 0; i < rec.model (0).keypoints.size(); ++i)
    EXPECT_EQ (rec.model (0).keypoints[i],
               split.vertex (rec.model (0).keypoint_vertices[i]));

  const std::string path = ::testing::TempDir() + "/mchmm_split_cache_test.pcd";
  ASSERT_TRUE (rec.saveModel (0, path, &error)) << error;
  RecognitionByFitting same;
  same.setSettings (s);
  ASSERT_TRUE (same.loadModel ("a", coarse, path, &error)) << error;
  EXPECT_EQ (same.model (0).mesh->numVertices(), split.numVertices());
  s.model_max_edge_ratio = 0.0;
  RecognitionByFitting unsplit;
  unsplit.setSettings (s);
  EXPECT_FALSE (unsplit.loadModel ("a", coarse, path, &error));

  s.model_max_edge_ratio = 0.3;
  RecognitionByFitting shot;
  shot.setSettings (s);
  shot.setDescriptor (DescriptorType::SHOT);
  ASSERT_TRUE (shot.addModel ("a", coarse, &error)) << error;
  EXPECT_EQ (shot.model (0).mesh.get(), coarse.get());
}

TEST (RecognitionByFitting, EveryPclBaselineFindsBothObjects)
{
  // Issue #17: SHOT + GC, RoPS + GC and FPFH + SampleConsensusPrerejective, each with
  // its own default grouping and the shared ICP + verification, recover both spheres
  // within the tolerances of the MC-HMM test and never report the absent one.
  const Fixture& f = fixture();
  for (DescriptorType d :
       {DescriptorType::SHOT, DescriptorType::RoPS, DescriptorType::FPFH}) {
    RecognitionByFitting rec;
    rec.setSettings (baselineTestSettings());
    rec.setDescriptor (d);
    rec.setGrouping (defaultGrouping (d));
    std::string error;
    for (int m = 0; m < 3; ++m)
      ASSERT_TRUE (rec.addModel (
          std::string (1, static_cast<char> ('a' + m)), f.models[m], &error))
          << error;
    const int dims = d == DescriptorType::SHOT   ? 352
                     : d == DescriptorType::RoPS ? 135
                                                 : 33;
    EXPECT_EQ (rec.model (0).histograms.cols(), dims);
    EXPECT_EQ (rec.model (0).histograms.rows(),
               static_cast<Eigen::Index> (rec.model (0).keypoints.size()));
    ASSERT_TRUE (rec.setScene (f.scene, &error)) << error;
    std::vector<RecognitionHypothesis> found;
    ASSERT_TRUE (rec.recognize (found, &error)) << error;
    ASSERT_EQ (found.size(), 2u) << toString (d);
    for (const auto& h : found) {
      ASSERT_NE (h.name, "c") << toString (d) << " reported the absent model";
      expectPose (h.pose, h.name == "a" ? f.pose_a : f.pose_b, 3.0, 2.0);
    }
  }
}

TEST (RecognitionByFitting, BaselineCacheRoundTripsTheHistogramsExactly)
{
  const Fixture& f = fixture();
  for (DescriptorType d : {DescriptorType::RoPS, DescriptorType::FPFH}) {
    RecognitionByFitting rec;
    rec.setSettings (baselineTestSettings());
    rec.setDescriptor (d);
    std::string error;
    ASSERT_TRUE (rec.addModel ("a", f.models[0], &error)) << error;
    const std::string path =
        ::testing::TempDir() + "/mchmm_baseline_cache_" + toString (d) + ".pcd";
    ASSERT_TRUE (rec.saveModel (0, path, &error)) << error;
    RecognitionByFitting again;
    again.setSettings (baselineTestSettings());
    again.setDescriptor (d);
    ASSERT_TRUE (again.loadModel ("a", f.models[0], path, &error)) << error;
    EXPECT_EQ (again.model (0).histograms, rec.model (0).histograms);
    EXPECT_EQ (again.model (0).keypoint_vertices, rec.model (0).keypoint_vertices);
    // Another descriptor never loads it.
    RecognitionByFitting shot;
    shot.setSettings (baselineTestSettings());
    shot.setDescriptor (DescriptorType::SHOT);
    EXPECT_FALSE (shot.loadModel ("a", f.models[0], path, &error));
  }
}

TEST (RecognitionByFitting, BaselineSettingsAreValidatedBeforeDescribing)
{
  std::string error;
  EXPECT_TRUE (BaselineSettings().validate (&error)) << error;
  const auto rejects = [&] (const std::function<void (BaselineSettings&)>& change,
                            const std::string& field) {
    RecognitionSettings s = baselineTestSettings();
    change (s.baseline);
    EXPECT_FALSE (s.baseline.validate (&error)) << field;
    EXPECT_NE (error.find (field), std::string::npos) << error;
    RecognitionByFitting rec;
    rec.setSettings (s);
    rec.setDescriptor (DescriptorType::SHOT);
    EXPECT_FALSE (rec.addModel ("a", fixture().models[0], &error)) << field;
    EXPECT_EQ (rec.numModels(), 0);
  };
  rejects ([] (auto& b) { b.scene_sampling_ratio = 0.0; }, "scene_sampling_ratio");
  rejects ([] (auto& b) { b.normal_radius_ratio = std::nan (""); },
           "normal_radius_ratio");
  rejects ([] (auto& b) { b.max_squared_distance = -1.0; }, "max_squared_distance");
  rejects ([] (auto& b) { b.gc_threshold = 2; }, "gc_threshold");
  rejects ([] (auto& b) { b.prerejective_similarity = 1.0; },
           "prerejective_similarity");
  // The prerejective grouping needs features PCL can index (FPFH or SHOT).
  RecognitionByFitting rops;
  rops.setSettings (baselineTestSettings());
  rops.setDescriptor (DescriptorType::RoPS);
  rops.setGrouping (GroupingType::Prerejective);
  ASSERT_TRUE (rops.addModel ("a", fixture().models[0], &error)) << error;
  EXPECT_FALSE (rops.setScene (fixture().scene, &error));
  EXPECT_NE (error.find ("prerejective"), std::string::npos) << error;
}

TEST (RecognitionByFitting, BadInputFailsCleanly)
{
  RecognitionByFitting rec;
  std::string error;
  std::vector<RecognitionHypothesis> found;
  EXPECT_FALSE (rec.recognize (found, &error));
  EXPECT_FALSE (error.empty());
  EXPECT_FALSE (rec.addModel ("empty", std::make_shared<mesh::TriangleMesh>(), &error));
  EXPECT_FALSE (rec.setScene (nullptr, &error));
  RecognitionSettings s;
  s.support_radius = -1.0;
  rec.setSettings (s);
  EXPECT_FALSE (rec.addModel (
      "x", std::make_shared<mesh::TriangleMesh> (mesh::makeIcosphere (1, 2)), &error));
}
