// mchmm_register: multi-view rigid registration of partially overlapping scans (paper
// §4.2, issue #6).
//
// Per pair: keypoints + descriptors of both views -> one-to-one assignment -> rigid
// RANSAC -> pose; with --icp, pairwise ICP and the surface check (the refined pose must
// explain the overlap from both scanners); then a view graph weighted by inlier counts
// whose edges must survive the cycle check (issue #18), poses chained along its maximum
// spanning tree, and joint ICP. The logic lives in the library
// (registration/pairwise_registration.h, pair_verification.h, view_graph.h,
// multiview_icp.h); this file loads, describes, evaluates and writes.
#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/io/checked_io.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/neighborhood.h>
#include <pcl_mchmm/mesh/stanford_conf.h>
#include <pcl_mchmm/registration/multiview_icp.h>
#include <pcl_mchmm/registration/pair_verification.h>
#include <pcl_mchmm/registration/pairwise_registration.h>
#include <pcl_mchmm/registration/view_graph.h>

#include <pcl/common/transforms.h>
#include <pcl/console/print.h>
#include <pcl/features/fpfh_omp.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/features/shot_omp.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/registration/sample_consensus_prerejective.h>

#include "app_common.h"

#if PCL_MCHMM_HAVE_VISUALIZATION
#include <pcl/visualization/pcl_visualizer.h>
#endif

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

using namespace pcl_mchmm;
namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

// ------------------------------------------------------------------------------------------------
struct View {
  std::string path, name;
  std::shared_ptr<mesh::TriangleMesh> mesh;
  Cloud::Ptr vertices; ///< all mesh vertices
  Cloud::Ptr dense;    ///< voxel cloud (ICP target, merged cloud)
  Cloud::Ptr sparse;   ///< 2x voxel cloud (ICP source)
  std::vector<int> keypoint_vertices;
  std::vector<Eigen::Vector3d> keypoints;
  std::vector<Eigen::Vector3d> keypoint_normals;
  bool has_gt = false;
  Eigen::Matrix4d gt = Eigen::Matrix4d::Identity(); ///< world_from_view
};

Cloud::Ptr
voxelize (const Cloud::ConstPtr& in, double leaf)
{
  Cloud::Ptr out (new Cloud);
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud (in);
  grid.setLeafSize (leaf, leaf, leaf);
  grid.filter (*out);
  return out;
}

bool
loadView (const std::string& path,
          int stride,
          const Eigen::Vector3d& viewpoint,
          View& view)
{
  view.path = path;
  view.name = fs::path (path).filename().string();
  std::string error;
  pcl::PolygonMesh polygon_mesh;
  io::MeshSource source = io::MeshSource::Surface;
  io::RangeScanSettings range;
  range.viewpoint = viewpoint;
  const std::string ext = fs::path (path).extension().string();
  bool loaded = false;
  if (stride > 1 && (ext == ".ply" || ext == ".pcd")) {
    // Range scans: subsample the scanner grid before meshing (cheaper description, same
    // surface).
    Cloud organized;
    const bool read = ext == ".ply" ? io::loadPLYFileChecked (path, organized)
                                    : io::loadPCDFileChecked (path, organized);
    if (read && organized.height > 1) {
      Cloud sub;
      sub.width = (organized.width + stride - 1) / stride;
      sub.height = (organized.height + stride - 1) / stride;
      for (std::uint32_t r = 0; r < organized.height; r += stride)
        for (std::uint32_t c = 0; c < organized.width; c += stride)
          sub.push_back (organized.at (c, r));
      sub.width = (organized.width + stride - 1) / stride;
      sub.height = (organized.height + stride - 1) / stride;
      sub.is_dense = false;
      if (!io::triangulateOrganizedCloud (sub, polygon_mesh, range, &error)) {
        pcl::console::print_error ("error: %s: %s\n", path.c_str(), error.c_str());
        return false;
      }
      source = io::MeshSource::RangeScan;
      loaded = true;
    }
  }
  // A view given as an unorganized cloud is one scan too: faces towards the scanner.
  io::PointCloudSettings cloud;
  cloud.viewpoint = viewpoint;
  cloud.orient_towards_viewpoint = true;
  std::string note;
  if (!loaded &&
      !io::loadPolygonMesh (path, polygon_mesh, &error, &source, range, cloud, &note)) {
    pcl::console::print_error ("error: %s\n", error.c_str());
    return false;
  }
  if (source == io::MeshSource::PointCloud)
    std::cerr << path << ": " << note << "\n";
  const mesh::MeshBuildSettings build = io::meshBuildSettings (source, range, cloud);
  view.mesh = std::make_shared<mesh::TriangleMesh>();
  if (!io::toTriangleMesh (polygon_mesh, *view.mesh, build, &error) ||
      view.mesh->numVertices() < 10) {
    pcl::console::print_error (
        "error: %s: %s\n", path.c_str(), error.empty() ? "too small" : error.c_str());
    return false;
  }
  view.vertices.reset (new Cloud);
  for (const auto& v : view.mesh->vertices())
    view.vertices->push_back (pcl::PointXYZ (v.x(), v.y(), v.z()));
  return true;
}

/// Keypoint positions and their normals, averaged over `normal_radius` (the RANSAC
/// orientation test compares them across views).
void
setKeypointGeometry (View& view, double normal_radius)
{
  view.keypoints.clear();
  for (int v : view.keypoint_vertices)
    view.keypoints.push_back (view.mesh->vertex (v));
  view.keypoint_normals =
      mesh::smoothedVertexNormals (*view.mesh, view.keypoint_vertices, normal_radius);
}

// ------------------------------------------------------------------------------------------------
// Signature cache: one PCD + a sidecar with the settings key and the keypoint vertices.
std::string
cacheKey (const View& view,
          const std::string& method,
          const features::MCHMMSettings& s,
          int stride)
{
  std::ostringstream key;
  std::error_code ec;
  key << fs::absolute (view.path).string() << '|' << fs::file_size (view.path, ec)
      << '|' << method << '|' << std::setprecision (12) << s.support_radius << '|'
      << s.saliency.diagonal << '|' << s.saliency.max_keypoints << '|'
      << s.saliency.threshold << '|' << s.saliency.nms_radius_ratio << '|'
      << s.saliency.coverage_density << '|' << s.hmm.kmeans_restarts << '|'
      << s.hmm.tolerance << '|' << s.seed << '|' << s.hmm.restarts << '|'
      << s.hmm.max_iterations << '|' << s.hmm.variance_floor_ratio << '|'
      << geodesic::toString (s.observations.rows) << '|' << s.observations.tangent_span
      << '|' << s.smoothing_scale << '|' << s.curvature_radius_ratio << '|'
      << s.curvature.radius_factor << '|' << s.second_curvature_radius_ratio << '|'
      << stride << "|v2";
  return key.str();
}

