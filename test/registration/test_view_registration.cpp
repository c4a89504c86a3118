// Tests of the multi-view registration glue: the pairwise pipeline (MC-HMM signatures
// -> assignment -> RANSAC) on a synthetic moved + cropped copy and on a pair without
// overlap, the L2 cost matrix, the maximum-spanning-tree chaining with a failed and a
// wrong edge, and the ICP refinements.

#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/mesh/stanford_conf.h>
#include <pcl_mchmm/registration/multiview_icp.h>
#include <pcl_mchmm/registration/pairwise_registration.h>
#include <pcl_mchmm/registration/view_graph.h>

#include <pcl/console/print.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "pose_test_utils.h"

#include <cmath>
#include <limits>

using namespace pcl_mchmm;
using namespace pcl_mchmm::registration;

namespace {

using test::rigid;
using test::rotationError;

double
translationError (const Eigen::Matrix4d& a, const Eigen::Matrix4d& b)
{
  return (a.topRightCorner<3, 1>() - b.topRightCorner<3, 1>()).norm();
}

/// The faces of `m` whose three vertices satisfy `keep`, as a new mesh (a partial
/// view).
template <typename Keep>
mesh::TriangleMesh
crop (const mesh::TriangleMesh& m, Keep keep)
{
  std::vector<int> map (m.numVertices(), -1);
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;
  for (int f = 0; f < m.numFaces(); ++f) {
    const Eigen::Vector3i& face = m.face (f);
    if (!keep (m.vertex (face[0])) || !keep (m.vertex (face[1])) ||
        !keep (m.vertex (face[2])))
      continue;
    Eigen::Vector3i g;
    for (int k = 0; k < 3; ++k) {
      int& id = map[face[k]];
      if (id < 0) {
        id = static_cast<int> (vertices.size());
        vertices.push_back (m.vertex (face[k]));
      }
      g[k] = id;
    }
    faces.push_back (g);
  }
  mesh::TriangleMesh out;
  mesh::MeshBuildSettings settings;
  settings.orient_outward = false; // keep the closed mesh's outward winding
  out.build (std::move (vertices), std::move (faces), settings);
  return out;
}

struct Described {
  pcl::PointCloud<MCHMMSignature>::Ptr signatures{new pcl::PointCloud<MCHMMSignature>};
  std::vector<Eigen::Vector3d> keypoints;
};

/// Keypoints + MC-HMM signatures with a fixed detector scale and support radius (the
/// same metric values for both views, as the app does).
Described
describe (const mesh::TriangleMesh& m,
          double diagonal,
          const std::vector<Eigen::Vector3d>* given = nullptr)
{
  features::MCHMMSettings s = features::MCHMMSettings::v1(); // mchmm_register's
  s.support_radius =
      0.12 * diagonal; // the coarse test sphere needs a larger support than 5%
  s.saliency.diagonal = diagonal;
  s.saliency.threshold =
      0.02; // the app's partial-view detector setting (more keypoints per crop)
  s.saliency.nms_radius_ratio = 0.35;
  s.num_threads = 2;
  features::MCHMMDescriber describer (s);
  auto shared = std::make_shared<mesh::TriangleMesh> (m);
  std::string error;
  EXPECT_TRUE (describer.setMesh (shared, &error)) << error;
  Described d;
  std::vector<int> ids = describer.saliency().keypoints;
  if (given) { // describe these points (exact vertices of m) instead of the detected
               // ones
    ids.clear();
    for (const auto& p : *given)
      for (int v = 0; v < m.numVertices(); ++v)
        if ((m.vertex (v) - p).norm() < 1e-12) {
          ids.push_back (v);
          break;
        }
  }
  std::vector<features::KeypointDescription> descriptions;
  EXPECT_TRUE (describer.describe (ids, descriptions));
  for (std::size_t k = 0; k < ids.size(); ++k) {
    MCHMMSignature sig;
    if (!descriptions[k].valid ||
        !toSignature (descriptions[k].model, descriptions[k].observations, sig))
      setInvalid (sig);
    d.signatures->push_back (sig);
    d.keypoints.push_back (m.vertex (ids[k]));
  }
  return d;
}

PairwiseRegistrationSettings
pairSettings (double diagonal)
{
  PairwiseRegistrationSettings s;
  s.score.num_threads = 2;
  s.ransac.inlier_threshold = 0.25 * 0.12 * diagonal; // the app's 0.25 d_K
  return s;
}

const mesh::TriangleMesh&
testSphere ()
{
  static const mesh::TriangleMesh m = mesh::makeBumpySphere (1.0, 4, 14, 0.25, 7);
  return m;
}

} // namespace

