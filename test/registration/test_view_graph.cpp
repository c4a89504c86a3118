// Tests of the cycle-verified view graph (issue #18 item 3): a turntable set of views
// whose poses are known analytically, pairwise motions with small errors, and one
// deliberately wrong pair pose with a high weight injected. The plain maximum spanning
// tree takes the wrong edge (checked, so the test proves something); the verified tree
// must drop it and place every view correctly.

#include <pcl_mchmm/mesh/stanford_conf.h>
#include <pcl_mchmm/registration/view_graph.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "pose_test_utils.h"

#include <cmath>
#include <random>

using namespace pcl_mchmm;
using namespace pcl_mchmm::registration;

namespace {

constexpr double kDeg = M_PI / 180.0;

using test::rigid;
using test::rotationError;

/// A turntable: view v sees an object of radius ~0.1 (metres) at the origin of the
/// world from 0.6 away, after the table turned by v * 360 / n degrees; alternate views
/// 20 degrees higher. world_from_view[v] maps view v's (camera) frame into the world.
/// Each view's points lie around its centre (0, 0, 0.6) in its own frame.
struct Turntable {
  explicit Turntable (int n)
  {
    for (int v = 0; v < n; ++v) {
      const double yaw = 2.0 * M_PI * v / n;
      const double tilt = (v % 2 ? 20.0 : 0.0) * kDeg;
      // Camera at distance 0.6 looking at the origin: world_from_view = R_yaw R_tilt
      // * translate(0, 0, -0.6) (the object at z = 0.6 in the camera frame).
      const Eigen::Matrix4d turn =
          rigid (yaw, Eigen::Vector3d::UnitY(), Eigen::Vector3d::Zero()) *
          rigid (tilt, Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero());
      world_from_view.push_back (
          turn * rigid (0.0, Eigen::Vector3d::UnitX(), Eigen::Vector3d (0, 0, -0.6)));
      centers.emplace_back (0.0, 0.0, 0.6);
    }
  }
  Eigen::Matrix4d
  truth (int target, int source) const
  {
    return world_from_view[target].inverse() * world_from_view[source];
  }
  std::vector<Eigen::Matrix4d> world_from_view;
  std::vector<Eigen::Vector3d> centers;
};

/// Pairs of views up to `reach` steps apart on the ring, with the true motion spoiled
/// by a random rotation of up to `rot_deg` about the view centre and a translation of
/// up to `trans` (a RANSAC pose), and weights 20-60 (inlier counts).
std::vector<ViewGraphEdge>
noisyEdges (
    const Turntable& table, int reach, double rot_deg, double trans, unsigned seed)
{
  std::mt19937 rng (seed);
  std::uniform_real_distribution<double> u (-1.0, 1.0);
  const int n = static_cast<int> (table.world_from_view.size());
  std::vector<ViewGraphEdge> edges;
  for (int i = 0; i < n; ++i)
    for (int step = 1; step <= reach; ++step) {
      const int j = (i + step) % n;
      if (step * 2 == n && j < i)
        continue; // opposite pairs once
      ViewGraphEdge e;
      e.target = std::min (i, j);
      e.source = std::max (i, j);
      const Eigen::Vector3d c = table.centers[e.target];
      const Eigen::Matrix4d spoil =
          rigid (0.0, Eigen::Vector3d::UnitX(), c) *
          rigid (rot_deg * kDeg * std::abs (u (rng)),
                 Eigen::Vector3d (u (rng), u (rng), u (rng)),
                 trans * Eigen::Vector3d (u (rng), u (rng), u (rng)) /
                     std::sqrt (3.0)) *
          rigid (0.0, Eigen::Vector3d::UnitX(), -c);
      e.target_from_source = spoil * table.truth (e.target, e.source);
      e.weight = 40.0 + 20.0 * u (rng);
      edges.push_back (e);
    }
  return edges;
}

/// Every reached view's world pose (anchored at view 0's truth) against the truth:
/// the largest rotation error in degrees, or +inf when a view is unreached.
double
worstViewError (const Turntable& table, const ViewGraphSolution& solution)
{
  double worst = 0.0;
  for (std::size_t v = 0; v < solution.poses.size(); ++v) {
    if (!solution.reached[v])
      return std::numeric_limits<double>::infinity();
    worst = std::max (worst,
                      rotationError (table.world_from_view[0] * solution.poses[v],
                                     table.world_from_view[v]));
  }
  return worst;
}

CycleConsistencySettings
settingsForTable ()
{
  CycleConsistencySettings s;
  s.max_translation = 0.01; // 1 d_K of a 0.2 m object
  return s;
}

} // namespace

