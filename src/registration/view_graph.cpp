#include <pcl_mchmm/registration/view_graph.h>

#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/kruskal_min_spanning_tree.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <deque>
#include <iterator>
#include <numeric>
#include <sstream>

namespace pcl_mchmm {
namespace registration {

namespace {

bool
fail (std::string* error, const std::string& message)
{
  if (error)
    *error = message;
  return false;
}

bool
validateGraph (int num_views,
               const std::vector<ViewGraphEdge>& edges,
               int reference,
               std::string* error)
{
  if (num_views < 1)
    return fail (error, "the view graph needs at least one view");
  if (reference < 0 || reference >= num_views)
    return fail (error,
                 "reference view " + std::to_string (reference) + " out of range");
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const auto& edge = edges[e];
    if (edge.source < 0 || edge.source >= num_views || edge.target < 0 ||
        edge.target >= num_views) {
      std::ostringstream s;
      s << "edge " << e << " (" << edge.source << ", " << edge.target
        << ") out of range";
      return fail (error, s.str());
    }
    if (edge.source == edge.target)
      return fail (error, "edge " + std::to_string (e) + " is a self loop");
  }
  return true;
}

bool
isUsable (const ViewGraphEdge& edge)
{
  return edge.weight > 0.0 && std::isfinite (edge.weight) &&
         edge.target_from_source.allFinite();
}

Eigen::Matrix4d
inverseRigid (const Eigen::Matrix4d& t)
{
  return Eigen::Isometry3d (t).inverse().matrix(); // R^T, -R^T t
}

/// The motion of `edge` from view `from`'s frame into its other endpoint's frame.
Eigen::Matrix4d
motionFrom (const ViewGraphEdge& edge, int from)
{
  return edge.source == from ? edge.target_from_source
                             : inverseRigid (edge.target_from_source);
}

/// Breadth-first walk of the forest `tree_edges` from `reference`, composing the
/// motions (fills poses, reached, parent, parent_edge, reference, tree_edges).
void
chainForest (int num_views,
             const std::vector<ViewGraphEdge>& edges,
             const std::vector<int>& tree_edges,
             int reference,
             ViewGraphSolution& solution)
{
  std::vector<std::vector<int>> adjacent (num_views);
  for (int e : tree_edges) {
    adjacent[edges[e].source].push_back (e);
    adjacent[edges[e].target].push_back (e);
  }
  for (auto& list : adjacent)
    std::sort (list.begin(), list.end());
  solution.tree_edges = tree_edges;
  solution.reference = reference;
  solution.poses.assign (num_views, Eigen::Matrix4d::Identity());
  solution.reached.assign (num_views, false);
  solution.parent.assign (num_views, -1);
  solution.parent_edge.assign (num_views, -1);
  solution.reached[reference] = true;
  std::deque<int> queue{reference};
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop_front();
    for (int e : adjacent[v]) {
      const auto& edge = edges[e];
      const int w = edge.source == v ? edge.target : edge.source;
      if (solution.reached[w])
        continue;
      // poses[w] = reference_from_w = reference_from_v * v_from_w.
      solution.poses[w] = solution.poses[v] * motionFrom (edge, w);
      solution.reached[w] = true;
      solution.parent[w] = v;
      solution.parent_edge[w] = e;
      queue.push_back (w);
    }
  }
}

} // namespace

void
loopError (const Eigen::Matrix4d& loop,
           const Eigen::Vector3d& anchor,
           double& rotation_deg,
           double& displacement)
{
  const Eigen::Matrix3d r = loop.topLeftCorner<3, 3>();
  // Angle from the trace, clamped: rounding can push it just outside [-1, 1].
  const double c = std::clamp (0.5 * (r.trace() - 1.0), -1.0, 1.0);
  rotation_deg = std::acos (c) * 180.0 / M_PI;
  displacement = (r * anchor + loop.topRightCorner<3, 1>() - anchor).norm();
}

