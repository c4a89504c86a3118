#pragma once

/** \file view_graph.h
 * \brief Multi-view pose chaining: pairwise motions -> one frame, along the maximum
 * spanning tree of the view graph weighted by inlier counts (method.md §9.2, issue #6).
 *
 * Chaining along a spanning tree instead of the sequence k -> k-1 means a single failed
 * or weak pair does not break the chain (the tree routes around it), and each view is
 * reached through the best supported path. Eigen + Boost Graph only (no PCL).
 */

#include <Eigen/Core>

#include <string>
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

} // namespace registration
} // namespace pcl_mchmm
