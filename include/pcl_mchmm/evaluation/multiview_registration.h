#pragma once

/** \file multiview_registration.h
 * \brief The multi-view registration run of mchmm_register (paper §4.2, issues #6 and
 * #18): partially overlapping scans into the frame of the first one, and its
 * evaluation against a ground truth.
 *
 * Per pair: keypoints + descriptors of both views (MC-HMM, or PCL's FPFH / SHOT on the
 * same keypoints; or PCL's SampleConsensusPrerejective on dense FPFH as a baseline) ->
 * one-to-one assignment -> rigid RANSAC -> pose; with ICP, pairwise ICP and the surface
 * check (the refined pose must explain the overlap from both scanners); then a view
 * graph weighted by inlier counts whose edges must survive the cycle check, poses
 * chained along its maximum spanning tree, and joint ICP. The stages themselves live in
 * registration/ (pairwise_registration.h, pair_verification.h, view_graph.h,
 * multiview_icp.h); this is the orchestration: loading, description (with a signature
 * cache), the order of the stages, the ground-truth figures and the summary.
 *
 * Research harness, not public API: these headers are not installed.
 */

#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/hmm/score_matrix.h>
#include <pcl_mchmm/mesh/stanford_conf.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>
#include <pcl_mchmm/registration/multiview_icp.h>
#include <pcl_mchmm/registration/pair_verification.h>
#include <pcl_mchmm/registration/view_graph.h>

#include <pcl/correspondence.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <nlohmann/json.hpp>