TEST (PairwiseRegistration, MovedCroppedCopyRegistersExactly)
{
  const mesh::TriangleMesh& full = testSphere();
  const double diagonal = full.boundingBoxDiagonal();
  // Source: the part with x > -0.7; target: the part with x < 0.7, rigidly moved. They
  // overlap in the band -0.7 < x < 0.7 (about 70% of the sphere).
  mesh::TriangleMesh source =
      crop (full, [] (const Eigen::Vector3d& p) { return p.x() > -0.7; });
  mesh::TriangleMesh target =
      crop (full, [] (const Eigen::Vector3d& p) { return p.x() < 0.7; });
  const Eigen::Matrix4d truth =
      rigid (0.9, Eigen::Vector3d (0.2, 1.0, -0.4), Eigen::Vector3d (3.0, -1.0, 0.5));
  target.transform (Eigen::Isometry3d (truth));

  // Keypoints detected once on the full mesh; each view describes those it contains, at
  // least d_K / 2 from its cut (so the crop leaves their inner rings intact). The
  // detector's repeatability under cropping is a property of the detector, measured on
  // the bunny by the app (gt_repeatable_keypoints); here the pipeline itself must be
  // exact.
  const Described all = describe (full, diagonal);
  const double margin = 0.06 * diagonal;
  std::vector<Eigen::Vector3d> in_source, in_target;
  for (const auto& p : all.keypoints) {
    if (p.x() > -0.7 + margin)
      in_source.push_back (p);
    if (p.x() < 0.7 - margin)
      in_target.push_back (truth.topLeftCorner<3, 3>() * p +
                           truth.topRightCorner<3, 1>());
  }
  const Described s = describe (source, diagonal, &in_source);
  const Described t = describe (target, diagonal, &in_target);
  ASSERT_EQ (s.keypoints.size(), in_source.size());
  ASSERT_EQ (t.keypoints.size(), in_target.size());
  ASSERT_GE (s.keypoints.size(), 6u);
  ASSERT_GE (t.keypoints.size(), 6u);
  PairwiseRegistrationResult result;
  double cost_seconds = -1.0;
  ASSERT_TRUE (registerSignaturesMCHMM (s.signatures,
                                        s.keypoints,
                                        t.signatures,
                                        t.keypoints,
                                        pairSettings (diagonal),
                                        result,
                                        &cost_seconds))
      << result.message;
  EXPECT_GE (cost_seconds, 0.0);
  EXPECT_TRUE (result.message.empty());
  EXPECT_GE (result.inliers.size(), 4u);
  EXPECT_LE (result.inliers.size(), result.candidates.size());
  // Keypoints detected on both crops away from the cut are the same vertices, so the
  // least-squares refit on exact inliers recovers the motion to rounding.
  EXPECT_TRUE (result.transformation.isApprox (truth, 1e-9)) << result.transformation;
  EXPECT_LT (rotationError (result.transformation, truth),
             1e-5); // acos resolution ~1e-6 deg
  EXPECT_LT (translationError (result.transformation, truth), 1e-9 * diagonal);
  // Every inlier is a true correspondence: source keypoint moved = target keypoint.
  for (const auto& c : result.inliers) {
    const Eigen::Vector3d moved =
        truth.topLeftCorner<3, 3>() * s.keypoints[c.index_query] +
        truth.topRightCorner<3, 1>();
    EXPECT_LT ((moved - t.keypoints[c.index_match]).norm(), 1e-9);
  }
  // Candidates are in PROSAC order.
  for (std::size_t k = 1; k < result.candidates.size(); ++k)
    EXPECT_LE (result.candidates[k - 1].distance, result.candidates[k].distance);
}