/// Issue #18: a first view that registered with nothing must not leave every other view
/// unreached. The preferred start stays whenever it reaches as many views as any other;
/// otherwise the earliest start that reaches the most wins, for either chaining.
TEST (ViewGraph, ChainingStartsElsewhereWhenTheFirstViewIsCutOff)
{
  auto edge = [] (int s, int t, double w) {
    registration::ViewGraphEdge e;
    e.source = s;
    e.target = t;
    e.weight = w;
    return e;
  };
  // Views 1-2-3 joined, 0 alone (its only edge failed).
  std::vector<registration::ViewGraphEdge> edges = {
      edge (1, 2, 5.0), edge (2, 3, 7.0), edge (0, 3, 0.0)};
  auto mst = [&] (int start, registration::ViewGraphSolution& out) {
    return registration::chainMaximumSpanningTree (4, edges, start, out);
  };
  registration::ViewGraphSolution solution;
  ASSERT_TRUE (registration::chainFromBestReference (4, 0, mst, solution));
  EXPECT_EQ (solution.reference, 1);
  EXPECT_EQ (solution.reached, (std::vector<bool>{false, true, true, true}));
  // The verified chaining gives the same (no cycle here: the edges bridge).
  CycleConsistencySettings cycles;
  cycles.max_translation = 1.0;
  registration::VerifiedViewGraphSolution verified;
  ASSERT_TRUE (registration::chainFromBestReference (
      4,
      0,
      [&] (int start, registration::VerifiedViewGraphSolution& out) {
        return registration::chainVerifiedSpanningTree (4, edges, start, cycles, out);
      },
      verified));
  EXPECT_EQ (verified.reference, 1);
  EXPECT_EQ (verified.reached, solution.reached);
  // Once 0 joins the group it is the reference again.
  edges[2].weight = 1.0;
  ASSERT_TRUE (registration::chainFromBestReference (4, 0, mst, solution));
  EXPECT_EQ (solution.reference, 0);
  EXPECT_EQ (solution.reached, std::vector<bool> (4, true));
  // Two groups of equal size: the preferred start's group wins.
  edges = {edge (0, 1, 1.0), edge (2, 3, 9.0)};
  ASSERT_TRUE (registration::chainFromBestReference (4, 0, mst, solution));
  EXPECT_EQ (solution.reference, 0);
  // Invalid input fails from the preferred start.
  edges = {edge (1, 7, 1.0)};
  EXPECT_FALSE (registration::chainFromBestReference (4, 0, mst, solution));
}

TEST (ViewGraphCycles, LoopErrorOfTheIdentityAndOfAKnownMotion)
{
  double rot, disp;
  loopError (Eigen::Matrix4d::Identity(), Eigen::Vector3d (1, 2, 3), rot, disp);
  EXPECT_NEAR (rot, 0.0, 1e-6);
  EXPECT_NEAR (disp, 0.0, 1e-12);
  // 90 degrees about z through the origin moves the anchor (1, 0, 0) to (0, 1, 0).
  loopError (rigid (90.0 * kDeg, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero()),
             Eigen::Vector3d (1, 0, 0),
             rot,
             disp);
  EXPECT_NEAR (rot, 90.0, 1e-9);
  EXPECT_NEAR (disp, std::sqrt (2.0), 1e-12);
  // A rotation about the anchor itself does not move it.
  const Eigen::Vector3d c (0.3, -0.2, 0.6);
  const Eigen::Matrix4d about_c =
      rigid (0.0, Eigen::Vector3d::UnitX(), c) *
      rigid (30.0 * kDeg, Eigen::Vector3d (1, 1, 0), Eigen::Vector3d::Zero()) *
      rigid (0.0, Eigen::Vector3d::UnitX(), -c);
  loopError (about_c, c, rot, disp);
  EXPECT_NEAR (rot, 30.0, 1e-9);
  EXPECT_NEAR (disp, 0.0, 1e-12);
  // 180 degrees (the trace clamp).
  loopError (rigid (M_PI, Eigen::Vector3d::UnitY(), Eigen::Vector3d::Zero()),
             Eigen::Vector3d::Zero(),
             rot,
             disp);
  EXPECT_NEAR (rot, 180.0, 1e-6);
}