template <typename FeatureT>
bool
loadCached (const std::string& dir,
            const std::string& key,
            View& view,
            pcl::PointCloud<FeatureT>& out)
{
  if (dir.empty())
    return false;
  const std::string base = dir + "/" + std::to_string (std::hash<std::string>() (key));
  std::ifstream side (base + ".txt");
  std::string stored;
  if (!side || !std::getline (side, stored) || stored != key)
    return false;
  std::vector<int> ids;
  int id;
  while (side >> id)
    ids.push_back (id);
  if (!io::loadPCDFileChecked (base + ".pcd", out) || out.size() != ids.size())
    return false;
  for (int v : ids)
    if (v < 0 || v >= view.mesh->numVertices())
      return false;
  view.keypoint_vertices = ids;
  return true;
}

template <typename FeatureT>
void
saveCached (const std::string& dir,
            const std::string& key,
            const View& view,
            const pcl::PointCloud<FeatureT>& cloud)
{
  if (dir.empty())
    return;
  const std::string base = dir + "/" + std::to_string (std::hash<std::string>() (key));
  std::ostringstream side;
  side << key << "\n";
  for (int v : view.keypoint_vertices)
    side << v << "\n";
  std::string error;
  const bool ok = writeFileAtomically (
      base + ".pcd",
      [&] (const std::string& tmp) {
        return pcl::io::savePCDFileBinary (tmp, cloud) == 0;
      },
      &error);
  if (!ok || !writeTextAtomically (base + ".txt", side.str(), &error))
    pcl::console::print_warn ("warning: cannot write the signature cache: %s\n",
                              error.c_str());
}

// ------------------------------------------------------------------------------------------------
/// Points with the mesh's (consistently oriented) normals: nearest-vertex transfer.
pcl::PointCloud<pcl::Normal>::Ptr
meshNormalsAt (const View& view, const Cloud& points)
{
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud (view.vertices);
  const auto& normals = view.mesh->vertexNormals();
  pcl::PointCloud<pcl::Normal>::Ptr out (new pcl::PointCloud<pcl::Normal>);
  pcl::Indices nn (1);
  std::vector<float> d2 (1);
  for (const auto& p : points) {
    pcl::Normal n;
    if (tree.nearestKSearch (p, 1, nn, d2) == 1)
      n.getNormalVector3fMap() = normals[nn[0]].cast<float>();
    out->push_back (n);
  }
  return out;
}

Cloud::Ptr
keypointCloud (const View& view)
{
  Cloud::Ptr out (new Cloud);
  for (const auto& p : view.keypoints)
    out->push_back (pcl::PointXYZ (p.x(), p.y(), p.z()));
  return out;
}

// ------------------------------------------------------------------------------------------------
struct PairRecord {
  int i = -1, j = -1; ///< target i, source j: T maps j into i
  int candidates = 0, inliers = 0;
  bool converged = false;
  std::string message;
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d t_icp = Eigen::Matrix4d::Identity();
  bool refined = false;
  double seconds = 0.0, cost_seconds = 0.0, ransac_seconds = 0.0, icp_seconds = 0.0;
  double overlap =
      -1.0; ///< ground-truth overlap (max of both directions), -1 without --conf
  /// With ground truth: source keypoints with a target keypoint within tau_in at the
  /// true pose (the best any matcher could do), and candidates that are such true
  /// pairs.
  int gt_repeatable = -1, gt_true_candidates = -1;
  pcl::Correspondences candidate_list;
  double icp_overlap =
      -1.0; ///< fraction of the source within the last ICP gate after refinement
  bool verified =
      true; ///< false when --icp found too little contact at the refined pose
  /// With --icp: the surface check of the refined pose
  /// (registration/pair_verification.h).
  registration::PairVerificationResult verification;
  bool verification_run = false;
};

struct Errors {
  double rot = std::numeric_limits<double>::quiet_NaN();
  double trans = std::numeric_limits<double>::quiet_NaN();
};

Errors
motionError (const Eigen::Matrix4d& est, const Eigen::Matrix4d& truth, double unit_mm)
{
  Errors e;
  e.rot = mesh::rotationErrorDegrees (est.topLeftCorner<3, 3>(),
                                      truth.topLeftCorner<3, 3>());
  e.trans =
      (est.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm() * unit_mm;
  return e;
}

Eigen::Matrix4d
inverseRigid (const Eigen::Matrix4d& t)
{
  return Eigen::Isometry3d (t).inverse().matrix(); // Isometry: R^T, -R^T t
}

nlohmann::json
num (double v)
{
  return std::isfinite (v) ? nlohmann::json (v) : nlohmann::json (nullptr);
}

const unsigned char kPalette[][3] = {{230, 25, 75},
                                     {60, 180, 75},
                                     {0, 130, 200},
                                     {245, 130, 48},
                                     {145, 30, 180},
                                     {70, 200, 200},
                                     {240, 50, 230},
                                     {150, 150, 0},
                                     {128, 0, 0},
                                     {0, 0, 128},
                                     {170, 110, 40},
                                     {0, 128, 128}};

bool
renderScreenshot (const std::string& path,
                  const std::vector<View>& views,
                  const std::vector<Eigen::Matrix4d>& poses,
                  const std::vector<bool>& reached)
{
#if PCL_MCHMM_HAVE_VISUALIZATION
  if (std::getenv ("DISPLAY") == nullptr) {
    pcl::console::print_warn (
        "warning: --screenshot needs a display; run under xvfb-run -a -s \"-screen 0 "
        "1280x1024x24\" (skipped)\n");
    return false;
  }
  pcl::visualization::PCLVisualizer viewer (
      "mchmm_register"); // spinOnce needs the interactor
  viewer.setSize (1024, 768);
  viewer.setBackgroundColor (1.0, 1.0, 1.0);
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (!reached[v])
      continue;
    Cloud::Ptr moved (new Cloud);
    pcl::transformPointCloud (*views[v].dense, *moved, poses[v].cast<float>());
    const auto* c = kPalette[v % 12];
    pcl::visualization::PointCloudColorHandlerCustom<pcl::PointXYZ> colour (
        moved, c[0], c[1], c[2]);
    viewer.addPointCloud<pcl::PointXYZ> (moved, colour, "view" + std::to_string (v));
    viewer.setPointCloudRenderingProperties (
        pcl::visualization::PCL_VISUALIZER_POINT_SIZE, 2, "view" + std::to_string (v));
  }
  viewer.resetCamera();
  viewer.spinOnce (10);
  viewer.saveScreenshot (path);
  return fs::exists (path);
#else
  (void)views, (void)poses, (void)reached;
  pcl::console::print_warn (
      "warning: %s not written: this build has no VTK rendering (PCL visualization)\n",
      path.c_str());
  return false;
#endif
}

} // namespace