TEST (PairwiseRegistration, NoOverlapFailsWithEmptyInliers)
{
  pcl::console::VERBOSITY_LEVEL level = pcl::console::getVerbosityLevel();
  pcl::console::setVerbosityLevel (pcl::console::L_ERROR);
  const mesh::TriangleMesh& full = testSphere();
  const double diagonal = full.boundingBoxDiagonal();
  // Two disjoint caps of the same object: similar kinds of bumps, no common surface.
  const mesh::TriangleMesh a =
      crop (full, [] (const Eigen::Vector3d& p) { return p.z() > 0.35; });
  mesh::TriangleMesh b =
      crop (full, [] (const Eigen::Vector3d& p) { return p.z() < -0.35; });
  b.transform (Eigen::Isometry3d (
      rigid (0.5, Eigen::Vector3d (1, 0, 0), Eigen::Vector3d (0.2, 0.0, 0.0))));
  const Described da = describe (a, diagonal);
  const Described db = describe (b, diagonal);
  ASSERT_GE (da.keypoints.size(), 3u);
  ASSERT_GE (db.keypoints.size(), 3u);
  PairwiseRegistrationResult result;
  EXPECT_FALSE (registerSignaturesMCHMM (da.signatures,
                                         da.keypoints,
                                         db.signatures,
                                         db.keypoints,
                                         pairSettings (diagonal),
                                         result));
  EXPECT_FALSE (result.converged);
  EXPECT_TRUE (result.inliers.empty());
  EXPECT_TRUE (result.transformation.isIdentity());
  EXPECT_FALSE (result.message.empty());
  pcl::console::setVerbosityLevel (level);
}

TEST (PairwiseRegistration, CostPathRecoversAPermutationAndRejectsBadInput)
{
  // Descriptor-agnostic path: 30 random keypoints, the target a moved, shuffled copy,
  // the cost the distance to the true partner plus noise.
  mesh::SplitMix64 rng (3);
  const int n = 30;
  std::vector<Eigen::Vector3d> src, tgt (n);
  std::vector<int> perm (n);
  for (int k = 0; k < n; ++k) {
    src.emplace_back (rng.uniform(), rng.uniform(), rng.uniform());
    perm[k] = (k * 7) % n;
  }
  const Eigen::Matrix4d truth =
      rigid (2.0, Eigen::Vector3d (1, 1, 0), Eigen::Vector3d (0.5, 2.0, -1.0));
  for (int k = 0; k < n; ++k)
    tgt[perm[k]] = truth.topLeftCorner<3, 3>() * src[k] + truth.topRightCorner<3, 1>();
  Eigen::MatrixXd cost (n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      cost (i, j) = (j == perm[i] ? 0.0 : 1.0) + 0.5 * rng.uniform();
  cost (0, 1) = std::numeric_limits<double>::quiet_NaN(); // tolerated as "forbidden"
  PairwiseRegistrationSettings settings;
  settings.ransac.inlier_threshold = 0.01;
  PairwiseRegistrationResult result;
  ASSERT_TRUE (registerKeypointsByCost (cost, src, tgt, settings, result))
      << result.message;
  EXPECT_TRUE (result.transformation.isApprox (truth, 1e-9));
  EXPECT_LT (translationError (result.transformation, truth), 1e-9);
  for (const auto& c : result.inliers)
    EXPECT_EQ (c.index_match, perm[c.index_query]);
  EXPECT_GE (result.inliers.size(), 10u);

  // Size mismatch and a missing threshold fail with a message, never a pose.
  EXPECT_FALSE (registerKeypointsByCost (cost.topRows (5), src, tgt, settings, result));
  EXPECT_FALSE (result.message.empty());
  EXPECT_TRUE (result.transformation.isIdentity());
  settings.ransac.inlier_threshold = 0.0;
  EXPECT_FALSE (registerKeypointsByCost (cost, src, tgt, settings, result));
  EXPECT_TRUE (result.inliers.empty());
  EXPECT_FALSE (registerSignaturesMCHMM (nullptr, src, nullptr, tgt, settings, result));
}

TEST (PairwiseRegistration, L2CostMatrixMatchesBruteForceAndForbidsNaN)
{
  pcl::PointCloud<pcl::FPFHSignature33> a, b;
  mesh::SplitMix64 rng (5);
  for (int k = 0; k < 4; ++k) {
    pcl::FPFHSignature33 f;
    for (float& x : f.histogram)
      x = static_cast<float> (rng.uniform());
    a.push_back (f);
    b.push_back (f);
  }
  b[2].histogram[5] = std::numeric_limits<float>::quiet_NaN();
  const Eigen::MatrixXd cost = l2CostMatrix (a, b);
  ASSERT_EQ (cost.rows(), 4);
  ASSERT_EQ (cost.cols(), 4);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      if (j == 2) {
        EXPECT_TRUE (std::isinf (cost (i, j)));
        continue;
      }
      double d2 = 0.0;
      for (int k = 0; k < 33; ++k)
        d2 += std::pow (double (a[i].histogram[k]) - double (b[j].histogram[k]), 2);
      EXPECT_NEAR (cost (i, j), std::sqrt (d2), 1e-4);
    }
  EXPECT_EQ (cost (1, 1), 0.0);
}