TEST (ViewGraphCycles, OneConfidentWrongEdgeIsDroppedAndEveryViewEndsCorrect)
{
  // 12 views, each paired with its two neighbours on each side (as on a turntable,
  // where views 60 degrees apart still overlap), raw poses up to 3 degrees / 2 mm off.
  const Turntable table (12);
  const int n = 12;
  std::vector<ViewGraphEdge> edges = noisyEdges (table, 2, 3.0, 0.002, 7);
  // The baseline: every view within ~6 degrees (a few chained 3-degree errors).
  {
    ViewGraphSolution plain;
    ASSERT_TRUE (chainMaximumSpanningTree (n, edges, 0, plain));
    EXPECT_LT (worstViewError (table, plain), 8.0);
  }
  // Issue #18's failure: a chance pose between two views with almost no overlap, 129
  // degrees off, with more inliers than any true pair.
  ViewGraphEdge wrong;
  wrong.target = 0;
  wrong.source = 6;
  wrong.weight = 500.0;
  wrong.target_from_source = rigid (129.0 * kDeg,
                                    Eigen::Vector3d (0.3, 1.0, -0.2),
                                    Eigen::Vector3d (0.02, 0, 0)) *
                             table.truth (0, 6);
  ASSERT_GT (rotationError (wrong.target_from_source, table.truth (0, 6)), 120.0);
  edges.push_back (wrong);
  const int wrong_index = static_cast<int> (edges.size()) - 1;

  ViewGraphSolution plain;
  ASSERT_TRUE (chainMaximumSpanningTree (n, edges, 0, plain));
  // The plain tree takes it (the strongest edge) and puts half the views far off.
  EXPECT_EQ (plain.tree_edges.front(), wrong_index);
  EXPECT_GT (worstViewError (table, plain), 90.0);

  VerifiedViewGraphSolution verified;
  std::string error;
  ASSERT_TRUE (chainVerifiedSpanningTree (
      n, edges, 0, settingsForTable(), verified, table.centers, &error))
      << error;
  EXPECT_EQ (verified.status[wrong_index], EdgeStatus::Contradicted);
  EXPECT_EQ (verified.consistent_cycles[wrong_index], 0);
  EXPECT_GT (verified.inconsistent_cycles[wrong_index], 0);
  for (int e = 0; e < wrong_index; ++e)
    EXPECT_EQ (verified.status[e], EdgeStatus::Verified) << "edge " << e;
  for (int e : verified.tree_edges)
    EXPECT_NE (e, wrong_index);
  EXPECT_LT (worstViewError (table, verified), 8.0);
  // Every true non-tree edge agrees with the chained poses; only the wrong one does
  // not.
  EXPECT_EQ (verified.disagreeing_loop_closures, 1);
  EXPECT_EQ (verified.agreeing_loop_closures,
             static_cast<int> (edges.size()) - 1 - (n - 1));
}

