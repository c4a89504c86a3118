// The Open3D baseline of the multi-view benchmark (issue #18): Open3D 0.16's own
// pipeline, as its global-registration and multiway-registration tutorials run it and
// as its reconstruction system does (voxel-down-sampled clouds, FPFH, RANSAC on
// mutual feature matches with the edge-length and distance checkers, point-to-plane
// ICP, a pose graph with line-process pruning). Only this translation unit sees
// Open3D's headers, so the rest of the harness builds without it.
#include "open3d_multiway.h"

#include <pcl_mchmm/evaluation/stopwatch.h>
#include <pcl_mchmm/registration/view_graph.h>

#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/CorrespondenceChecker.h>
#include <open3d/pipelines/registration/Feature.h>
#include <open3d/pipelines/registration/GlobalOptimization.h>
#include <open3d/pipelines/registration/PoseGraph.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>
#include <open3d/utility/Logging.h>
#include <open3d/utility/Random.h>

#include <map>
#include <memory>
#include <sstream>

namespace pcl_mchmm {
namespace evaluation {

namespace o3d_reg = open3d::pipelines::registration;
using open3d::geometry::PointCloud;

bool
registerMultiviewOpen3D (MultiviewData& data,
                         MultiviewRun& run,
                         std::string* error,
                         std::ostream* log)
{
  std::ostringstream discard;
  std::ostream& out = log ? *log : discard;
  const Open3DMultiwaySettings& o = data.settings.open3d;
  if (!(o.voxel_ratio > 0.0) || o.ransac_iterations < 1 ||
      !(o.ransac_confidence > 0.0 && o.ransac_confidence < 1.0) ||
      !(o.edge_prune_threshold >= 0.0 && o.edge_prune_threshold <= 1.0)) {
    if (error)
      *error = "open3d: voxel_ratio must be > 0, ransac_iterations >= 1, "
               "ransac_confidence in (0, 1) and edge_prune_threshold in [0, 1]";
    return false;
  }
  open3d::utility::SetVerbosityLevel (open3d::utility::VerbosityLevel::Error);
  const int n = static_cast<int> (data.views.size());
  const double voxel = o.voxel_ratio * data.d_k;
  run.method = "open3d";
  run.describe_seconds.assign (n, 0.0);

  // --- clouds and features: the tutorials' radii, all in voxels
  Stopwatch describe_watch;
  std::vector<std::shared_ptr<PointCloud>> clouds (n);
  std::vector<std::shared_ptr<o3d_reg::Feature>> features (n);
  for (int v = 0; v < n; ++v) {
    Stopwatch w;
    PointCloud full;
    full.points_.reserve (data.views[v].vertices->size());
    for (const auto& p : data.views[v].vertices->points)
      full.points_.emplace_back (p.x, p.y, p.z);
    clouds[v] = full.VoxelDownSample (voxel);
    clouds[v]->EstimateNormals (
        open3d::geometry::KDTreeSearchParamHybrid (2.0 * voxel, 30));
    // The scanner position is known for range scans; Open3D orients towards it.
    clouds[v]->OrientNormalsTowardsCameraLocation (data.settings.viewpoint);
    features[v] = o3d_reg::ComputeFPFHFeature (
        *clouds[v], open3d::geometry::KDTreeSearchParamHybrid (5.0 * voxel, 100));
    run.describe_seconds[v] = w.seconds();
    out << "  " << data.views[v].name << ": " << clouds[v]->points_.size()
        << " points, " << run.describe_seconds[v] << " s\n";
  }
  run.describe_total = describe_watch.seconds();

  // --- every candidate pair: RANSAC on features, then point-to-plane ICP. Pairs run
  // one after another (Open3D's RANSAC is itself parallel), seeded once, in order.
  open3d::utility::random::Seed (o.seed);
  const double ransac_distance = 1.5 * voxel;
  const o3d_reg::CorrespondenceCheckerBasedOnEdgeLength edge_check (0.9);
  const o3d_reg::CorrespondenceCheckerBasedOnDistance distance_check (ransac_distance);
  run.records.assign (data.pair_list.size(), PairRecord());
  std::vector<Eigen::Matrix6d> information (data.pair_list.size());
  Stopwatch match_watch;
  for (std::size_t p = 0; p < data.pair_list.size(); ++p) {
    const auto [i, j] = data.pair_list[p]; // target i, source j
    PairRecord& rec = run.records[p];
    rec.i = i;
    rec.j = j;
    rec.overlap = data.gt_overlap.empty() ? -1.0 : data.gt_overlap[p];
    Stopwatch w;
    const auto ransac = o3d_reg::RegistrationRANSACBasedOnFeatureMatching (
        *clouds[j],
        *clouds[i],
        *features[j],
        *features[i],
        true,
        ransac_distance,
        o3d_reg::TransformationEstimationPointToPoint (false),
        3,
        {std::cref (edge_check), std::cref (distance_check)},
        o3d_reg::RANSACConvergenceCriteria (o.ransac_iterations, o.ransac_confidence));
    rec.ransac_seconds = w.seconds();
    rec.inliers = static_cast<int> (ransac.correspondence_set_.size());
    rec.candidates = rec.inliers;
    rec.converged = rec.inliers >= 3 && ransac.fitness_ > 0.0;
    rec.t = ransac.transformation_;
    if (!rec.converged) {
      rec.message = "open3d: RANSAC found no consensus";
      rec.seconds = w.seconds();
      continue;
    }
    Stopwatch icp;
    const auto refined =
        o3d_reg::RegistrationICP (*clouds[j],
                                  *clouds[i],
                                  ransac_distance,
                                  ransac.transformation_,
                                  o3d_reg::TransformationEstimationPointToPlane());
    rec.t_icp = refined.transformation_;
    rec.refined = true;
    rec.icp_overlap = refined.fitness_;
    rec.verified = refined.fitness_ >= o.min_fitness;
    information[p] = o3d_reg::GetInformationMatrixFromPointClouds (
        *clouds[j], *clouds[i], ransac_distance, rec.t_icp);
    rec.icp_seconds = icp.seconds();
    rec.seconds = w.seconds();
    std::ostringstream m;
    m << "open3d: fitness " << ransac.fitness_ << " -> " << refined.fitness_;
    rec.message = m.str();
  }
  run.match_total = match_watch.seconds();

  // --- the pose graph. The initial poses come from the maximum spanning tree over
  // the ICP correspondence counts (the role of the odometry chain in Open3D's
  // tutorial, for views with no natural order); its edges are the odometry edges
  // (certain, as the tutorial treats odometry) unless every edge is uncertain, the
  // others loop closures that the line process may prune.
  std::vector<registration::ViewGraphEdge> edges (run.records.size());
  for (std::size_t p = 0; p < run.records.size(); ++p) {
    const PairRecord& rec = run.records[p];
    edges[p].source = rec.j;
    edges[p].target = rec.i;
    edges[p].weight = rec.refined && rec.verified ? information[p](5, 5) : 0.0;
    edges[p].target_from_source = rec.t_icp;
  }
  Stopwatch graph_watch;
  // The reference as in MC-HMM's graph: the first view unless another start reaches
  // more views.
  registration::ViewGraphSolution tree;
  if (!registration::chainFromBestReference (
          n,
          0,
          [&] (int start, registration::ViewGraphSolution& out) {
            return registration::chainMaximumSpanningTree (n, edges, start, out, error);
          },
          tree))
    return false;
  const int reference = tree.reference;
  std::vector<bool> in_tree (edges.size(), false);
  for (int e : tree.tree_edges)
    in_tree[e] = true;
  o3d_reg::PoseGraph graph;
  for (int v = 0; v < n; ++v)
    graph.nodes_.emplace_back (tree.poses[v]); // world_from_view: the reference's frame
  std::vector<int> graph_edge_of_pair;
  for (std::size_t p = 0; p < edges.size(); ++p) {
    if (!(edges[p].weight > 0.0) || !tree.reached[edges[p].source] ||
        !tree.reached[edges[p].target])
      continue;
    graph_edge_of_pair.push_back (static_cast<int> (p));
    graph.edges_.emplace_back (edges[p].source,
                               edges[p].target,
                               edges[p].target_from_source,
                               information[p],
                               o.all_edges_uncertain || !in_tree[p]);
  }
  const std::size_t edges_before = graph.edges_.size();
  o3d_reg::GlobalOptimization (
      graph,
      o3d_reg::GlobalOptimizationLevenbergMarquardt(),
      o3d_reg::GlobalOptimizationConvergenceCriteria(),
      o3d_reg::GlobalOptimizationOption (
          ransac_distance, o.edge_prune_threshold, 1.0, reference));
  // GlobalOptimization removes the pruned edges and keeps the order of the others.
  std::map<std::pair<int, int>, int> kept;
  for (const auto& e : graph.edges_)
    ++kept[{e.source_node_id_, e.target_node_id_}];

  auto& g = run.graph;
  g.reference = reference;
  g.reached = tree.reached;
  g.parent = tree.parent;
  g.parent_edge = tree.parent_edge;
  g.tree_edges = tree.tree_edges;
  g.status.assign (edges.size(), registration::EdgeStatus::Unusable);
  g.consistent_cycles.assign (edges.size(), 0);
  g.inconsistent_cycles.assign (edges.size(), 0);
  for (int p : graph_edge_of_pair) {
    auto it = kept.find ({edges[p].source, edges[p].target});
    const bool survived = it != kept.end() && it->second > 0;
    if (survived)
      --it->second;
    g.status[p] = survived ? registration::EdgeStatus::Verified
                           : registration::EdgeStatus::Contradicted;
  }
  run.poses_before = tree.poses;
  g.poses.resize (n);
  for (int v = 0; v < n; ++v)
    g.poses[v] = tree.reached[v] ? graph.nodes_[v].pose_ : Eigen::Matrix4d::Identity();
  run.poses = g.poses;
  run.icp_joint_total = graph_watch.seconds();
  out << "open3d: pose graph kept " << graph.edges_.size() << " of " << edges_before
      << " edges\n";
  return true;
}

} // namespace evaluation
} // namespace pcl_mchmm