TEST (ViewGraph, MaximumSpanningTreeRoutesAroundAFailedAndAWeakWrongEdge)
{
  // Five views with known reference_from_view poses; view 5 is isolated.
  std::vector<Eigen::Matrix4d> world;
  for (int v = 0; v < 6; ++v)
    world.push_back (rigid (0.3 * v,
                            Eigen::Vector3d (0.1 * v, 1.0, 0.2),
                            Eigen::Vector3d (v, -0.5 * v, 0.1)));
  world[0] = Eigen::Matrix4d::Identity();
  auto edge = [&] (int target, int source, double weight) {
    ViewGraphEdge e;
    e.source = source;
    e.target = target;
    e.weight = weight;
    e.target_from_source = world[target].inverse() * world[source];
    return e;
  };
  std::vector<ViewGraphEdge> edges = {edge (0, 1, 40),
                                      edge (1, 2, 30),
                                      edge (2, 3, 25),
                                      edge (0, 3, 20),
                                      edge (3, 4, 35)};
  // The direct 0-2 pair failed: weight 0 and a garbage pose. It must be ignored.
  ViewGraphEdge failed = edge (0, 2, 0);
  failed.target_from_source =
      rigid (1.0, Eigen::Vector3d (0, 0, 1), Eigen::Vector3d (9, 9, 9));
  edges.push_back (failed);
  // A weak wrong 1-4 edge: the tree must prefer the stronger path.
  ViewGraphEdge wrong = edge (1, 4, 5);
  wrong.target_from_source =
      rigid (0.7, Eigen::Vector3d (1, 0, 0), Eigen::Vector3d (1, 2, 3));
  edges.push_back (wrong);
  // Same pair, NaN pose: ignored.
  ViewGraphEdge nan = edge (1, 4, 100);
  nan.target_from_source (0, 0) = std::numeric_limits<double>::quiet_NaN();
  edges.push_back (nan);

  ViewGraphSolution solution;
  std::string error;
  ASSERT_TRUE (chainMaximumSpanningTree (6, edges, 0, solution, &error)) << error;
  ASSERT_EQ (solution.poses.size(), 6u);
  // Tree: 0-1 (40), 3-4 (35), 1-2 (30), 2-3 (25); 0-3 (20) closes a cycle.
  EXPECT_EQ (solution.tree_edges, (std::vector<int>{0, 4, 1, 2}));
  for (int v = 0; v < 5; ++v) {
    EXPECT_TRUE (solution.reached[v]);
    EXPECT_TRUE (solution.poses[v].isApprox (world[v], 1e-12) || v == 0)
        << "view " << v;
    EXPECT_LT (rotationError (solution.poses[v], world[v]), 1e-5) << "view " << v;
    EXPECT_LT (translationError (solution.poses[v], world[v]), 1e-9) << "view " << v;
  }
  EXPECT_EQ (solution.parent[0], -1);
  EXPECT_EQ (solution.parent[3], 2);
  EXPECT_EQ (solution.parent[4], 3);
  EXPECT_FALSE (solution.reached[5]);
  EXPECT_TRUE (solution.poses[5].isIdentity());
  EXPECT_EQ (solution.parent[5], -1);

  // Another reference: poses become reference_from_view for that reference.
  ASSERT_TRUE (chainMaximumSpanningTree (6, edges, 3, solution, &error));
  for (int v = 0; v < 5; ++v)
    EXPECT_LT (translationError (solution.poses[v], world[3].inverse() * world[v]),
               1e-9);

  // Invalid input fails with a message.
  EXPECT_FALSE (chainMaximumSpanningTree (0, edges, 0, solution, &error));
  EXPECT_FALSE (chainMaximumSpanningTree (6, edges, 6, solution, &error));
  std::vector<ViewGraphEdge> bad = {edge (0, 7, 1)};
  EXPECT_FALSE (chainMaximumSpanningTree (6, bad, 0, solution, &error));
  EXPECT_FALSE (error.empty());
  bad = {edge (1, 1, 1)};
  EXPECT_FALSE (chainMaximumSpanningTree (6, bad, 0, solution, &error));
}