bool
chainMaximumSpanningTree (int num_views,
                          const std::vector<ViewGraphEdge>& edges,
                          int reference,
                          ViewGraphSolution& solution,
                          std::string* error)
{
  solution = ViewGraphSolution();
  if (!validateGraph (num_views, edges, reference, error))
    return false;

  // Usable edges only; Boost sorts by weight, and we make ties deterministic by adding
  // a tiny index-based offset far below one inlier (weights are counts in practice).
  using Graph =
      boost::adjacency_list<boost::vecS,
                            boost::vecS,
                            boost::undirectedS,
                            boost::no_property,
                            boost::property<boost::edge_weight_t,
                                            double,
                                            boost::property<boost::edge_index_t, int>>>;
  using Edge = boost::graph_traits<Graph>::edge_descriptor;
  Graph graph (num_views);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const auto& edge = edges[e];
    if (!isUsable (edge))
      continue;
    const double tie =
        1e-9 * static_cast<double> (e) / static_cast<double> (edges.size() + 1);
    boost::add_edge (
        edge.source,
        edge.target,
        Graph::edge_property_type (-edge.weight + tie, static_cast<int> (e)),
        graph);
  }
  std::vector<Edge> tree;
  boost::kruskal_minimum_spanning_tree (graph, std::back_inserter (tree));
  const auto index_map = boost::get (boost::edge_index, graph);

  std::vector<int> tree_edges;
  for (const Edge& t : tree)
    tree_edges.push_back (index_map[t]);
  chainForest (num_views, edges, tree_edges, reference, solution);
  return true;
}