TEST (ViewGraphCycles, AWrongPoseOnATruePairIsDroppedWhateverItsError)
{
  // The wrong pose sits on a pair that truly overlaps (neighbours 3 and 4) and is the
  // strongest edge: 13, 129 and 171 degrees off (the confident wrong poses of issue
  // #18), about the view centre so that only the rotation test can catch it.
  const Turntable table (12);
  const int n = 12;
  for (const double spoil_deg : {13.0, 129.0, 171.0}) {
    std::vector<ViewGraphEdge> edges = noisyEdges (table, 2, 2.0, 0.002, 11);
    int target_edge = -1;
    for (std::size_t e = 0; e < edges.size(); ++e)
      if (edges[e].target == 3 && edges[e].source == 4)
        target_edge = static_cast<int> (e);
    ASSERT_GE (target_edge, 0);
    ViewGraphEdge& bad = edges[target_edge];
    bad.weight = 900.0;
    const Eigen::Vector3d c = table.centers[3];
    bad.target_from_source = rigid (0.0, Eigen::Vector3d::UnitX(), c) *
                             rigid (spoil_deg * kDeg,
                                    Eigen::Vector3d (1.0, 0.2, 0.5),
                                    Eigen::Vector3d::Zero()) *
                             rigid (0.0, Eigen::Vector3d::UnitX(), -c) *
                             table.truth (3, 4);

    ViewGraphSolution plain;
    ASSERT_TRUE (chainMaximumSpanningTree (n, edges, 0, plain));
    EXPECT_GT (worstViewError (table, plain), spoil_deg - 5.0) << spoil_deg;

    VerifiedViewGraphSolution verified;
    ASSERT_TRUE (chainVerifiedSpanningTree (
        n, edges, 0, settingsForTable(), verified, table.centers));
    EXPECT_EQ (verified.status[target_edge], EdgeStatus::Contradicted) << spoil_deg;
    EXPECT_LT (worstViewError (table, verified), 6.0) << spoil_deg;
  }
}

TEST (ViewGraphCycles, EdgesOnNoCycleBridgeOnlyWhenAllowedAndBadInputFails)
{
  // A chain 0-1-2-3 (no cycle): every edge unverified; bridges reach every view.
  const Turntable table (8);
  std::vector<ViewGraphEdge> edges;
  for (int v = 0; v + 1 < 4; ++v) {
    ViewGraphEdge e;
    e.target = v;
    e.source = v + 1;
    e.weight = 10.0;
    e.target_from_source = table.truth (v, v + 1);
    edges.push_back (e);
  }
  CycleConsistencySettings s = settingsForTable();
  VerifiedViewGraphSolution solution;
  ASSERT_TRUE (chainVerifiedSpanningTree (8, edges, 0, s, solution, table.centers));
  for (int v = 0; v < 4; ++v) {
    EXPECT_TRUE (solution.reached[v]);
    EXPECT_LT (rotationError (table.world_from_view[0] * solution.poses[v],
                              table.world_from_view[v]),
               1e-6);
  }
  for (int v = 4; v < 8; ++v)
    EXPECT_FALSE (solution.reached[v]);
  for (auto st : solution.status)
    EXPECT_EQ (st, EdgeStatus::Unverified);
  s.use_unverified_bridges = false;
  ASSERT_TRUE (chainVerifiedSpanningTree (8, edges, 0, s, solution, table.centers));
  EXPECT_TRUE (solution.reached[0]);
  EXPECT_FALSE (solution.reached[1]);

  // A triangle with one wrong edge and nothing else: the wrong edge cannot be told
  // from the two true ones, so all three are contradicted and none is chained (better
  // unreached than wrong).
  ViewGraphEdge close;
  close.target = 0;
  close.source = 2;
  close.weight = 50.0;
  close.target_from_source =
      rigid (40.0 * kDeg, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero()) *
      table.truth (0, 2);
  std::vector<ViewGraphEdge> triangle = {edges[0], edges[1], close};
  s = settingsForTable();
  ASSERT_TRUE (chainVerifiedSpanningTree (8, triangle, 0, s, solution, table.centers));
  EXPECT_TRUE (solution.tree_edges.empty());
  EXPECT_FALSE (solution.reached[1]);
  EXPECT_FALSE (solution.reached[2]);

  // Bad input fails with a message.
  std::string error;
  s.max_translation = 0.0;
  EXPECT_FALSE (
      chainVerifiedSpanningTree (8, edges, 0, s, solution, table.centers, &error));
  EXPECT_FALSE (error.empty());
  s = settingsForTable();
  s.max_cycle_length = 5;
  EXPECT_FALSE (chainVerifiedSpanningTree (8, edges, 0, s, solution, {}, &error));
  s = settingsForTable();
  EXPECT_FALSE (chainVerifiedSpanningTree (
      8, edges, 0, s, solution, std::vector<Eigen::Vector3d> (3), &error));
  EXPECT_FALSE (chainVerifiedSpanningTree (8, edges, 9, s, solution, {}, &error));
}