namespace {

/// Points of a bumpy height field over [x0, x1] x [-1, 1] (spacing h), moved by
/// `motion`; with `normals`, also its analytic unit normals (moved alike).
pcl::PointCloud<pcl::PointXYZ>::Ptr
heightField (double x0,
             double x1,
             double h,
             const Eigen::Matrix4d& motion = Eigen::Matrix4d::Identity(),
             pcl::PointCloud<pcl::Normal>* normals = nullptr)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  // Integer lattice: views sample the same points where they overlap (x0, x1 multiples
  // of h).
  const int i0 = static_cast<int> (std::lround (x0 / h)),
            i1 = static_cast<int> (std::lround (x1 / h));
  const int jn = static_cast<int> (std::lround (1.0 / h));
  const Eigen::Matrix3d r = motion.topLeftCorner<3, 3>();
  for (int i = i0; i <= i1; ++i)
    for (int j = -jn; j <= jn; ++j) {
      const double x = i * h, y = j * h;
      const double e1 = std::exp (-6.0 * (x * x + y * y)),
                   e2 = std::exp (-10.0 *
                                  ((x - 0.6) * (x - 0.6) + (y + 0.4) * (y + 0.4)));
      const double z =
          0.4 * std::sin (3.0 * x) * std::cos (4.0 * y) + 0.3 * e1 + 0.2 * e2;
      const Eigen::Vector3d p =
          r * Eigen::Vector3d (x, y, z) + motion.topRightCorner<3, 1>();
      cloud->push_back (pcl::PointXYZ (p.x(), p.y(), p.z()));
      if (!normals)
        continue;
      const double zx = 1.2 * std::cos (3.0 * x) * std::cos (4.0 * y) - 3.6 * x * e1 -
                        4.0 * (x - 0.6) * e2;
      const double zy = -1.6 * std::sin (3.0 * x) * std::sin (4.0 * y) - 3.6 * y * e1 -
                        4.0 * (y + 0.4) * e2;
      const Eigen::Vector3d n = r * Eigen::Vector3d (-zx, -zy, 1.0).normalized();
      pcl::Normal out;
      out.getNormalVector3fMap() = n.cast<float>();
      normals->push_back (out);
    }
  return cloud;
}

/// The height field as an ICP target, with its analytic normals or without.
ICPTarget::ConstPtr
heightFieldTarget (double x0,
                   double x1,
                   double h,
                   bool with_normals,
                   const Eigen::Matrix4d& motion = Eigen::Matrix4d::Identity())
{
  pcl::PointCloud<pcl::Normal>::Ptr normals (new pcl::PointCloud<pcl::Normal>);
  const auto points = heightField (x0, x1, h, motion, normals.get());
  return std::make_shared<const ICPTarget> (
      points, with_normals ? normals : pcl::PointCloud<pcl::Normal>::Ptr());
}

} // namespace

