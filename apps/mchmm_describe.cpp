// mchmm_describe: detects salient keypoints on a mesh and computes their MC-HMM
// signatures.
#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/features/mchmm_estimation.h>
#include <pcl_mchmm/io/checked_io.h>
#include <pcl_mchmm/io/mesh_io.h>

#include <pcl/common/point_tests.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/kdtree/kdtree_flann.h>

#include "app_common.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

using namespace pcl_mchmm;

namespace {

template <typename CloudT>
bool
savePCD (const std::string& path, const CloudT& cloud)
{
  std::string error;
  const bool ok = writeFileAtomically (
      path,
      [&] (const std::string& tmp) {
        return pcl::io::savePCDFileBinary (tmp, cloud) == 0;
      },
      &error);
  if (!ok)
    pcl::console::print_error ("error: %s\n", error.c_str());
  return ok;
}

/// Blue (-1) -> white (0) -> red (+1), the usual shape-index palette (convex red,
/// concave blue).
pcl::PointXYZRGB
colouredPoint (const Eigen::Vector3d& p, double value)
{
  const double v = std::clamp (value, -1.0, 1.0);
  pcl::PointXYZRGB q;
  q.getVector3fMap() = p.cast<float>();
  const auto level = [] (double x) {
    return static_cast<std::uint8_t> (std::lround (255.0 * x));
  };
  q.r = level (v < 0 ? 1.0 + v : 1.0);
  q.g = level (1.0 - std::abs (v));
  q.b = level (v > 0 ? 1.0 - v : 1.0);
  return q;
}

/// The paper's Fig. 2 for one keypoint: neighbourhood by shape index, ring samples by
/// Viterbi state, the state path of every ring and the state means.
bool
writeInspection (features::MCHMMDescriber& describer,
                 int vertex,
                 const MCHMMSignature& signature,
                 const std::string& prefix)
{
  const mesh::TriangleMesh& m = describer.mesh();
  hmm::CircularGaussianHMM model;
  hmm::MultiSequence obs;
  geodesic::KeypointRings rings;
  if (!fromSignature (signature, model, obs) || !describer.rings (vertex, rings)) {
    pcl::console::print_error ("error: cannot rebuild keypoint %d\n", vertex);
    return false;
  }
  // Neighbourhood: faces whose corners all lie within d_K of the keypoint, coloured by
  // shape index.
  const double radius = describer.supportRadius();
  const Eigen::Vector3d& centre = m.vertex (vertex);
  std::vector<int> remap (m.numVertices(), -1);
  pcl::PointCloud<pcl::PointXYZRGB> patch_cloud;
  pcl::PolygonMesh patch;
  // The shape index is computed on demand; this map needs it on the whole ball.
  std::vector<int> ball;
  std::vector<bool> in_ball (m.numVertices(), false);
  for (int v = 0; v < m.numVertices(); ++v)
    if ((m.vertex (v) - centre).norm() <= radius) {
      ball.push_back (v);
      in_ball[v] = true;
    }
  std::string why;
  if (!describer.computeCurvatureAt (ball, &why)) {
    pcl::console::print_error ("error: %s\n", why.c_str());
    return false;
  }
  for (int f = 0; f < m.numFaces(); ++f) {
    const Eigen::Vector3i& tri = m.face (f);
    if (!in_ball[tri[0]] || !in_ball[tri[1]] || !in_ball[tri[2]])
      continue;
    pcl::Vertices poly;
    for (int k = 0; k < 3; ++k) {
      if (remap[tri[k]] < 0) {
        remap[tri[k]] = static_cast<int> (patch_cloud.size());
        patch_cloud.push_back (colouredPoint (
            m.vertex (tri[k]), describer.curvature().shape_index[tri[k]]));
      }
      poly.vertices.push_back (remap[tri[k]]);
    }
    patch.polygons.push_back (poly);
  }
  pcl::toPCLPointCloud2 (patch_cloud, patch.cloud);
  std::string error;
  if (!io::savePolygonMesh (prefix + "_shape_index.ply", patch, &error)) {
    pcl::console::print_error ("error: %s\n", error.c_str());
    return false;
  }
  // Ring samples coloured by their Viterbi state (6 distinct colours), and the state
  // path image.
  static const std::uint8_t palette[6][3] = {{228, 26, 28},
                                             {55, 126, 184},
                                             {77, 175, 74},
                                             {152, 78, 163},
                                             {255, 127, 0},
                                             {166, 166, 40}};
  pcl::PointCloud<pcl::PointXYZRGB> samples;
  std::ostringstream matrix;
  std::size_t ring_index = 0;
  for (const auto& ring : rings.rings) {
    if (!ring.valid || ring_index >= obs.size())
      continue;
    std::vector<int> path;
    model.viterbi (obs[ring_index++], path);
    for (std::size_t t = 0; t < ring.samples.size() && t < path.size(); ++t) {
      pcl::PointXYZRGB q;
      q.getVector3fMap() = ring.samples[t].position.cast<float>();
      q.r = palette[path[t] % 6][0];
      q.g = palette[path[t] % 6][1];
      q.b = palette[path[t] % 6][2];
      samples.push_back (q);
      matrix << path[t] + 1 << (t + 1 < path.size() ? " " : "\n");
    }
  }
  if (!writeFileAtomically (
          prefix + "_viterbi.ply",
          [&] (const std::string& tmp) {
            return pcl::io::savePLYFileBinary (tmp, samples) == 0;
          },
          &error)) {
    pcl::console::print_error ("error: %s\n", error.c_str());
    return false;
  }
  // gnuplot heat map: x = sample (clockwise), y = ring, colour = state.
  const std::string heat =
      "set view map\nset palette defined (1 '#e41a1c', 2 '#377eb8', 3 '#4daf4a', "
      "4 '#984ea3', 5 '#ff7f00', 6 '#a6a628')\nset cbrange [0.5:6.5]\n"
      "set cbtics 1\nset yrange [-0.5:" +
      std::to_string (ring_index - 0.5) +
      "]\n"
      "set xrange [-0.5:149.5]\n";
  if (!apps::plotMatrix (prefix + "_viterbi.png",
                         "Viterbi state path per ring (vertex " +
                             std::to_string (vertex) + ")",
                         "sample along the ring (clockwise)",
                         "ring (inner to outer)",
                         matrix.str(),
                         heat))
    return false;
  // State means per feature.
  std::vector<apps::Curve> curves;
  const char* names[4] = {
      "shape index", "beta / d_K", "saliency / mean", "normal displacement"};
  for (int d = 0; d < 4; ++d) {
    apps::Curve c;
    c.name = names[d];
    for (int j = 0; j < model.numStates(); ++j) {
      c.x.push_back (j + 1);
      c.y.push_back (model.means() (j, d));
    }
    curves.push_back (c);
  }
  return apps::plotCurves (prefix + "_states.png",
                           "State means (vertex " + std::to_string (vertex) + ")",
                           "state",
                           "mean feature value",
                           curves,
                           "set xtics 1\nset key outside right");
}

} // namespace