// ================================================================================================
int
run (int argc, char** argv)
{
  apps::CommandLine cli (
      "VIEW... -o OUT_DIR [options]",
      "Registers partially overlapping views (meshes .off/.ply/.obj, Stanford "
      "range-scan .ply, organized .pcd)\ninto the frame of the first view: keypoints + "
      "descriptors -> one-to-one assignment -> rigid RANSAC per\npair (with --icp: "
      "ICP and a surface check), poses chained along the maximum spanning tree of\n"
      "the inlier-weighted view graph after dropping edges that close only "
      "inconsistent cycles.\n"
      "Registration's descriptor default is preset v1 (the first wave's); --preset "
      "default for v2.");
  apps::Stopwatch total_watch;
  std::vector<std::string> view_paths;
  std::string out_dir, conf_path, pairs_mode = "all", descriptor_list = "mchmm",
                                  baseline, screenshot, cache_dir;
  bool use_icp = false, no_cache = false;
  double inlier_ratio = 0.25, dummy_quantile = 0.5, voxel_mm = 1.0, unit_mm = 1000.0;
  double normal_lever_ratio = 1.0, min_verified_overlap = 0.05;
  std::string viewpoint_text = "0,0,1000", graph_mode = "verified";
  registration::CycleConsistencySettings cycles;
  double cycle_translation_ratio = 1.0;
  registration::PairVerificationSettings pair_check;
  bool surface_check = true;
  int stride = 1, top_k = 0;
  cli.setPositionals ("VIEW", view_paths, 2, -1);
  cli.add() (
      "out,o",
      apps::optional (out_dir, "DIR"),
      "output folder (required): poses.conf, merged.ply, pairs.csv, summary.json "
      "(one sub-folder per method when several are run)") (
      "conf",
      apps::optional (conf_path, "GT.conf"),
      "ground truth (Stanford .conf): errors per pair and per view") (
      "pairs", apps::bound (pairs_mode, "all|sequential"), "candidate pairs") (
      "descriptor",
      apps::bound (descriptor_list, "LIST"),
      "comma-separated: mchmm, fpfh, shot; FPFH and SHOT run on the same keypoints, "
      "assignment, RANSAC and graph") (
      "baseline",
      apps::optional (baseline, "prerejective"),
      "also run PCL's SampleConsensusPrerejective with FPFH (dense, voxelized)") (
      "icp",
      po::bool_switch (&use_icp),
      "refine every registered pair and then all views jointly by ICP") (
      "inlier-ratio",
      apps::bound (inlier_ratio, "F"),
      "RANSAC inlier threshold tau_in as a fraction of d_K") (
      "normal-lever",
      apps::bound (normal_lever_ratio, "F"),
      "keypoint normals join the final RANSAC least-squares fit, each weighing like a "
      "point pair F d_K from the centroid (0 = points only)") (
      "top-k",
      apps::bound (top_k, "K"),
      "also propose each keypoint's K best targets after the assignment") (
      "dummy-quantile",
      apps::bound (dummy_quantile, "Q"),
      "assignment dummy cost quantile") (
      "min-verified-overlap",
      apps::bound (min_verified_overlap, "F"),
      "with --icp, drop a pair whose refined pose leaves less than F of its source "
      "within the last gate of the target") (
      "viewpoint",
      apps::bound (viewpoint_text, "X,Y,Z"),
      "scanner position in every view's own frame (the Stanford scans and range "
      "images: +z, far; a pinhole camera's frame: 0,0,0); orients the faces and "
      "places the scanner for the surface check") (
      "graph",
      apps::bound (graph_mode, "verified|mst"),
      "verified: drop edges that close only inconsistent 3-/4-cycles, then the "
      "maximum spanning tree; mst: the plain maximum spanning tree") (
      "cycle-rotation",
      apps::bound (cycles.max_rotation_deg, "DEG"),
      "--graph verified: largest rotation of a consistent cycle") (
      "cycle-translation",
      apps::bound (cycle_translation_ratio, "F"),
      "--graph verified: largest displacement of a view's centroid around a "
      "consistent cycle, as a fraction of d_K") (
      "surface-check",
      po::value (&surface_check)->default_value (surface_check)->value_name ("0|1"),
      "with --icp, a refined pair must explain its overlap from both scanners "
      "(on-surface points vs free-space violations); 0 turns it off") (
      "min-consistent-fraction",
      apps::bound (pair_check.min_consistent_fraction, "F"),
      "surface check: on-surface / (on-surface + free-space violations), both "
      "directions") (
      "min-surface-overlap",
      apps::bound (pair_check.min_overlap_fraction, "F"),
      "surface check: fraction of one view's points on the other's surface") (
      "grid-stride",
      apps::bound (stride, "S"),
      "keep every S-th row/column of range scans before meshing") (
      "voxel-mm",
      apps::bound (voxel_mm, "V"),
      "ICP / merged-cloud voxel in mm of the data unit (metres assumed)") (
      "unit-mm",
      apps::bound (unit_mm, "U"),
      "millimetres per data unit (1000: metres)") (
      "screenshot",
      apps::optional (screenshot, "FILE.png"),
      "render the registered views, one colour each (needs VTK + a display, e.g. "
      "xvfb-run)") ("cache",
                    apps::optional (cache_dir, "DIR"),
                    "signature cache (default OUT_DIR/cache)") (
      "no-cache", po::bool_switch (&no_cache), "disable the signature cache");
  // Registration keeps the first wave's descriptor (preset v1) unless --preset or
  // --observations says otherwise. With the v2 default on the 10 bunny scans
  // (--grid-stride 2 --icp): the same 20 of 20 overlapping pairs under 5 deg, but 495
  // instead of 604 true candidate pairs on them and one confident wrong pose
  // (bun090-bun270, 0.07% overlap, 5 inliers, 167 deg; outside the spanning tree). With
  // pdir in place of rslope (the final v2): 572 true candidates, all views within 0.30
  // deg, but again one confident wrong pose (bun045-top2, 10% overlap, 127 deg).
  features::MCHMMSettings dsettings = features::MCHMMSettings::v1();
  apps::addDescriptorOptions (cli, dsettings, apps::registrationDescriptorDefaults);
  hmm::ScoreMatrixSettings score;
  score.prefilter_top_k =
      10; // exact likelihoods for the 10 model-closest targets only: 5x faster
  apps::addScoreOptions (cli, score);
  if (const auto status = cli.parse (argc, argv))
    return *status;
  const int threads = score.num_threads = dsettings.num_threads;
  if (out_dir.empty()) {
    pcl::console::print_error ("error: -o OUT_DIR is required (see --help)\n");
    return 2;
  }
  if (pairs_mode != "all" && pairs_mode != "sequential") {
    pcl::console::print_error ("error: --pairs must be all or sequential\n");
    return 2;
  }
  if (!(inlier_ratio > 0.0) || !(voxel_mm > 0.0) || !(unit_mm > 0.0) || stride < 1) {
    pcl::console::print_error (
        "error: --inlier-ratio, --voxel-mm, --unit-mm and --grid-stride must be > 0\n");
    return 2;
  }
  Eigen::Vector3d viewpoint;
  {
    double x, y, z;
    char rest = 0;
    if (std::sscanf (viewpoint_text.c_str(), "%lf,%lf,%lf%c", &x, &y, &z, &rest) != 3 ||
        !std::isfinite (x) || !std::isfinite (y) || !std::isfinite (z)) {
      pcl::console::print_error ("error: --viewpoint needs X,Y,Z\n");
      return 2;
    }
    viewpoint = Eigen::Vector3d (x, y, z);
  }
  if (graph_mode != "verified" && graph_mode != "mst") {
    pcl::console::print_error ("error: --graph must be verified or mst\n");
    return 2;
  }
  if (!(cycles.max_rotation_deg > 0.0) || !(cycle_translation_ratio > 0.0) ||
      !std::isfinite (cycles.max_rotation_deg) ||
      !std::isfinite (cycle_translation_ratio)) {
    pcl::console::print_error (
        "error: --cycle-rotation and --cycle-translation must be finite and > 0\n");
    return 2;
  }
  if (!(pair_check.min_consistent_fraction >= 0.0) ||
      !(pair_check.min_consistent_fraction <= 1.0) ||
      !(pair_check.min_overlap_fraction >= 0.0) ||
      !(pair_check.min_overlap_fraction <= 1.0)) {
    pcl::console::print_error ("error: --min-consistent-fraction and "
                               "--min-surface-overlap must be in [0, 1]\n");
    return 2;
  }
  if (!(normal_lever_ratio >= 0.0) || !std::isfinite (normal_lever_ratio)) {
    pcl::console::print_error ("error: --normal-lever must be finite and >= 0\n");
    return 2;
  }
  std::vector<std::string> methods;
  {
    std::stringstream ss (descriptor_list);
    std::string m;
    while (std::getline (ss, m, ','))
      if (!m.empty()) {
        if (m != "mchmm" && m != "fpfh" && m != "shot") {
          pcl::console::print_error (
              "error: unknown --descriptor '%s' (mchmm, fpfh, shot)\n", m.c_str());
          return 2;
        }
        methods.push_back (m);
      }
  }
  if (!baseline.empty()) {
    if (baseline != "prerejective") {
      pcl::console::print_error ("error: unknown --baseline '%s' (prerejective)\n",
                                 baseline.c_str());
      return 2;
    }
    methods.push_back ("prerejective");
  }
  if (methods.empty()) {
    pcl::console::print_error ("error: nothing to run\n");
    return 2;
  }
  std::error_code ec;
  fs::create_directories (out_dir, ec);
  if (cache_dir.empty())
    cache_dir = out_dir + "/cache";
  if (no_cache)
    cache_dir.clear();
  else
    fs::create_directories (cache_dir, ec);

  // --- load
  // ---------------------------------------------------------------------------------------
  apps::Stopwatch load_watch;
  const int n = static_cast<int> (view_paths.size());
  std::vector<View> views (n);
  for (int v = 0; v < n; ++v)
    if (!loadView (view_paths[v], stride, viewpoint, views[v]))
      return 1;
  const double leaf = voxel_mm / unit_mm;
  for (auto& view : views) {
    view.dense = voxelize (view.vertices, leaf);
    view.sparse = voxelize (view.vertices, 2.0 * leaf);
  }
  const double diagonal =
      mesh::boundingBoxDiagonal (*views[0].mesh, dsettings.support_box);
  if (!(dsettings.support_radius > 0.0))
    dsettings.support_radius = dsettings.support_ratio * diagonal;
  dsettings.saliency.diagonal =
      diagonal; // one detector scale for every view (rigid invariance)
  const double d_k = dsettings.support_radius;
  // Keypoint normals are averaged over half the RANSAC tolerance: single vertex normals
  // of a range scan are too noisy, and wider balls pick up the curvature around
  // keypoints that sit up to tau_in apart in two views (radius tau_in / 2 gave the
  // bunny pairs 1.08 deg mean rotation error before ICP, tau_in 1.25, 2 tau_in 1.43).
  const double normal_radius = 0.5 * inlier_ratio * d_k;
  // Cycle check: a view's centroid is the anchor whose displacement around a cycle is
  // measured (the origin of a scanner frame can lie far from the data, where a small
  // rotation error would look like a large translation).
  cycles.max_translation = cycle_translation_ratio * d_k;
  std::vector<Eigen::Vector3d> view_centers;
  for (const auto& view : views) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : *view.dense)
      c += p.getVector3fMap().cast<double>();
    view_centers.push_back (c / std::max<std::size_t> (1, view.dense->size()));
  }
  std::vector<std::unique_ptr<registration::VerificationView>> verifiers;
  if (use_icp && surface_check)
    for (const auto& view : views) {
      verifiers.push_back (std::make_unique<registration::VerificationView>());
      std::string error;
      if (!verifiers.back()->setView (view.mesh, viewpoint, pair_check, &error)) {
        pcl::console::print_error ("error: %s: %s\n", view.name.c_str(), error.c_str());
        return 1;
      }
    }
  const double load_seconds = load_watch.seconds();
  std::cerr << "loaded " << n << " views in " << load_seconds << " s; d_K = " << d_k
            << " (first view diagonal " << diagonal << ")\n";

  // --- ground truth
  // -------------------------------------------------------------------------------
  bool have_gt = false;
  if (!conf_path.empty()) {
    std::vector<mesh::ScanPose> poses;
    std::string error;
    if (!mesh::readStanfordConf (conf_path, poses, &error)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return 1;
    }
    have_gt = true;
    for (auto& view : views) {
      for (const auto& p : poses)
        if (fs::path (p.file).filename().string() == view.name) {
          view.gt = p.scan_to_world.matrix();
          view.has_gt = true;
        }
      if (!view.has_gt) {
        pcl::console::print_warn (
            "warning: %s has no pose in %s\n", view.name.c_str(), conf_path.c_str());
        have_gt = false;
      }
    }
  }

  // --- candidate pairs
  // ----------------------------------------------------------------------------
  std::vector<std::pair<int, int>> pair_list;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (pairs_mode == "all" || j == i + 1)
        pair_list.emplace_back (i, j);
  std::vector<double> gt_overlap (pair_list.size(), -1.0);
  if (have_gt)
    for (std::size_t p = 0; p < pair_list.size(); ++p) {
      const auto [i, j] = pair_list[p];
      const Eigen::Matrix4d j_from_i = inverseRigid (views[j].gt) * views[i].gt;
      const double a = registration::overlapFraction (
          views[i].dense, views[j].vertices, j_from_i, 1.0 / unit_mm);
      const double b = registration::overlapFraction (
          views[j].dense, views[i].vertices, inverseRigid (j_from_i), 1.0 / unit_mm);
      gt_overlap[p] = std::max (a, b);
    }

  // --- keypoints (shared by mchmm, fpfh and shot)
  // -------------------------------------------------- Detected lazily: a cached MC-HMM
  // run already knows them.
  std::vector<bool> have_keypoints (n, false);
  std::vector<std::shared_ptr<features::MCHMMDescriber>> describers (n);
  double keypoint_seconds = 0.0;
  auto ensureKeypoints = [&] (int v) -> bool {
    if (have_keypoints[v])
      return true;
    apps::Stopwatch w;
    describers[v] = std::make_shared<features::MCHMMDescriber> (dsettings);
    std::string error;
    if (!describers[v]->setMesh (views[v].mesh, &error)) {
      pcl::console::print_error (
          "error: %s: %s\n", views[v].name.c_str(), error.c_str());
      return false;
    }
    views[v].keypoint_vertices = describers[v]->saliency().keypoints;
    {
      const auto& sal = describers[v]->saliency();
      std::cerr << "  " << views[v].name << ": " << sal.keypoints.size()
                << " keypoints (" << sal.num_coverage << " for coverage), surface "
                << sal.eligible_area / (d_k * d_k) << " d_K^2 away from borders\n";
    }
    setKeypointGeometry (views[v], normal_radius);
    have_keypoints[v] = true;
    keypoint_seconds += w.seconds();
    return true;
  };

  nlohmann::json comparison = nlohmann::json::array();
  int most_reached = 0; // views reached by the best method
  for (const std::string& method : methods) {
    std::cerr << "=== " << method << " ===\n";
    const std::string dir = methods.size() == 1 ? out_dir : out_dir + "/" + method;
    fs::create_directories (dir, ec);
    apps::Stopwatch method_watch;
    keypoint_seconds = 0.0;

    // --- describe every view once
    // -----------------------------------------------------------------
    std::vector<pcl::PointCloud<MCHMMSignature>::Ptr> mchmm (n);
    std::vector<pcl::PointCloud<pcl::FPFHSignature33>::Ptr> fpfh (n);
    std::vector<pcl::PointCloud<pcl::SHOT352>::Ptr> shot (n);
    std::vector<pcl::PointCloud<pcl::PointNormal>::Ptr> dense_pn (n);
    std::vector<double> describe_seconds (n, 0.0);
    int cache_hits = 0;
    for (int v = 0; v < n; ++v) {
      apps::Stopwatch w;
      View& view = views[v];
      if (method == "mchmm") {
        mchmm[v].reset (new pcl::PointCloud<MCHMMSignature>);
        const std::string key = cacheKey (view, method, dsettings, stride);
        if (loadCached (cache_dir, key, view, *mchmm[v])) {
          setKeypointGeometry (view, normal_radius);
          have_keypoints[v] = true;
          ++cache_hits;
        }
        else {
          if (!ensureKeypoints (v))
            return 1;
          std::vector<features::KeypointDescription> descriptions;
          describers[v]->describe (view.keypoint_vertices, descriptions);
          for (const auto& d : descriptions) {
            MCHMMSignature s;
            if (!d.valid || !toSignature (d.model, d.observations, s))
              setInvalid (s);
            mchmm[v]->push_back (s);
          }
          saveCached (cache_dir, key, view, *mchmm[v]);
        }
      }
      else if (method == "fpfh" || method == "shot") {
        if (!ensureKeypoints (v))
          return 1;
        auto normals = meshNormalsAt (view, *view.dense);
        auto keypoints = keypointCloud (view);
        if (method == "fpfh") {
          pcl::FPFHEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> est;
          est.setNumberOfThreads (threads);
          est.setInputCloud (keypoints);
          est.setSearchSurface (view.dense);
          est.setInputNormals (normals);
          est.setRadiusSearch (d_k);
          fpfh[v].reset (new pcl::PointCloud<pcl::FPFHSignature33>);
          est.compute (*fpfh[v]);
        }
        else {
          pcl::SHOTEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::SHOT352> est;
          est.setNumberOfThreads (threads);
          est.setInputCloud (keypoints);
          est.setSearchSurface (view.dense);
          est.setInputNormals (normals);
          est.setRadiusSearch (d_k);
          shot[v].reset (new pcl::PointCloud<pcl::SHOT352>);
          est.compute (*shot[v]);
        }
      }
      else { // prerejective: dense FPFH on a 3-voxel grid, every point a feature
        const Cloud::Ptr coarse = voxelize (view.vertices, 3.0 * leaf);
        auto normals = meshNormalsAt (view, *coarse);
        dense_pn[v].reset (new pcl::PointCloud<pcl::PointNormal>);
        pcl::concatenateFields (*coarse, *normals, *dense_pn[v]);
        pcl::FPFHEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> est;
        est.setNumberOfThreads (threads);
        est.setInputCloud (coarse);
        est.setInputNormals (normals);
        est.setRadiusSearch (d_k);
        fpfh[v].reset (new pcl::PointCloud<pcl::FPFHSignature33>);
        est.compute (*fpfh[v]);
      }
      describe_seconds[v] = w.seconds();
      std::cerr << "  " << view.name << ": "
                << (method == "prerejective" ? fpfh[v]->size() : view.keypoints.size())
                << " " << (method == "prerejective" ? "points" : "keypoints") << ", "
                << describe_seconds[v] << " s\n";
    }
    const double describe_total = method_watch.seconds();

    // --- pairwise registration
    // ---------------------------------------------------------------------
    registration::PairwiseRegistrationSettings psettings;
    psettings.score = score;
    psettings.score.num_threads = 1; // parallel over pairs instead
    psettings.assignment.dummy_quantile = dummy_quantile;
    psettings.ransac.inlier_threshold = inlier_ratio * d_k;
    psettings.ransac.normal_lever = normal_lever_ratio * d_k;
    psettings.top_k = top_k;
    std::vector<PairRecord> records (pair_list.size());
    apps::Stopwatch match_watch;
#pragma omp parallel for schedule(dynamic) num_threads(threads)
    for (int p = 0; p < static_cast<int> (pair_list.size()); ++p) {
      apps::Stopwatch w;
      PairRecord& rec = records[p];
      rec.i = pair_list[p].first;
      rec.j = pair_list[p].second;
      rec.overlap = gt_overlap[p];
      const View& target = views[rec.i];
      const View& source = views[rec.j];
      if (method == "prerejective") {
        pcl::SampleConsensusPrerejective<pcl::PointNormal,
                                         pcl::PointNormal,
                                         pcl::FPFHSignature33>
            align;
        align.setInputSource (dense_pn[rec.j]);
        align.setSourceFeatures (fpfh[rec.j]);
        align.setInputTarget (dense_pn[rec.i]);
        align.setTargetFeatures (fpfh[rec.i]);
        align.setMaximumIterations (20000);
        align.setNumberOfSamples (3);
        align.setCorrespondenceRandomness (5);
        align.setSimilarityThreshold (0.9f);
        align.setMaxCorrespondenceDistance (2.5 * 3.0 * leaf);
        align.setInlierFraction (0.25f);
        pcl::PointCloud<pcl::PointNormal> aligned;
        std::srand (
            static_cast<unsigned> (p + 1)); // PCL samples with rand(): fixed per pair
        align.align (aligned);
        rec.candidates = static_cast<int> (fpfh[rec.j]->size());
        rec.converged = align.hasConverged();
        rec.inliers = rec.converged ? static_cast<int> (align.getInliers().size()) : 0;
        rec.t = Eigen::Matrix4d::Identity();
        if (rec.converged)
          rec.t = align.getFinalTransformation().cast<double>();
        if (!rec.converged)
          rec.message = "SampleConsensusPrerejective did not converge";
        rec.ransac_seconds = w.seconds();
      }
      else {
        registration::PairwiseRegistrationResult result;
        apps::Stopwatch cost_watch;
        Eigen::MatrixXd cost;
        if (method == "mchmm") {
          registration::registerSignaturesMCHMM (mchmm[rec.j],
                                                 source.keypoints,
                                                 mchmm[rec.i],
                                                 target.keypoints,
                                                 psettings,
                                                 result,
                                                 &rec.cost_seconds,
                                                 source.keypoint_normals,
                                                 target.keypoint_normals);
        }
        else {
          cost = method == "fpfh"
                     ? registration::l2CostMatrix (*fpfh[rec.j], *fpfh[rec.i])
                     : registration::l2CostMatrix (*shot[rec.j], *shot[rec.i]);
          rec.cost_seconds = cost_watch.seconds();
          registration::registerKeypointsByCost (cost,
                                                 source.keypoints,
                                                 target.keypoints,
                                                 psettings,
                                                 result,
                                                 source.keypoint_normals,
                                                 target.keypoint_normals);
        }
        rec.ransac_seconds = cost_watch.seconds() - rec.cost_seconds;
        rec.candidates = static_cast<int> (result.candidates.size());
        rec.converged = result.converged;
        rec.inliers = static_cast<int> (result.inliers.size());
        rec.t = result.transformation;
        rec.message = result.message;
        rec.candidate_list = result.candidates;
      }
      if (have_gt && method != "prerejective") {
        const Eigen::Matrix4d truth = inverseRigid (target.gt) * source.gt;
        const double tau2 = std::pow (psettings.ransac.inlier_threshold, 2);
        auto moved = [&] (int k) {
          return Eigen::Vector3d (truth.topLeftCorner<3, 3>() * source.keypoints[k] +
                                  truth.topRightCorner<3, 1>());
        };
        rec.gt_repeatable = 0;
        for (std::size_t k = 0; k < source.keypoints.size(); ++k)
          for (const auto& q : target.keypoints)
            if ((moved (k) - q).squaredNorm() < tau2) {
              ++rec.gt_repeatable;
              break;
            }
        rec.gt_true_candidates = 0;
        for (const auto& c : rec.candidate_list)
          rec.gt_true_candidates +=
              (moved (c.index_query) - target.keypoints[c.index_match]).squaredNorm() <
              tau2;
      }
      rec.seconds = w.seconds();
    }
    const double match_total = match_watch.seconds();

    // --- view graph
    // -------------------------------------------------------------------------------
    auto chain = [&] (bool refined, registration::VerifiedViewGraphSolution& solution) {
      std::vector<registration::ViewGraphEdge> edges;
      for (const auto& rec : records) {
        registration::ViewGraphEdge e;
        e.source = rec.j;
        e.target = rec.i;
        e.weight = rec.converged && (!refined || rec.verified) ? rec.inliers : 0.0;
        e.target_from_source = refined && rec.refined ? rec.t_icp : rec.t;
        edges.push_back (e);
      }
      std::string error;
      bool ok;
      if (graph_mode == "mst") {
        ok = registration::chainMaximumSpanningTree (n, edges, 0, solution, &error);
        solution.status.assign (edges.size(), registration::EdgeStatus::Unverified);
      }
      else
        ok = registration::chainVerifiedSpanningTree (
            n, edges, 0, cycles, solution, view_centers, &error);
      if (!ok)
        pcl::console::print_error ("error: %s\n", error.c_str());
    };
    registration::VerifiedViewGraphSolution graph;
    chain (false, graph);
    std::vector<Eigen::Matrix4d> poses_before = graph.poses;

    // --- ICP
    // --------------------------------------------------------------------------------------
    double icp_pair_total = 0.0, icp_joint_total = 0.0;
    std::vector<Eigen::Matrix4d> poses = graph.poses;
    if (use_icp) {
      registration::ICPRefinementSettings icp;
      icp.gates = {8.0 / unit_mm, 4.0 / unit_mm, 2.0 / unit_mm, 1.0 / unit_mm};
      apps::Stopwatch pw;
#pragma omp parallel for schedule(dynamic) num_threads(threads)
      for (int p = 0; p < static_cast<int> (records.size()); ++p) {
        PairRecord& rec = records[p];
        if (!rec.converged)
          continue;
        apps::Stopwatch w;
        rec.refined = registration::refinePairICP (views[rec.j].sparse,
                                                   views[rec.i].dense,
                                                   rec.t,
                                                   icp,
                                                   rec.t_icp,
                                                   &rec.icp_overlap);
        if (!rec.refined)
          rec.t_icp = rec.t;
        // Geometric verification: a wrong RANSAC pose leaves (almost) no surface in
        // contact after ICP.
        rec.verified = rec.refined && rec.icp_overlap >= min_verified_overlap;
        // Surface check: the refined pose must explain the overlap from both
        // scanners (no chance consensus of a handful of keypoints survives it).
        if (rec.verified && surface_check) {
          rec.verification = registration::verifyPair (
              *verifiers[rec.i], *verifiers[rec.j], rec.t_icp, pair_check);
          rec.verification_run = true;
          rec.verified = rec.verification.accepted;
        }
        rec.icp_seconds = w.seconds();
      }
      icp_pair_total = pw.seconds();
      apps::Stopwatch jw;
      chain (true, graph);
      poses = graph.poses;
      registration::ICPRefinementSettings joint = icp;
      joint.gates = {2.0 / unit_mm, 1.0 / unit_mm};
      std::vector<Cloud::ConstPtr> sources, targets;
      for (const auto& view : views) {
        sources.push_back (view.sparse);
        targets.push_back (view.dense);
      }
      std::string error;
      registration::refineJointICP (
          sources, targets, graph.reached, 0, joint, poses, &error);
      icp_joint_total = jw.seconds();
    }
    const double method_seconds = method_watch.seconds() + load_seconds;

    // --- evaluation and output
    // --------------------------------------------------------------------
    nlohmann::json jpairs = nlohmann::json::array();
    std::ostringstream csv;
    csv << "pair,target,source,gt_overlap,gt_repeatable_keypoints,gt_true_candidates,"
           "candidates,inliers,converged,in_tree,rot_err_deg,trans_err_mm,"
           "rot_err_icp_deg,trans_err_icp_mm,rot_err_global_deg,trans_err_global_mm,"
           "seconds,icp_seconds,message\n";
    std::vector<bool> in_tree (records.size(), false);
    for (int e : graph.tree_edges)
      in_tree[e] = true;
    // Acceptance figures of issue #18: pairs with >= 30% true overlap registered within
    // 5 degrees before ICP, and wrong poses (> 10 degrees) that the final graph kept
    // (a usable edge not dropped by the surface or cycle checks) or chained (tree).
    int overlapping_pairs = 0, overlapping_ok = 0, wrong_kept = 0, wrong_in_tree = 0,
        edges_kept = 0, edges_contradicted = 0, pairs_rejected_by_surface = 0;
    const bool refined_graph = use_icp;
    for (std::size_t p = 0; p < records.size(); ++p) {
      const auto& rec = records[p];
      Errors before, after, global;
      const auto status = p < graph.status.size() ? graph.status[p]
                                                  : registration::EdgeStatus::Unusable;
      const bool kept = status == registration::EdgeStatus::Verified ||
                        status == registration::EdgeStatus::Unverified;
      edges_kept += kept;
      edges_contradicted += status == registration::EdgeStatus::Contradicted;
      pairs_rejected_by_surface += rec.verification_run && !rec.verification.accepted;
      if (have_gt) {
        const Eigen::Matrix4d truth = inverseRigid (views[rec.i].gt) * views[rec.j].gt;
        if (rec.converged)
          before = motionError (rec.t, truth, unit_mm);
        if (rec.refined)
          after = motionError (rec.t_icp, truth, unit_mm);
        if (graph.reached[rec.i] && graph.reached[rec.j])
          global =
              motionError (inverseRigid (poses[rec.i]) * poses[rec.j], truth, unit_mm);
        if (rec.overlap >= 0.3) {
          ++overlapping_pairs;
          overlapping_ok += rec.converged && before.rot < 5.0;
        }
        const Errors used = refined_graph && rec.refined ? after : before;
        if (kept && used.rot > 10.0) {
          ++wrong_kept;
          wrong_in_tree += in_tree[p];
        }
      }
      const std::string name = views[rec.i].name + "-" + views[rec.j].name;
      csv << name << ',' << views[rec.i].name << ',' << views[rec.j].name << ','
          << rec.overlap << ',' << rec.gt_repeatable << ',' << rec.gt_true_candidates
          << ',' << rec.candidates << ',' << rec.inliers << ',' << rec.converged << ','
          << in_tree[p] << ',' << before.rot << ',' << before.trans << ',' << after.rot
          << ',' << after.trans << ',' << global.rot << ',' << global.trans << ','
          << rec.seconds << ',' << rec.icp_seconds << ",\"" << rec.message << "\"\n";
      jpairs.push_back (
          {{"pair", name},
           {"gt_overlap", num (rec.overlap)},
           {"candidates", rec.candidates},
           {"gt_repeatable_keypoints", rec.gt_repeatable},
           {"gt_true_candidates", rec.gt_true_candidates},
           {"inliers", rec.inliers},
           {"converged", rec.converged},
           {"in_tree", static_cast<bool> (in_tree[p])},
           {"rot_err_deg", num (before.rot)},
           {"trans_err_mm", num (before.trans)},
           {"rot_err_icp_deg", num (after.rot)},
           {"trans_err_icp_mm", num (after.trans)},
           {"rot_err_global_deg", num (global.rot)},
           {"trans_err_global_mm", num (global.trans)},
           {"seconds", rec.seconds},
           {"cost_seconds", rec.cost_seconds},
           {"icp_seconds", rec.icp_seconds},
           {"icp_overlap", num (rec.icp_overlap)},
           {"verified", rec.verified},
           {"edge_status",
            status == registration::EdgeStatus::Verified       ? "verified"
            : status == registration::EdgeStatus::Unverified   ? "unverified"
            : status == registration::EdgeStatus::Contradicted ? "contradicted"
                                                               : "unusable"},
           {"consistent_cycles",
            p < graph.consistent_cycles.size() ? graph.consistent_cycles[p] : 0},
           {"inconsistent_cycles",
            p < graph.inconsistent_cycles.size() ? graph.inconsistent_cycles[p] : 0},
           {"surface_consistent_fraction",
            rec.verification_run ? num (rec.verification.consistent_fraction)
                                 : nlohmann::json (nullptr)},
           {"surface_overlap_fraction",
            rec.verification_run ? num (rec.verification.overlap_fraction)
                                 : nlohmann::json (nullptr)},
           {"message", rec.message}});
    }
    // Per view, in the ground truth's frame anchored at the first view.
    nlohmann::json jviews = nlohmann::json::array();
    std::vector<double> rot_errs;
    double max_rot = 0.0, max_trans = 0.0, max_centroid = 0.0;
    int reached = 0;
    std::vector<mesh::ScanPose> conf_out;
    for (int v = 0; v < n; ++v) {
      const Eigen::Matrix4d world =
          (have_gt ? views[0].gt : Eigen::Matrix4d::Identity()) * poses[v];
      const Eigen::Matrix4d world_before =
          (have_gt ? views[0].gt : Eigen::Matrix4d::Identity()) * poses_before[v];
      nlohmann::json jv = {
          {"view", views[v].name},
          {"reached", static_cast<bool> (graph.reached[v])},
          {"parent", graph.parent[v] >= 0 ? views[graph.parent[v]].name : ""},
          {"keypoints", views[v].keypoints.size()}};
      if (graph.reached[v]) {
        ++reached;
        mesh::ScanPose sp;
        sp.file = views[v].name;
        sp.scan_to_world = Eigen::Isometry3d (world);
        conf_out.push_back (sp);
        if (have_gt) {
          const Errors e = motionError (world, views[v].gt, unit_mm);
          const Errors eb = motionError (world_before, views[v].gt, unit_mm);
          jv["rot_err_deg"] = num (e.rot);
          jv["trans_err_mm"] = num (e.trans);
          // The translation error depends on where the scanner frame's origin is (the
          // bunny's scans sit 0.13 m from it, a synthetic camera 1 m): the error of the
          // view's centroid is what the data sees.
          const Eigen::Vector4d c = view_centers[v].homogeneous();
          const double centroid =
              (world * c - views[v].gt * c).head<3>().norm() * unit_mm;
          jv["centroid_err_mm"] = num (centroid);
          max_centroid = std::max (max_centroid, centroid);
          jv["rot_err_before_icp_deg"] = num (eb.rot);
          jv["trans_err_before_icp_mm"] = num (eb.trans);
          rot_errs.push_back (e.rot);
          max_rot = std::max (max_rot, e.rot);
          max_trans = std::max (max_trans, e.trans);
        }
      }
      jviews.push_back (jv);
    }
    nlohmann::json global = {
        {"reached_views", reached},
        {"edges_kept", edges_kept},
        {"edges_contradicted", edges_contradicted},
        {"pairs_rejected_by_surface_check", pairs_rejected_by_surface},
        {"agreeing_loop_closures", graph.agreeing_loop_closures},
        {"disagreeing_loop_closures", graph.disagreeing_loop_closures}};
    if (have_gt) {
      global["overlapping_pairs"] = overlapping_pairs;
      global["overlapping_pairs_within_5deg"] = overlapping_ok;
      global["wrong_edges_kept"] = wrong_kept;
      global["wrong_edges_in_tree"] = wrong_in_tree;
    }
    if (have_gt && !rot_errs.empty()) {
      std::sort (rot_errs.begin(), rot_errs.end());
      const std::size_t m = rot_errs.size();
      const double median =
          m % 2 ? rot_errs[m / 2] : 0.5 * (rot_errs[m / 2 - 1] + rot_errs[m / 2]);
      global["max_rot_err_deg"] =
          reached == n ? num (max_rot) : nlohmann::json (nullptr);
      global["median_rot_err_deg"] = num (median);
      global["max_trans_err_mm"] =
          reached == n ? num (max_trans) : nlohmann::json (nullptr);
      global["max_rot_err_reached_deg"] = num (max_rot);
      global["max_trans_err_reached_mm"] = num (max_trans);
      global["max_centroid_err_mm"] =
          reached == n ? num (max_centroid) : nlohmann::json (nullptr);
    }
    double describe_cpu_like = 0.0;
    for (double s : describe_seconds)
      describe_cpu_like += s;
    nlohmann::json breakdown = {{"load", load_seconds},
                                {"describe", describe_total},
                                {"keypoint_detection_in_describe", keypoint_seconds},
                                {"signature_cache_hits", cache_hits},
                                {"match_and_ransac", match_total},
                                {"icp_pairs", icp_pair_total},
                                {"icp_joint", icp_joint_total}};
    double cost_sum = 0.0, ransac_sum = 0.0;
    for (const auto& rec : records) {
      cost_sum += rec.cost_seconds;
      ransac_sum += rec.ransac_seconds;
    }
    breakdown["cost_matrix_thread_seconds"] = cost_sum;
    breakdown["assignment_ransac_thread_seconds"] = ransac_sum;
    nlohmann::json summary = {{"views", n},
                              {"method", method},
                              {"d_K", d_k},
                              {"inlier_threshold", inlier_ratio * d_k},
                              {"normal_lever", normal_lever_ratio * d_k},
                              {"icp", use_icp},
                              {"pairs", jpairs},
                              {"per_view", jviews},
                              {"global", global},
                              {"breakdown", breakdown},
                              {"seconds", method_seconds}};
    std::string error;
    if (!apps::writeJson (dir + "/summary.json", summary) ||
        !writeTextAtomically (dir + "/pairs.csv", csv.str(), &error)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return 1;
    }
    if (!mesh::writeStanfordConf (dir + "/poses.conf", conf_out, &error))
      pcl::console::print_error ("error: %s\n", error.c_str());
    pcl::PointCloud<pcl::PointXYZRGB> merged;
    for (int v = 0; v < n; ++v) {
      if (!graph.reached[v])
        continue;
      Cloud moved;
      const Eigen::Matrix4d world =
          (have_gt ? views[0].gt : Eigen::Matrix4d::Identity()) * poses[v];
      pcl::transformPointCloud (*views[v].dense, moved, world.cast<float>());
      for (const auto& p : moved) {
        pcl::PointXYZRGB q (
            kPalette[v % 12][0], kPalette[v % 12][1], kPalette[v % 12][2]);
        q.x = p.x, q.y = p.y, q.z = p.z;
        merged.push_back (q);
      }
    }
    writeFileAtomically (
        dir + "/merged.ply",
        [&] (const std::string& tmp) {
          return pcl::io::savePLYFileBinary (tmp, merged) == 0;
        },
        &error);
    if (!screenshot.empty()) {
      const std::string shot_path =
          methods.size() == 1
              ? screenshot
              : (fs::path (dir) / fs::path (screenshot).filename()).string();
      std::vector<Eigen::Matrix4d> world_poses;
      for (int v = 0; v < n; ++v)
        world_poses.push_back ((have_gt ? views[0].gt : Eigen::Matrix4d::Identity()) *
                               poses[v]);
      if (renderScreenshot (shot_path, views, world_poses, graph.reached))
        std::cerr << "  screenshot " << shot_path << "\n";
    }
    std::cerr << "  " << method << ": " << reached << "/" << n << " views reached";
    if (have_gt)
      std::cerr << ", overlapping pairs < 5 deg " << overlapping_ok << "/"
                << overlapping_pairs << ", wrong edges kept " << wrong_kept
                << " (in tree " << wrong_in_tree << ")";
    std::cerr << ", edges contradicted " << edges_contradicted
              << ", rejected by surface check " << pairs_rejected_by_surface;
    if (have_gt && !rot_errs.empty())
      std::cerr << ", max rot " << max_rot << " deg, max trans " << max_trans
                << " mm (at the view centroids " << max_centroid << " mm)";
    std::cerr << "; " << method_seconds << " s (load " << load_seconds << ", describe "
              << describe_total << ", match+RANSAC " << match_total << ", ICP pairs "
              << icp_pair_total << ", ICP joint " << icp_joint_total << ")\n";
    most_reached = std::max (most_reached, reached);
    comparison.push_back ({{"method", method},
                           {"global", global},
                           {"breakdown", breakdown},
                           {"seconds", method_seconds}});
  }
  if (methods.size() > 1)
    apps::writeJson (
        out_dir + "/comparison.json",
        {{"views", n}, {"methods", comparison}, {"seconds", total_watch.seconds()}});
  if (most_reached < 2) {
    pcl::console::print_error ("error: no pair of views could be registered\n");
    return 1;
  }
  return 0;
}

int
main (int argc, char** argv)
{
  return apps::guardedMain (argc, argv, run);
}