TEST (MultiviewICP, PairAndJointRefinementRecoverSmallErrors)
{
  for (const bool plane : {false, true}) {
    SCOPED_TRACE (plane ? "point-to-plane" : "point-to-point");
    ICPRefinementSettings settings;
    settings.gates = {0.2, 0.08, 0.04};
    settings.iterations_per_gate = 100;
    settings.point_to_plane = plane;
    // Pair: target = x in [-1, 0.5], source = x in [-0.5, 1] (overlap 2/3), same grid.
    const auto target = heightFieldTarget (-1.0, 0.5, 0.025, plane);
    ASSERT_EQ (target->hasNormals(), plane);
    const auto source = heightField (-0.5, 1.0, 0.025);
    const Eigen::Matrix4d truth = Eigen::Matrix4d::Identity();
    const Eigen::Matrix4d start = rigid (
        0.03, Eigen::Vector3d (0.3, 1, 0.2), Eigen::Vector3d (0.03, -0.02, 0.01));
    Eigen::Matrix4d refined;
    double overlap = 0.0;
    ASSERT_TRUE (refinePairICP (source, *target, start, settings, refined, &overlap));
    EXPECT_LT (rotationError (refined, truth), 0.05);
    EXPECT_LT (translationError (refined, truth), 2e-3);
    EXPECT_GT (overlap, 0.6);
    // No overlap at all: nothing to refine, the pose is returned unchanged.
    const auto far = heightField (5.0, 6.0, 0.025);
    EXPECT_FALSE (refinePairICP (far, *target, start, settings, refined));
    EXPECT_TRUE (refined.isApprox (start));

    // Joint: three strips in their own frames, views 1 and 2 perturbed.
    std::vector<Eigen::Matrix4d> truth_poses = {
        Eigen::Matrix4d::Identity(),
        rigid (0.4, Eigen::Vector3d (0, 0, 1), Eigen::Vector3d (0.2, 0, 0)),
        rigid (-0.3, Eigen::Vector3d (1, 0, 0), Eigen::Vector3d (0, 0.1, 0))};
    const double x0[3] = {-1.0, -0.6, -0.2}, x1[3] = {0.2, 0.6, 1.0};
    std::vector<pcl::PointCloud<pcl::PointXYZ>::ConstPtr> clouds;
    std::vector<ICPTarget::ConstPtr> targets;
    for (int v = 0; v < 3; ++v) {
      clouds.push_back (heightField (x0[v], x1[v], 0.025, truth_poses[v].inverse()));
      targets.push_back (
          heightFieldTarget (x0[v], x1[v], 0.025, plane, truth_poses[v].inverse()));
    }
    std::vector<Eigen::Matrix4d> poses = truth_poses;
    poses[1] = truth_poses[1] *
               rigid (0.02, Eigen::Vector3d (1, 1, 1), Eigen::Vector3d (0.02, 0.01, 0));
    poses[2] =
        truth_poses[2] *
        rigid (-0.02, Eigen::Vector3d (0, 1, 1), Eigen::Vector3d (-0.01, 0.02, 0));
    // Tight gates, as the app uses for the joint stage: a loose gate lets the parts
    // outside the overlap pull towards the other views' borders.
    settings.gates = {0.06, 0.03, 0.015};
    settings.joint_sweeps = 10;
    // Point-to-point even where the targets have normals, as mchmm_register runs it:
    // point-to-plane lets a view slide along its misplaced neighbours and stalls here
    // at ~0.4 degrees.
    settings.point_to_plane = false;
    std::string error;
    ASSERT_TRUE (refineJointICP (
        clouds, targets, {true, true, true}, 0, settings, poses, &error))
        << error;
    EXPECT_TRUE (poses[0].isIdentity());
    // Started 1.15 deg / 0.022 off; Gauss-Seidel sweeps converge slowly on this chain
    // of strips (measured: 0.20 deg after 5 sweeps, 0.10 after 10), hence the bound.
    for (int v = 1; v < 3; ++v) {
      EXPECT_LT (rotationError (poses[v], truth_poses[v]), 0.15) << v;
      EXPECT_LT (translationError (poses[v], truth_poses[v]), 2e-3) << v;
    }
    EXPECT_FALSE (
        refineJointICP (clouds, targets, {true, true}, 0, settings, poses, &error));
  }
  // The overlap measure itself: 2/3 of the source lies on the target.
  EXPECT_NEAR (overlapFraction (heightField (-0.5, 1.0, 0.025),
                                heightField (-1.0, 0.5, 0.025),
                                Eigen::Matrix4d::Identity(),
                                1e-6),
               1.0 / 1.5,
               0.025);
}