#include <iosfwd>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace pcl_mchmm {
namespace evaluation {

/** \brief The Open3D baseline ("open3d", built when Open3D is found): Open3D 0.16's
 * FPFH + RANSAC + point-to-plane ICP + pose-graph pipeline, as its tutorials and
 * reconstruction system run it, with every radius in voxels (normals 2, FPFH 5,
 * RANSAC and ICP correspondences 1.5). */
struct Open3DMultiwaySettings {
  /// Voxel of the down-sampled clouds, as a fraction of d_K (default 0.125: chosen on
  /// the bunny, bull and armadillo sets over 0.125 / 0.25 / 0.5; at 0.25 a chance pose
  /// entered the bunny's tree, at 0.5 half the bunny's pairs failed).
  double voxel_ratio = 0.125;
  /// RANSAC iterations and confidence (default 100000 / 0.999, the tutorials').
  int ransac_iterations = 100000;
  double ransac_confidence = 0.999;
  /// A pair enters the pose graph when its ICP fitness (the fraction of the source
  /// within 1.5 voxels of the target) reaches this (default 0.1).
  double min_fitness = 0.1;
  /// Line-process weight below which a loop closure is pruned (default 0.25).
  double edge_prune_threshold = 0.25;
  /// Let the line process prune the spanning-tree edges too (default false: they are
  /// the odometry edges, certain, as in Open3D's multiway tutorial).
  bool all_edges_uncertain = false;
  int seed = 0; ///< Open3D's global RANSAC seed (default 0)
};

/** \brief Settings of a multi-view run (mchmm_register's flags; lengths in the data
 * unit unless stated). */
struct MultiviewSettings {
  /// Candidate pairs: "all" (every pair, default) or "sequential" (k, k+1).
  std::string pairs = "all";
  /// Refine every registered pair and then all views jointly by ICP (default off).
  bool icp = false;
  /// Pair ICP objective: "point" (point-to-point, default) or "plane" (point-to-plane
  /// against the target view's mesh normals). The joint refinement is point-to-point.
  std::string icp_objective = "point";
  /// RANSAC inlier threshold tau_in as a fraction of d_K (default 0.25).
  double inlier_ratio = 0.25;
  /// Keypoint normals join the final RANSAC least-squares fit, each weighing like a
  /// point pair this many d_K from the centroid (default 1; 0 = points only).
  double normal_lever_ratio = 1.0;
  /// Also propose each keypoint's K best targets after the assignment (default 0).
  int top_k = 0;
  /// Assignment dummy cost quantile (default 0.5).
  double dummy_quantile = 0.5;
  /// With ICP, a pair whose refined pose leaves less than this fraction of its source
  /// within the last gate of the target is dropped (default 0.05).
  double min_verified_overlap = 0.05;
  /// Scanner position in every view's own frame (default 0,0,1000: the Stanford scans,
  /// +z, far); orients the faces and places the scanner for the surface check.
  Eigen::Vector3d viewpoint = Eigen::Vector3d (0.0, 0.0, 1000.0);
  /// "verified" (default: drop edges that close only inconsistent cycles, then the
  /// maximum spanning tree) or "mst" (the plain maximum spanning tree).
  std::string graph = "verified";
  /// The cycle check; its max_translation is set from cycle_translation_ratio.
  registration::CycleConsistencySettings cycles;
  /// Largest displacement of a view's centroid around a consistent cycle, in d_K
  /// (default 1).
  double cycle_translation_ratio = 1.0;
  /// With ICP, the surface check of every refined pair (default on).
  bool surface_check = true;
  registration::PairVerificationSettings pair_check;
  /// Keep every S-th row/column of range scans before meshing (default 1).
  int grid_stride = 1;
  /// ICP / merged-cloud voxel in mm (default 1), and millimetres per data unit
  /// (default 1000: metres).
  double voxel_mm = 1.0, unit_mm = 1000.0;
  /// Signature cache folder (empty, the default: no cache).
  std::string cache_dir;
  /// Ground truth (Stanford .conf; empty: none): errors per pair and per view.
  std::string conf_path;
  /// The descriptor (mchmm_register: preset v1 with
  /// apps::registrationDescriptorDefaults). support_radius 0: support_ratio of the
  /// first view's box diagonal; the detector scale is that diagonal for every view.
  features::MCHMMSettings descriptor;
  /// MC-HMM matching (its num_threads is replaced by 1: pairs run in parallel).
  hmm::ScoreMatrixSettings score;
  Open3DMultiwaySettings open3d; ///< the "open3d" method only
};

/** \brief One loaded view. */
struct RegistrationView {
  using Cloud = pcl::PointCloud<pcl::PointXYZ>;
  std::string path, name;
  std::shared_ptr<mesh::TriangleMesh> mesh;
  Cloud::Ptr vertices; ///< all mesh vertices
  Cloud::Ptr dense;    ///< voxel cloud (ICP target, merged cloud)
  Cloud::Ptr sparse;   ///< 2x voxel cloud (ICP source)
  /// `dense` with the mesh's normals and its kd-tree, the ICP target (with --icp only)
  registration::ICPTarget::ConstPtr icp_target;
  std::vector<int> keypoint_vertices;
  std::vector<Eigen::Vector3d> keypoints;
  std::vector<Eigen::Vector3d> keypoint_normals;
  bool has_gt = false;
  Eigen::Matrix4d gt = Eigen::Matrix4d::Identity(); ///< world_from_view
};

/** \brief Everything loaded once and shared by every method of a run. */
struct MultiviewData {
  MultiviewSettings settings; ///< as resolved (d_K, detector scale, cycle translation)
  std::vector<RegistrationView> views;
  double d_k = 0.0;      ///< support radius (data unit)
  double diagonal = 0.0; ///< first view's box diagonal
  double load_seconds = 0.0;
  bool have_gt = false;                       ///< every view has a ground-truth pose
  std::vector<Eigen::Vector3d> view_centers;  ///< centroid of each dense cloud
  std::vector<std::pair<int, int>> pair_list; ///< (target i, source j), i < j
  std::vector<double> gt_overlap; ///< per pair: max of both directions, -1 without gt
  /// Surface-check views (with ICP and the surface check only).
  std::vector<std::unique_ptr<registration::VerificationView>> verifiers;
  /// Keypoints are detected lazily, once (a cached MC-HMM run already knows them).
  std::vector<bool> have_keypoints;
  std::vector<std::shared_ptr<features::MCHMMDescriber>> describers;
};

/** \brief One pair of a method's run. */
struct PairRecord {
  int i = -1, j = -1; ///< target i, source j: T maps j into i
  int candidates = 0, inliers = 0;
  bool converged = false;
  std::string message;
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d t_icp = Eigen::Matrix4d::Identity();
  bool refined = false;
  double seconds = 0.0, cost_seconds = 0.0, ransac_seconds = 0.0, icp_seconds = 0.0;
  /// Ground-truth overlap (max of both directions), -1 without ground truth.
  double overlap = -1.0;
  /// With ground truth: source keypoints with a target keypoint within tau_in at the
  /// true pose (the best any matcher could do), and candidates that are such true
  /// pairs.
  int gt_repeatable = -1, gt_true_candidates = -1;
  pcl::Correspondences candidate_list;
  /// Fraction of the source within the last ICP gate after refinement.
  double icp_overlap = -1.0;
  /// False when ICP found too little contact at the refined pose.
  bool verified = true;
  /// With ICP: the surface check of the refined pose.
  registration::PairVerificationResult verification;
  bool verification_run = false;
};

/** \brief What one method produced. */
struct MultiviewRun {
  std::string method;
  std::vector<PairRecord> records;
  registration::VerifiedViewGraphSolution graph;
  /// reference_from_view per view: after the view graph, and final (after joint ICP).
  std::vector<Eigen::Matrix4d> poses_before, poses;
  std::vector<double> describe_seconds; ///< per view
  int cache_hits = 0;
  double describe_total = 0.0, keypoint_seconds = 0.0, match_total = 0.0,
         icp_pair_total = 0.0, icp_joint_total = 0.0;
  double seconds = 0.0; ///< the method's wall time plus the load time
};

/** \brief A method's figures (against the ground truth when there is one). */
struct MultiviewReport {
  nlohmann::json summary;           ///< summary.json
  nlohmann::json global;            ///< summary["global"]
  nlohmann::json breakdown;         ///< summary["breakdown"]
  std::string pairs_csv;            ///< pairs.csv
  std::vector<mesh::ScanPose> conf; ///< world poses of the reached views (poses.conf)
  /// world_from_view of every view: the ground truth's frame anchored at the first
  /// view (identity anchor without ground truth).
  std::vector<Eigen::Matrix4d> world_poses;
  int reached = 0;
  /// Issue #18's figures: pairs with >= 30% true overlap, those registered within 5
  /// degrees before ICP, wrong poses (> 10 degrees) kept by the graph and in its tree.
  int overlapping_pairs = 0, overlapping_ok = 0, wrong_kept = 0, wrong_in_tree = 0;
  int edges_kept = 0, edges_contradicted = 0, pairs_rejected_by_surface = 0;
  /// Largest per-view errors over the reached views (valid when has_view_errors).
  bool has_view_errors = false;
  double max_rot = 0.0, max_trans = 0.0, max_centroid = 0.0;
};

/** \brief The methods mchmm_register knows: mchmm, fpfh, shot (keypoint descriptors),
 * prerejective (PCL's dense baseline) and open3d (Open3D's pipeline; registerMultiview
 * fails on it in a build without Open3D). */
bool
isMultiviewMethod (const std::string& method);

/** \brief Loads the views and the ground truth, and prepares what every method
 * shares (voxel clouds, d_K, surface-check views, candidate pairs, true overlaps).
 * \return false with `error` on an unreadable or too small view, or ground truth
 * that cannot be read */
bool
loadMultiview (const std::vector<std::string>& paths,
               const MultiviewSettings& settings,
               MultiviewData& data,
               std::string* error = nullptr,
               std::ostream* log = nullptr);

/** \brief Registers the loaded views with `method` (isMultiviewMethod): describe,
 * pairwise registration, view graph, and with settings.icp pairwise and joint ICP.
 * \return false with `error` when a view cannot be described */
bool
registerMultiview (const std::string& method,
                   MultiviewData& data,
                   MultiviewRun& run,
                   std::string* error = nullptr,
                   std::ostream* log = nullptr);

/** \brief The figures of a run: per pair (CSV and JSON), per view, global, timing. */
MultiviewReport
evaluateMultiview (const MultiviewData& data, const MultiviewRun& run);

} // namespace evaluation
} // namespace pcl_mchmm