/// What to do with one mesh (several meshes in one run share everything else).
struct Job {
  std::string mesh_path, out_path, keypoints_out, inspect_prefix;
};

/// The flags that are not descriptor settings.
struct Options {
  std::string keypoints_in;
  int print_rings = 0, inspect = -1;
  /// Several meshes: the first one's d_K becomes every mesh's (when none is given), so
  /// that their signatures can be matched.
  bool share_support = false;
};

int
describeMesh (const Job& job, const Options& options, features::MCHMMSettings& settings)
{
  const std::string& mesh_path = job.mesh_path;
  const std::string& out_path = job.out_path;
  const std::string& keypoints_out = job.keypoints_out;
  const std::string& keypoints_in = options.keypoints_in;
  const int print_rings = options.print_rings, inspect = options.inspect;
  std::string inspect_prefix = job.inspect_prefix;
  apps::Stopwatch total;
  pcl::PolygonMesh::Ptr polygon_mesh (new pcl::PolygonMesh);
  io::MeshSource source;
  std::string error, note;
  // Range scans and unorganized clouds are triangulated (io/mesh_io.h); say so.
  if (!io::loadPolygonMesh (mesh_path, *polygon_mesh, &error, &source, {}, {}, &note)) {
    pcl::console::print_error ("error: %s\n", error.c_str());
    return 1;
  }
  if (!note.empty())
    std::cerr << mesh_path << ": " << note << "\n";
  const mesh::MeshBuildSettings build = io::meshBuildSettings (source);
  auto tri_mesh = std::make_shared<mesh::TriangleMesh>();
  if (!io::toTriangleMesh (*polygon_mesh, *tri_mesh, build, &error)) {
    pcl::console::print_error ("error: %s: %s\n", mesh_path.c_str(), error.c_str());
    return 1;
  }
  std::cerr << mesh_path << ": " << tri_mesh->numVertices() << " vertices, "
            << tri_mesh->numFaces() << " faces; " << tri_mesh->diagnostics().summary()
            << "\n";
  // d_K (unless given) and the detector's scale from --support-box: by default the
  // principal-axes box, so that a rotated copy of a mesh gets the same d_K and
  // keypoints. With several meshes the first one's d_K is every mesh's.
  features::MCHMMSettings mesh_settings = settings;
  features::resolveSupportRadius (mesh_settings, *tri_mesh);
  if (options.share_support && !(settings.support_radius > 0.0)) {
    settings.support_radius = mesh_settings.support_radius;
    std::cerr << "      d_K = " << settings.support_radius << " ("
              << settings.support_ratio << " x this mesh's "
              << (settings.support_box == mesh::BoundingBoxType::AxisAligned
                      ? "axis-aligned"
                      : "principal-axes")
              << " box diagonal) for every mesh of this run\n";
  }

  auto describer = std::make_shared<features::MCHMMDescriber> (mesh_settings);
  std::cerr << "[1/3] curvature and saliency...\n";
  if (!describer->setMesh (tri_mesh, &error)) {
    pcl::console::print_error ("error: %s\n", error.c_str());
    return 1;
  }

  auto vertices_cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::fromPCLPointCloud2 (polygon_mesh->cloud, *vertices_cloud);
  pcl::IndicesPtr keypoint_indices (new pcl::Indices);
  if (!keypoints_in.empty()) {
    pcl::PointCloud<pcl::PointXYZ> given;
    if (!io::loadPCDFileChecked (keypoints_in, given) || given.empty()) {
      pcl::console::print_error ("error: %s: cannot read keypoints\n",
                                 keypoints_in.c_str());
      return 1;
    }
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    tree.setInputCloud (vertices_cloud);
    pcl::Indices nn (1);
    std::vector<float> d2 (1);
    for (const auto& p : given)
      if (pcl::isFinite (p) && tree.nearestKSearch (p, 1, nn, d2) == 1)
        keypoint_indices->push_back (nn[0]);
  }
  else
    keypoint_indices->assign (describer->saliency().keypoints.begin(),
                              describer->saliency().keypoints.end());
  std::cerr << "      " << keypoint_indices->size()
            << " keypoints, support radius d_K = " << describer->supportRadius()
            << "\n";
  if (keypoint_indices->empty()) {
    pcl::console::print_error ("error: no keypoints to describe\n");
    return 1;
  }

  std::cerr << "[2/3] rings, observations and HMM training ("
            << mesh_settings.num_threads << " thread(s))...\n";
  MCHMMEstimation<pcl::PointXYZ> estimation;
  estimation.setSettings (mesh_settings);
  estimation.setInputCloud (vertices_cloud);
  estimation.setIndices (keypoint_indices);
  estimation.setInputMesh (polygon_mesh);
  estimation.setMeshBuildSettings (build);
  estimation.setTriangleMesh (tri_mesh); // built above from the same PolygonMesh
  estimation.setDescriber (describer);
  pcl::PointCloud<MCHMMSignature> signatures;
  estimation.compute (signatures);
  if (signatures.size() != keypoint_indices->size()) {
    pcl::console::print_error ("error: the descriptor computation failed\n");
    return 1;
  }

  std::cerr << "[3/3] writing " << out_path << " and " << keypoints_out << "\n";
  pcl::PointCloud<pcl::PointNormal> keypoints;
  for (const auto idx : *keypoint_indices) {
    pcl::PointNormal p;
    p.getVector3fMap() = tri_mesh->vertex (idx).cast<float>();
    p.getNormalVector3fMap() = describer->curvature().normals[idx].cast<float>();
    p.curvature = static_cast<float> (describer->saliency().saliency[idx]);
    keypoints.push_back (p);
  }
  if (!savePCD (out_path, signatures) || !savePCD (keypoints_out, keypoints))
    return 1;

  for (int k = 0; k < std::min<int> (print_rings, keypoint_indices->size()); ++k) {
    geodesic::KeypointRings rings;
    describer->rings ((*keypoint_indices)[k], rings);
    std::cout << "keypoint " << k << " (vertex " << (*keypoint_indices)[k]
              << "): " << rings.valid_rings << "/" << rings.rings.size()
              << " valid rings, patch " << rings.patch_faces << " faces after "
              << rings.refinement_levels << " refinement level(s)\n";
    for (std::size_t r = 0; r < rings.rings.size(); ++r) {
      const auto& ring = rings.rings[r];
      double mean_radius = 0.0;
      for (const auto& s : ring.samples)
        mean_radius += (s.position - tri_mesh->vertex (rings.vertex)).norm();
      if (!ring.samples.empty())
        mean_radius /= ring.samples.size();
      std::printf ("  ring %2zu  d_r %.4g  samples %3zu  length %.4g  mean |s - v| "
                   "%.4g  coverage %.2f  "
                   "components %d%s%s\n",
                   r + 1,
                   ring.radius,
                   ring.samples.size(),
                   ring.length,
                   mean_radius,
                   ring.coverage,
                   ring.components,
                   ring.closed ? "  closed" : "  open",
                   ring.valid ? "" : "  INVALID");
    }
  }

  if (inspect >= 0) {
    if (inspect >= static_cast<int> (signatures.size()) ||
        !isValid (signatures[inspect])) {
      pcl::console::print_error (
          "error: --inspect %d: no valid signature with that number (%zu keypoints)\n",
          inspect,
          signatures.size());
      return 1;
    }
    if (inspect_prefix.empty())
      inspect_prefix =
          out_path.substr (0, out_path.rfind ('.')) + "_kp" + std::to_string (inspect);
    if (!writeInspection (*describer,
                          (*keypoint_indices)[inspect],
                          signatures[inspect],
                          inspect_prefix))
      return 1;
    std::cerr << "wrote " << inspect_prefix << "_{shape_index,viterbi}.ply and "
              << inspect_prefix << "_{viterbi,states}.png\n";
  }

  const auto& t = describer->timings();
  std::cout << "described " << signatures.size() - estimation.getNumberOfInvalid()
            << " of " << signatures.size() << " keypoints ("
            << estimation.getNumberOfInvalid() << " invalid) in " << total.seconds()
            << " s wall\n"
            << "  curvature " << t.curvature << " s, saliency " << t.saliency
            << " s (wall); rings " << t.rings << " s, observations " << t.observations
            << " s, HMM " << t.hmm << " s (CPU, summed over threads)\n";
  if (estimation.getNumberOfInvalid() == signatures.size()) {
    pcl::console::print_error ("error: no keypoint could be described\n");
    return 1;
  }
  return 0;
}