TEST (MultiviewICP, PointToPlaneConvergesInAFewIterations)
{
  // Five iterations per gate: point-to-plane ends at the truth (the tangent planes of
  // an identically sampled surface), while point-to-point, which slides by a fraction
  // of the remaining error per iteration, is still off.
  const auto source = heightField (-0.5, 1.0, 0.025);
  const Eigen::Matrix4d start =
      rigid (0.03, Eigen::Vector3d (0.3, 1, 0.2), Eigen::Vector3d (0.03, -0.02, 0.01));
  ICPRefinementSettings settings;
  settings.gates = {0.2, 0.08, 0.04};
  settings.iterations_per_gate = 5;
  double error[2];
  for (const bool plane : {false, true}) {
    settings.point_to_plane = plane;
    Eigen::Matrix4d refined;
    ASSERT_TRUE (refinePairICP (
        source, *heightFieldTarget (-1.0, 0.5, 0.025, true), start, settings, refined));
    error[plane] = rotationError (refined, Eigen::Matrix4d::Identity());
  }
  EXPECT_LT (error[1], 0.01);
  EXPECT_GT (error[0], 4.0 * error[1]);
}

TEST (MultiviewICP, TargetWithoutUsableNormalsFallsBackToPointToPoint)
{
  pcl::PointCloud<pcl::Normal>::Ptr normals (new pcl::PointCloud<pcl::Normal>);
  const auto points =
      heightField (-1.0, 0.5, 0.1, Eigen::Matrix4d::Identity(), normals.get());
  EXPECT_TRUE (ICPTarget (points, normals).hasNormals());
  auto zero = pcl::make_shared<pcl::PointCloud<pcl::Normal>> (*normals);
  (*zero)[3].getNormalVector3fMap().setZero();
  EXPECT_FALSE (ICPTarget (points, zero).hasNormals());
  auto nan = pcl::make_shared<pcl::PointCloud<pcl::Normal>> (*normals);
  (*nan)[5].normal_y = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE (ICPTarget (points, nan).hasNormals());
  auto fewer = pcl::make_shared<pcl::PointCloud<pcl::Normal>> (*normals);
  fewer->resize (fewer->size() - 1);
  EXPECT_FALSE (ICPTarget (points, fewer).hasNormals());
  EXPECT_TRUE (ICPTarget (pcl::PointCloud<pcl::PointXYZ>::ConstPtr()).empty());

  // Asked for point-to-plane, a target without usable normals gives exactly the
  // point-to-point result (and one with them a different one).
  const auto source = heightField (-0.5, 1.0, 0.1);
  const Eigen::Matrix4d start =
      rigid (0.03, Eigen::Vector3d (0.3, 1, 0.2), Eigen::Vector3d (0.03, -0.02, 0.01));
  ICPRefinementSettings settings;
  settings.gates = {0.4, 0.2};
  settings.iterations_per_gate = 5;
  Eigen::Matrix4d point, fallback, plane;
  ASSERT_TRUE (refinePairICP (source, ICPTarget (points), start, settings, point));
  settings.point_to_plane = true;
  ASSERT_TRUE (
      refinePairICP (source, ICPTarget (points, zero), start, settings, fallback));
  ASSERT_TRUE (
      refinePairICP (source, ICPTarget (points, normals), start, settings, plane));
  EXPECT_TRUE (fallback == point);
  EXPECT_FALSE (plane == point);
}
