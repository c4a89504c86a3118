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

bool
chainMaximumSpanningTree (int num_views,
                          const std::vector<ViewGraphEdge>& edges,
                          int reference,
                          ViewGraphSolution& solution,
                          std::string* error)
{
  solution = ViewGraphSolution();
  auto fail = [&] (const std::string& message) {
    if (error)
      *error = message;
    return false;
  };
  if (num_views < 1)
    return fail ("the view graph needs at least one view");
  if (reference < 0 || reference >= num_views)
    return fail ("reference view " + std::to_string (reference) + " out of range");
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const auto& edge = edges[e];
    if (edge.source < 0 || edge.source >= num_views || edge.target < 0 ||
        edge.target >= num_views) {
      std::ostringstream s;
      s << "edge " << e << " (" << edge.source << ", " << edge.target
        << ") out of range";
      return fail (s.str());
    }
    if (edge.source == edge.target)
      return fail ("edge " + std::to_string (e) + " is a self loop");
  }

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
    if (!(edge.weight > 0.0) || !std::isfinite (edge.weight) ||
        !edge.target_from_source.allFinite())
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

  // Adjacency of the forest, then BFS from the reference.
  std::vector<std::vector<int>> adjacent (num_views);
  for (const Edge& t : tree) {
    const int e = index_map[t];
    solution.tree_edges.push_back (e);
    adjacent[edges[e].source].push_back (e);
    adjacent[edges[e].target].push_back (e);
  }
  for (auto& list : adjacent)
    std::sort (list.begin(), list.end());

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
      const Eigen::Matrix4d v_from_w =
          edge.target == v
              ? edge.target_from_source
              : Eigen::Isometry3d (edge.target_from_source).inverse().matrix();
      solution.poses[w] = solution.poses[v] * v_from_w;
      solution.reached[w] = true;
      solution.parent[w] = v;
      solution.parent_edge[w] = e;
      queue.push_back (w);
    }
  }
  return true;
}

} // namespace registration
} // namespace pcl_mchmm