int
run (int argc, char** argv)
{
  apps::CommandLine cli (
      "MESH... -o SIGNATURES.pcd|DIR [options]",
      "Detects salient keypoints on MESH (.off, .ply, .obj, or a Stanford range-scan "
      ".ply / organized .pcd,\nwhich is triangulated) and writes one MC-HMM signature "
      "per keypoint (binary PCD) and the keypoints.\nSeveral meshes (or --list): -o "
      "is a folder (DIR/NAME.pcd, DIR/NAME_keypoints.pcd), and "
      "unless\n--support-radius "
      "is given the first mesh's d_K is used for all, so their signatures can be "
      "matched\n(mchmm_match). Exit 1 when a mesh cannot be read or nothing could be "
      "described.");
  std::vector<std::string> mesh_paths;
  std::string out_path, keypoints_out, inspect_prefix, list_path;
  Options options;
  features::MCHMMSettings settings;
  cli.setPositionals ("MESH", mesh_paths, 0, -1);
  cli.add() ("out,o",
             apps::optional (out_path, "FILE|DIR"),
             "output signatures (required; a folder with several meshes)") (
      "list",
      apps::optional (list_path, "FILE"),
      "also describe the meshes listed in FILE, one path per line") (
      "keypoints-out",
      apps::optional (keypoints_out, "FILE"),
      "also write the keypoints (PointNormal PCD; default SIGNATURES_keypoints.pcd)") (
      "keypoints",
      apps::optional (options.keypoints_in, "FILE"),
      "describe these points (PCD, snapped to the nearest vertex) instead of detecting "
      "keypoints (one mesh)") ("print-rings",
                               apps::bound (options.print_rings, "N"),
                               "print the geodesic rings of the first N keypoints") (
      "inspect",
      apps::optional (options.inspect, "K"),
      "write what a person wants to see of keypoint number K (0-based, in the output "
      "order): PREFIX_shape_index.ply (neighbourhood coloured by shape index), "
      "PREFIX_viterbi.ply (ring samples coloured by Viterbi state), PREFIX_viterbi.png "
      "(state path per ring) and PREFIX_states.png (state means)") (
      "inspect-out",
      apps::optional (inspect_prefix, "PREFIX"),
      "output prefix for --inspect (default: SIGNATURES without extension; one mesh)");
  apps::addDescriptorOptions (cli, settings);
  if (const auto status = cli.parse (argc, argv))
    return *status;
  if (!list_path.empty()) {
    std::ifstream list (list_path);
    if (!list) {
      pcl::console::print_error ("error: cannot read --list %s\n", list_path.c_str());
      return 1;
    }
    for (std::string line; std::getline (list, line);)
      if (!line.empty() && line[0] != '#')
        mesh_paths.push_back (line);
  }
  const bool several = mesh_paths.size() > 1;
  if (mesh_paths.empty() || out_path.empty() ||
      (several && !(options.keypoints_in.empty() && keypoints_out.empty() &&
                    inspect_prefix.empty() &&
                    std::filesystem::path (out_path).extension() != ".pcd"))) {
    pcl::console::print_error (
        "error: a MESH and -o are required; with several meshes -o is a folder, and "
        "--keypoints, --keypoints-out and --inspect-out take one mesh (see --help)\n");
    return 2;
  }
  options.share_support = several;
  std::vector<Job> jobs;
  for (const auto& mesh_path : mesh_paths) {
    Job job{mesh_path, out_path, keypoints_out, inspect_prefix};
    if (several)
      job.out_path = (std::filesystem::path (out_path) /
                      (std::filesystem::path (mesh_path).stem().string() + ".pcd"))
                         .string();
    // The extension is the file name's ("-o run.v2/sig" names
    // run.v2/sig_keypoints.pcd).
    if (job.keypoints_out.empty())
      job.keypoints_out =
          std::filesystem::path (job.out_path)
              .replace_filename (std::filesystem::path (job.out_path).stem().string() +
                                 "_keypoints.pcd")
              .string();
    if (std::filesystem::weakly_canonical (job.keypoints_out) ==
        std::filesystem::weakly_canonical (job.out_path)) {
      pcl::console::print_error (
          "error: --keypoints-out and -o name the same file (%s); the keypoints would "
          "replace the signatures\n",
          job.out_path.c_str());
      return 2;
    }
    if (!apps::prepareOutputPath (job.out_path) ||
        !apps::prepareOutputPath (job.keypoints_out))
      return 1;
    jobs.push_back (job);
  }
  for (const auto& job : jobs)
    if (const int status = describeMesh (job, options, settings); status != 0)
      return status;
  return 0;
}

int
main (int argc, char** argv)
{
  return apps::guardedMain (argc, argv, run);
}
