#pragma once

/** \file view_graph.h
 * \brief Multi-view pose chaining: pairwise motions -> one frame, along the maximum
 * spanning tree of the view graph weighted by inlier counts (method.md §9.2, issue #6).
 *
 * Chaining along a spanning tree instead of the sequence k -> k-1 means a single failed
 * or weak pair does not break the chain (the tree routes around it), and each view is
 * reached through the best supported path. Eigen + Boost Graph only (no PCL).
 *
 * A spanning tree alone trusts every edge it takes: one confident wrong pair (issue
 * #18: a 129 degree pose between two views with 3.5% overlap, whose inlier count beat
 * the true pairs) enters the tree and drags a whole subtree with it.
 * chainVerifiedSpanningTree first checks every edge against the cycles it closes: the
 * motions around a cycle of correct edges compose to (nearly) the identity, while a
 * cycle with one wrong edge cannot, so an edge that lies on no consistent cycle but on
 * an inconsistent one is dropped before the tree is built.
 */

#include <Eigen/Core>

#include <string>
#include <utility>
#include <vector>

namespace pcl_mchmm {
namespace registration {

/** \brief One registered pair: `target_from_source` maps view `source`'s coordinates
 * into view `target`'s (p_target = T * p_source). */
struct ViewGraphEdge {
  int source = -1;
  int target = -1;
  /// Support of the motion, e.g. the RANSAC inlier count. Edges with weight <= 0 or a
  /// non-finite weight or motion are ignored (failed pairs).
  double weight = 0.0;
  Eigen::Matrix4d target_from_source = Eigen::Matrix4d::Identity();
};

/** \brief The chained poses. */
struct ViewGraphSolution {
  /// reference_from_view for every view (p_reference = poses[v] * p_v); the identity
  /// for the reference and for views that could not be reached.
  std::vector<Eigen::Matrix4d> poses;
  /// True for the reference and every view connected to it by usable edges.
  std::vector<bool> reached;
  /// Indices (into the input edges) of the maximum spanning forest, in Kruskal order.
  std::vector<int> tree_edges;
  /// Parent view of each view in the tree rooted at the reference (-1 for the reference
  /// and for unreached views), and the edge to it (-1 likewise).
  std::vector<int> parent;
  std::vector<int> parent_edge;
  int reference = 0;
};

/** \brief Maximum spanning forest (Boost Graph's Kruskal on negated weights; ties
 * broken by edge order, so the result is deterministic), then a breadth-first walk from
 * `reference` composing the motions (inverting an edge when it is walked from target to
 * source).
 * \return false with `error` on invalid input (num_views < 1, reference or an edge
 * endpoint out of range, a self loop). Unreached views are not an error: check
 * `solution.reached`. */
bool
chainMaximumSpanningTree (int num_views,
                          const std::vector<ViewGraphEdge>& edges,
                          int reference,
                          ViewGraphSolution& solution,
                          std::string* error = nullptr);

/** \brief Settings of the cycle-consistency check (chainVerifiedSpanningTree). */
struct CycleConsistencySettings {
  /// A cycle is consistent when the rotation of its composed motion is below this
  /// (degrees; default 10: raw RANSAC poses of the bunny pairs err by up to ~3 degrees
  /// each, so a 4-cycle of correct edges stays well inside, while the wrong poses of
  /// issue #18 were 13-171 degrees off).
  double max_rotation_deg = 10.0;
  /// ... and it moves the anchor of the view where the cycle starts (its centre, see
  /// chainVerifiedSpanningTree) by less than this (mesh units; REQUIRED > 0, no default
  /// fits every scale: mchmm_register uses 1 d_K, four RANSAC inlier thresholds).
  double max_translation = 0.0;
  /// Longest cycles enumerated: 3 (triangles only) or 4 (default 4). Triangles need
  /// three mutually overlapping views; 4-cycles also verify edges of a sparse turntable
  /// ring where only neighbours overlap.
  int max_cycle_length = 4;
  /// Consistent cycles an edge needs to count as verified (default 1). One is enough:
  /// a consistent cycle through a wrong edge needs a second wrong edge that cancels it.
  int min_consistent_cycles = 1;
  /// Edges that close no cycle at all (nothing confirms nor contradicts them) may still
  /// connect views that the verified edges do not reach (default true; false: such
  /// views stay unreached). Edges that close only inconsistent cycles are never used.
  bool use_unverified_bridges = true;
};

/** \brief Per-edge outcome of the cycle check. */
enum class EdgeStatus {
  Unusable,     ///< weight <= 0 or non-finite weight / motion (a failed pair)
  Verified,     ///< on >= min_consistent_cycles consistent cycles
  Unverified,   ///< on no cycle at all
  Contradicted, ///< on inconsistent cycles only: dropped
};

/** \brief The chained poses plus the evidence of the cycle check. */
struct VerifiedViewGraphSolution : ViewGraphSolution {
  /// One entry per input edge.
  std::vector<EdgeStatus> status;
  /// Consistent / inconsistent cycles through each input edge.
  std::vector<int> consistent_cycles;
  std::vector<int> inconsistent_cycles;
  /// Non-tree usable edges whose motion agrees (within the cycle tolerances) with the
  /// chained poses, and those that do not (after the drop of contradicted edges this
  /// counts the disagreement that is left).
  int agreeing_loop_closures = 0;
  int disagreeing_loop_closures = 0;
};

/** \brief Rotation (degrees) and anchor displacement of a loop motion `loop` (a motion
 * of one view's frame onto itself, ideally the identity), with `anchor` in that frame.
 */
void
loopError (const Eigen::Matrix4d& loop,
           const Eigen::Vector3d& anchor,
           double& rotation_deg,
           double& displacement);

/** \brief Cycle-verified chaining (only the reference's component is placed; views
 * the usable edges do not connect to it stay unreached).
 *
 * 1. Every cycle of 3 (and 4, see CycleConsistencySettings::max_cycle_length) distinct
 *    views joined by usable edges is composed, starting at its lowest-numbered view;
 *    it is consistent when loopError is within both tolerances, with the anchor
 *    `view_centers[start]` (empty `view_centers`: the origin of each view's frame,
 *    which makes the translation test depend on where the scanner put its origin;
 *    give the centroids).
 * 2. Each edge is Verified, Unverified (no cycle) or Contradicted (inconsistent
 *    cycles only), see EdgeStatus.
 * 3. Consensus growth from `reference`: repeatedly, the unplaced view is placed whose
 *    pose proposed by one verified edge to a placed view agrees (loopError within the
 *    tolerances) with the most of its usable edges to placed views (ties: the edge's
 *    consistent cycles, then its weight, then edge order); that edge joins the tree.
 *    Then, if allowed, unverified edges place the views left, the same way;
 *    contradicted edges never place a view. Why not Kruskal on the verified edges:
 *    where most pairs are chance poses (40 of 66 raw pairs of a symmetric synthetic
 *    figure), chance cycles verify some wrong edges, and a weight order takes them
 *    unchecked; growth lets each view's neighbours vote. The poses are then chained as
 *    in chainMaximumSpanningTree (tree_edges in placement order).
 *
 * Deterministic (no randomness; ties by edge order). Cost: O(E * V^2) composed motions
 * for 4-cycles, negligible next to pairwise registration for tens of views.
 * \return false with `error` on the invalid input of chainMaximumSpanningTree, a
 * `view_centers` of the wrong size, or invalid settings. */
bool
chainVerifiedSpanningTree (int num_views,
                           const std::vector<ViewGraphEdge>& edges,
                           int reference,
                           const CycleConsistencySettings& settings,
                           VerifiedViewGraphSolution& solution,
                           const std::vector<Eigen::Vector3d>& view_centers = {},
                           std::string* error = nullptr);

/** \brief Chains from `preferred` and, while views stay unreached, from every other
 * view in turn; keeps the solution that reaches the most views (the earliest start on
 * ties), so that a first view which registered with nothing, or only through edges the
 * cycle check dropped, cannot leave the others unreached (issue #18: held-out camel and
 * man sets, 1 and 3 of 12 views reached from their first view). `chain (reference,
 * solution)` is chainMaximumSpanningTree or chainVerifiedSpanningTree with the other
 * arguments bound; graph operations cost nothing next to the pairs, so the extra starts
 * are cheap. The solution's `reference` says which view won.
 * \return false when chaining from `preferred` fails (invalid input) */
template <typename Solution, typename Chain>
bool
chainFromBestReference (int num_views, int preferred, Chain&& chain, Solution& solution)
{
  auto reachedCount = [] (const Solution& s) {
    int count = 0;
    for (const bool r : s.reached)
      count += r;
    return count;
  };
  if (!chain (preferred, solution))
    return false;
  int best = reachedCount (solution);
  for (int from = 0; from < num_views && best < num_views; ++from) {
    if (from == preferred)
      continue;
    Solution trial;
    if (!chain (from, trial))
      continue;
    if (const int count = reachedCount (trial); count > best) {
      best = count;
      solution = std::move (trial);
    }
  }
  return true;
}

} // namespace registration
} // namespace pcl_mchmm