bool
chainVerifiedSpanningTree (int num_views,
                           const std::vector<ViewGraphEdge>& edges,
                           int reference,
                           const CycleConsistencySettings& settings,
                           VerifiedViewGraphSolution& solution,
                           const std::vector<Eigen::Vector3d>& view_centers,
                           std::string* error)
{
  solution = VerifiedViewGraphSolution();
  if (!validateGraph (num_views, edges, reference, error))
    return false;
  if (!view_centers.empty() &&
      view_centers.size() != static_cast<std::size_t> (num_views))
    return fail (error, "view_centers must be empty or hold one point per view");
  for (const auto& c : view_centers)
    if (!c.allFinite())
      return fail (error, "view_centers must be finite");
  if (!(settings.max_rotation_deg > 0.0) || !(settings.max_translation > 0.0) ||
      !std::isfinite (settings.max_translation) ||
      !std::isfinite (settings.max_rotation_deg))
    return fail (error,
                 "cycle check: max_rotation_deg and max_translation must be finite "
                 "and > 0");
  if (settings.max_cycle_length != 3 && settings.max_cycle_length != 4)
    return fail (error, "cycle check: max_cycle_length must be 3 or 4");
  if (settings.min_consistent_cycles < 1)
    return fail (error, "cycle check: min_consistent_cycles must be >= 1");

  const int num_edges = static_cast<int> (edges.size());
  auto center = [&] (int v) {
    return view_centers.empty() ? Eigen::Vector3d::Zero() : view_centers[v];
  };
  // Adjacency of the usable edges: (edge, other view), in edge order.
  std::vector<std::vector<std::pair<int, int>>> adjacent (num_views);
  for (int e = 0; e < num_edges; ++e)
    if (isUsable (edges[e])) {
      adjacent[edges[e].source].emplace_back (e, edges[e].target);
      adjacent[edges[e].target].emplace_back (e, edges[e].source);
    }
  solution.consistent_cycles.assign (num_edges, 0);
  solution.inconsistent_cycles.assign (num_edges, 0);

  // One composed motion per cycle: start at its lowest view a, walk a -> b -> ... ->
  // a with the second view lower than the last (one direction per cycle), so each
  // cycle (each choice of edges when views have parallel edges) is tested once.
  std::vector<int> cycle_edges;
  std::vector<int> cycle_views;
  auto testCycle = [&] () {
    Eigen::Matrix4d loop = Eigen::Matrix4d::Identity();
    for (std::size_t k = 0; k < cycle_edges.size(); ++k)
      loop = motionFrom (edges[cycle_edges[k]], cycle_views[k]) * loop;
    double rotation, displacement;
    loopError (loop, center (cycle_views[0]), rotation, displacement);
    const bool consistent = rotation <= settings.max_rotation_deg &&
                            displacement <= settings.max_translation;
    for (int e : cycle_edges)
      ++(consistent ? solution.consistent_cycles : solution.inconsistent_cycles)[e];
  };
  for (int a = 0; a < num_views; ++a)
    for (const auto& [eab, b] : adjacent[a]) {
      if (b < a)
        continue;
      for (const auto& [ebc, c] : adjacent[b]) {
        if (c < a || c == b || ebc == eab)
          continue;
        // Triangles a -> b -> c -> a (b < c).
        if (b < c)
          for (const auto& [eca, back] : adjacent[c])
            if (back == a) {
              cycle_edges = {eab, ebc, eca};
              cycle_views = {a, b, c};
              testCycle();
            }
        if (settings.max_cycle_length < 4 || c == a)
          continue;
        // 4-cycles a -> b -> c -> d -> a (b < d).
        for (const auto& [ecd, d] : adjacent[c]) {
          if (d <= b || d == c)
            continue;
          for (const auto& [eda, back] : adjacent[d])
            if (back == a) {
              cycle_edges = {eab, ebc, ecd, eda};
              cycle_views = {a, b, c, d};
              testCycle();
            }
        }
      }
    }

  solution.status.assign (num_edges, EdgeStatus::Unusable);
  for (int e = 0; e < num_edges; ++e) {
    if (!isUsable (edges[e]))
      continue;
    if (solution.consistent_cycles[e] >= settings.min_consistent_cycles)
      solution.status[e] = EdgeStatus::Verified;
    else if (solution.consistent_cycles[e] == 0 && solution.inconsistent_cycles[e] == 0)
      solution.status[e] = EdgeStatus::Unverified;
    else
      solution.status[e] = EdgeStatus::Contradicted;
  }

  // Consensus growth from the reference. A spanning tree built by weight alone
  // (Kruskal) joins two views by whatever edge is strongest when they are first
  // connected, unchecked; on objects where most pairs are chance poses (a symmetric
  // figure: 40 of 66 raw pairs > 10 degrees off), chance cycles then verify some wrong
  // edges and Kruskal takes them. Growing instead places, at each step, the unplaced
  // view whose proposed pose (placed neighbour's pose times the edge) most of its
  // edges to placed views agree with: a view is placed where its neighbours vote, and
  // a lone wrong edge cannot outvote two true ones.
  std::vector<int> tree_edges;
  std::vector<Eigen::Matrix4d> placed_pose (num_views, Eigen::Matrix4d::Identity());
  std::vector<bool> placed (num_views, false);
  placed[reference] = true;
  auto agrees = [&] (int f, int w, const Eigen::Matrix4d& pose_w) {
    // Edge f joins w to a placed view u: u_from_w (edge) vs poses[u]^-1 pose_w.
    const auto& edge = edges[f];
    const int u = edge.source == w ? edge.target : edge.source;
    const Eigen::Matrix4d loop =
        inverseRigid (motionFrom (edge, w)) * inverseRigid (placed_pose[u]) * pose_w;
    double rotation, displacement;
    loopError (loop, center (w), rotation, displacement);
    return rotation <= settings.max_rotation_deg &&
           displacement <= settings.max_translation;
  };
  for (const EdgeStatus pass : {EdgeStatus::Verified, EdgeStatus::Unverified}) {
    if (pass == EdgeStatus::Unverified && !settings.use_unverified_bridges)
      break;
    while (true) {
      int best_edge = -1, best_view = -1, best_support = 0;
      Eigen::Matrix4d best_pose;
      for (int w = 0; w < num_views; ++w) {
        if (placed[w])
          continue;
        for (const auto& [e, v] : adjacent[w]) {
          if (!placed[v] || solution.status[e] != pass)
            continue;
          const Eigen::Matrix4d pose_w = placed_pose[v] * motionFrom (edges[e], w);
          int support = 0;
          for (const auto& [f, u] : adjacent[w])
            if (placed[u] && agrees (f, w, pose_w))
              ++support;
          // Most support, then most consistent cycles, then weight, then edge order.
          const bool better =
              best_edge < 0 || support > best_support ||
              (support == best_support &&
               (solution.consistent_cycles[e] > solution.consistent_cycles[best_edge] ||
                (solution.consistent_cycles[e] ==
                     solution.consistent_cycles[best_edge] &&
                 (edges[e].weight > edges[best_edge].weight ||
                  (edges[e].weight == edges[best_edge].weight && e < best_edge)))));
          if (better) {
            best_edge = e;
            best_view = w;
            best_support = support;
            best_pose = pose_w;
          }
        }
      }
      if (best_edge < 0)
        break;
      placed[best_view] = true;
      placed_pose[best_view] = best_pose;
      tree_edges.push_back (best_edge);
    }
  }
  chainForest (num_views, edges, tree_edges, reference, solution);

  // Loop closures left: every usable non-tree edge between reached views against the
  // chained poses, in the target's frame.
  std::vector<bool> in_tree (num_edges, false);
  for (int e : tree_edges)
    in_tree[e] = true;
  for (int e = 0; e < num_edges; ++e) {
    const auto& edge = edges[e];
    if (in_tree[e] || !isUsable (edge) || !solution.reached[edge.source] ||
        !solution.reached[edge.target])
      continue;
    const Eigen::Matrix4d predicted =
        inverseRigid (solution.poses[edge.target]) * solution.poses[edge.source];
    double rotation, displacement;
    loopError (predicted * inverseRigid (edge.target_from_source),
               center (edge.target),
               rotation,
               displacement);
    if (rotation <= settings.max_rotation_deg &&
        displacement <= settings.max_translation)
      ++solution.agreeing_loop_closures;
    else
      ++solution.disagreeing_loop_closures;
  }
  return true;
}

} // namespace registration
} // namespace pcl_mchmm
