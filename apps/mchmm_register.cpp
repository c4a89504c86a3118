// mchmm_register: multi-view rigid registration of partially overlapping scans (paper
// §4.2, issue #6).
//
// Per pair: keypoints + descriptors of both views -> one-to-one assignment -> rigid
// RANSAC -> pose; with --icp, pairwise ICP and the surface check (the refined pose must
// explain the overlap from both scanners); then a view graph weighted by inlier counts
// whose edges must survive the cycle check (issue #18), poses chained along its maximum
// spanning tree, and joint ICP. The stages live in the library (registration/), their
// orchestration and evaluation in the evaluation harness
// (evaluation/multiview_registration.h); this file parses the command line, runs it,
// and writes and renders the result.
#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/evaluation/multiview_registration.h>
#include <pcl_mchmm/mesh/stanford_conf.h>

#include <pcl/common/transforms.h>
#include <pcl/console/print.h>
#include <pcl/io/ply_io.h>

#include "app_common.h"

#if PCL_MCHMM_HAVE_VISUALIZATION
#include <pcl/visualization/pcl_visualizer.h>
#endif

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

using namespace pcl_mchmm;
namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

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
                  const std::vector<evaluation::RegistrationView>& views,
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
      "inconsistent cycles.\nWhen the first view is cut off from the others, the "
      "frame is that of the view that reaches the most\n(summary.json names it: "
      "global.reference_view).\n"
      "Registration's descriptor default is preset v1 (the first wave's); --preset "
      "default for v2.");
  apps::Stopwatch total_watch;
  std::vector<std::string> view_paths;
  std::string out_dir, descriptor_list = "mchmm", baseline, screenshot, cache_dir;
  bool no_cache = false;
  std::string viewpoint_text = "0,0,1000";
  evaluation::MultiviewSettings settings;
  cli.setPositionals ("VIEW", view_paths, 2, -1);
  cli.add() (
      "out,o",
      apps::optional (out_dir, "DIR"),
      "output folder (required): poses.conf, merged.ply, pairs.csv, summary.json "
      "(one sub-folder per method when several are run)") (
      "conf",
      apps::optional (settings.conf_path, "GT.conf"),
      "ground truth (Stanford .conf): errors per pair and per view") (
      "pairs", apps::bound (settings.pairs, "all|sequential"), "candidate pairs") (
      "descriptor",
      apps::bound (descriptor_list, "LIST"),
      "comma-separated: mchmm, fpfh, shot; FPFH and SHOT run on the same keypoints, "
      "assignment, RANSAC and graph") (
      "baseline",
      apps::optional (baseline, "LIST"),
      "also run baselines, comma-separated: prerejective (PCL's "
      "SampleConsensusPrerejective with dense FPFH), open3d (Open3D's FPFH + RANSAC + "
      "ICP + pose graph; builds with Open3D only)") (
      "open3d-voxel",
      apps::bound (settings.open3d.voxel_ratio, "F"),
      "open3d baseline: voxel as a fraction of d_K (normals 2, FPFH 5, RANSAC and ICP "
      "1.5 voxels)") (
      "open3d-prune-tree",
      po::bool_switch (&settings.open3d.all_edges_uncertain),
      "open3d baseline: the pose graph may also prune the spanning-tree edges") (
      "icp",
      po::bool_switch (&settings.icp),
      "refine every registered pair and then all views jointly by ICP") (
      "icp-objective",
      apps::bound (settings.icp_objective, "point|plane"),
      "with --icp, the pair ICP minimises point-to-point or point-to-plane (the "
      "target's mesh normals) distances") (
      "inlier-ratio",
      apps::bound (settings.inlier_ratio, "F"),
      "RANSAC inlier threshold tau_in as a fraction of d_K") (
      "normal-lever",
      apps::bound (settings.normal_lever_ratio, "F"),
      "keypoint normals join the final RANSAC least-squares fit, each weighing like a "
      "point pair F d_K from the centroid (0 = points only)") (
      "top-k",
      apps::bound (settings.top_k, "K"),
      "also propose each keypoint's K best targets after the assignment") (
      "dummy-quantile",
      apps::bound (settings.dummy_quantile, "Q"),
      "assignment dummy cost quantile") (
      "min-verified-overlap",
      apps::bound (settings.min_verified_overlap, "F"),
      "with --icp, drop a pair whose refined pose leaves less than F of its source "
      "within the last gate of the target") (
      "viewpoint",
      apps::bound (viewpoint_text, "X,Y,Z"),
      "scanner position in every view's own frame (the Stanford scans and range "
      "images: +z, far; a pinhole camera's frame: 0,0,0); orients the faces and "
      "places the scanner for the surface check") (
      "graph",
      apps::bound (settings.graph, "verified|mst"),
      "verified: drop edges that close only inconsistent 3-/4-cycles, then the "
      "maximum spanning tree; mst: the plain maximum spanning tree") (
      "cycle-rotation",
      apps::bound (settings.cycles.max_rotation_deg, "DEG"),
      "--graph verified: largest rotation of a consistent cycle") (
      "cycle-translation",
      apps::bound (settings.cycle_translation_ratio, "F"),
      "--graph verified: largest displacement of a view's centroid around a "
      "consistent cycle, as a fraction of d_K") (
      "surface-check",
      po::value (&settings.surface_check)
          ->default_value (settings.surface_check)
          ->value_name ("0|1"),
      "with --icp, a refined pair must explain its overlap from both scanners "
      "(on-surface points vs free-space violations); 0 turns it off") (
      "min-consistent-fraction",
      apps::bound (settings.pair_check.min_consistent_fraction, "F"),
      "surface check: on-surface / (on-surface + free-space violations), both "
      "directions") (
      "min-surface-overlap",
      apps::bound (settings.pair_check.min_overlap_fraction, "F"),
      "surface check: fraction of one view's points on the other's surface") (
      "grid-stride",
      apps::bound (settings.grid_stride, "S"),
      "keep every S-th row/column of range scans before meshing") (
      "voxel-mm",
      apps::bound (settings.voxel_mm, "V"),
      "ICP / merged-cloud voxel in mm of the data unit (metres assumed)") (
      "unit-mm",
      apps::bound (settings.unit_mm, "U"),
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
  features::MCHMMSettings& dsettings = settings.descriptor;
  dsettings = features::MCHMMSettings::v1();
  apps::addDescriptorOptions (cli, dsettings, apps::registrationDescriptorDefaults);
  hmm::ScoreMatrixSettings& score = settings.score;
  score.prefilter_top_k =
      10; // exact likelihoods for the 10 model-closest targets only: 5x faster
  apps::addScoreOptions (cli, score);
  if (const auto status = cli.parse (argc, argv))
    return *status;
  score.num_threads = dsettings.num_threads;
  if (out_dir.empty()) {
    pcl::console::print_error ("error: -o OUT_DIR is required (see --help)\n");
    return 2;
  }
  if (settings.pairs != "all" && settings.pairs != "sequential") {
    pcl::console::print_error ("error: --pairs must be all or sequential\n");
    return 2;
  }
  if (!(settings.inlier_ratio > 0.0) || !(settings.voxel_mm > 0.0) ||
      !(settings.unit_mm > 0.0) || settings.grid_stride < 1) {
    pcl::console::print_error (
        "error: --inlier-ratio, --voxel-mm, --unit-mm and --grid-stride must be > 0\n");
    return 2;
  }
  {
    double x, y, z;
    char rest = 0;
    if (std::sscanf (viewpoint_text.c_str(), "%lf,%lf,%lf%c", &x, &y, &z, &rest) != 3 ||
        !std::isfinite (x) || !std::isfinite (y) || !std::isfinite (z)) {
      pcl::console::print_error ("error: --viewpoint needs X,Y,Z\n");
      return 2;
    }
    settings.viewpoint = Eigen::Vector3d (x, y, z);
  }
  if (settings.icp_objective != "point" && settings.icp_objective != "plane") {
    pcl::console::print_error ("error: --icp-objective must be point or plane\n");
    return 2;
  }
  if (settings.graph != "verified" && settings.graph != "mst") {
    pcl::console::print_error ("error: --graph must be verified or mst\n");
    return 2;
  }
  const double cycle_rotation = settings.cycles.max_rotation_deg;
  if (!(cycle_rotation > 0.0) || !(settings.cycle_translation_ratio > 0.0) ||
      !std::isfinite (cycle_rotation) ||
      !std::isfinite (settings.cycle_translation_ratio)) {
    pcl::console::print_error (
        "error: --cycle-rotation and --cycle-translation must be finite and > 0\n");
    return 2;
  }
  const auto& pair_check = settings.pair_check;
  if (!(pair_check.min_consistent_fraction >= 0.0) ||
      !(pair_check.min_consistent_fraction <= 1.0) ||
      !(pair_check.min_overlap_fraction >= 0.0) ||
      !(pair_check.min_overlap_fraction <= 1.0)) {
    pcl::console::print_error ("error: --min-consistent-fraction and "
                               "--min-surface-overlap must be in [0, 1]\n");
    return 2;
  }
  if (!(settings.normal_lever_ratio >= 0.0) ||
      !std::isfinite (settings.normal_lever_ratio)) {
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
  {
    std::stringstream ss (baseline);
    std::string m;
    while (std::getline (ss, m, ','))
      if (!m.empty()) {
        if (m != "prerejective" && m != "open3d") {
          pcl::console::print_error (
              "error: unknown --baseline '%s' (prerejective, open3d)\n", m.c_str());
          return 2;
        }
        methods.push_back (m);
      }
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
  settings.cache_dir = cache_dir;

  evaluation::MultiviewData data;
  {
    std::string error;
    if (!evaluation::loadMultiview (view_paths, settings, data, &error, &std::cerr)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return 1;
    }
  }
  const int n = static_cast<int> (data.views.size());

  nlohmann::json comparison = nlohmann::json::array();
  int most_reached = 0; // views reached by the best method
  for (const std::string& method : methods) {
    std::cerr << "=== " << method << " ===\n";
    const std::string dir = methods.size() == 1 ? out_dir : out_dir + "/" + method;
    fs::create_directories (dir, ec);
    evaluation::MultiviewRun run;
    std::string error;
    if (!evaluation::registerMultiview (method, data, run, &error, &std::cerr)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return 1;
    }
    const evaluation::MultiviewReport r = evaluation::evaluateMultiview (data, run);
    if (!apps::writeJson (dir + "/summary.json", r.summary) ||
        !writeTextAtomically (dir + "/pairs.csv", r.pairs_csv, &error)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return 1;
    }
    if (!mesh::writeStanfordConf (dir + "/poses.conf", r.conf, &error))
      pcl::console::print_error ("error: %s\n", error.c_str());
    pcl::PointCloud<pcl::PointXYZRGB> merged;
    for (int v = 0; v < n; ++v) {
      if (!run.graph.reached[v])
        continue;
      Cloud moved;
      pcl::transformPointCloud (
          *data.views[v].dense, moved, r.world_poses[v].cast<float>());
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
      if (renderScreenshot (shot_path, data.views, r.world_poses, run.graph.reached))
        std::cerr << "  screenshot " << shot_path << "\n";
    }
    std::cerr << "  " << method << ": " << r.reached << "/" << n << " views reached";
    if (data.have_gt)
      std::cerr << ", overlapping pairs < 5 deg " << r.overlapping_ok << "/"
                << r.overlapping_pairs << ", wrong edges kept " << r.wrong_kept
                << " (in tree " << r.wrong_in_tree << ")";
    std::cerr << ", edges contradicted " << r.edges_contradicted
              << ", rejected by surface check " << r.pairs_rejected_by_surface;
    if (r.has_view_errors)
      std::cerr << ", max rot " << r.max_rot << " deg, max trans " << r.max_trans
                << " mm (at the view centroids " << r.max_centroid << " mm)";
    std::cerr << "; " << run.seconds << " s (load " << data.load_seconds
              << ", describe " << run.describe_total << ", match+RANSAC "
              << run.match_total << ", ICP pairs " << run.icp_pair_total
              << ", ICP joint " << run.icp_joint_total << ")\n";
    most_reached = std::max (most_reached, r.reached);
    comparison.push_back ({{"method", method},
                           {"global", r.global},
                           {"breakdown", r.breakdown},
                           {"seconds", run.seconds}});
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
