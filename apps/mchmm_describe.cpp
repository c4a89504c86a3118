// mchmm_describe: detects salient keypoints on a mesh and computes their MC-HMM
// signatures.
#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/features/mchmm_estimation.h>
#include <pcl_mchmm/io/checked_io.h>
#include <pcl_mchmm/io/mesh_io.h>

#include <pcl/common/point_tests.h>
#include <pcl/console/parse.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/kdtree/kdtree_flann.h>

#include "app_common.h"

#include <algorithm>
#include <iostream>
#include <sstream>

using namespace pcl_mchmm;

namespace {

void
printHelp (const char* program)
{
  std::cout
      << "Usage: " << program << " MESH -o SIGNATURES.pcd [options]\n\n"
      << "Detects salient keypoints on MESH (.off, .ply, .obj, or a Stanford "
         "range-scan .ply / organized\n"
      << ".pcd, which is triangulated) and writes one MC-HMM signature per keypoint "
         "(binary PCD).\n\n"
      << "Options:\n"
      << "  -o FILE              output signatures (required)\n"
      << "  --keypoints-out FILE also write the keypoints (PointNormal PCD; default "
         "SIGNATURES_keypoints.pcd)\n"
      << "  --keypoints FILE     describe these points (PCD, snapped to the nearest "
         "vertex) instead of\n"
      << "                       detecting keypoints\n"
      << "  --print-rings N      print the geodesic rings of the first N keypoints\n"
      << "  --inspect K          write what a person wants to see of keypoint number K "
         "(0-based, in the\n"
      << "                       output order): PREFIX_shape_index.ply (neighbourhood "
         "coloured by shape\n"
      << "                       index), PREFIX_viterbi.ply (ring samples coloured by "
         "Viterbi state),\n"
      << "                       PREFIX_viterbi.png (state path per ring) and "
         "PREFIX_states.png (state means)\n"
      << "  --inspect-out PREFIX output prefix for --inspect (default: SIGNATURES "
         "without extension)\n"
      << apps::descriptorSettingsHelp() << "  -h, --help           this text\n";
}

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
writeInspection (const features::MCHMMDescriber& describer,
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
  for (int f = 0; f < m.numFaces(); ++f) {
    const Eigen::Vector3i& tri = m.face (f);
    if ((m.vertex (tri[0]) - centre).norm() > radius ||
        (m.vertex (tri[1]) - centre).norm() > radius ||
        (m.vertex (tri[2]) - centre).norm() > radius)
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

int
main (int argc, char** argv)
{
  if (apps::wantsHelp (argc, argv) || argc < 2) {
    printHelp (argv[0]);
    return argc < 2 ? 1 : 0;
  }
  std::string out_path, keypoints_in, keypoints_out;
  pcl::console::parse_argument (argc, argv, "-o", out_path);
  pcl::console::parse_argument (argc, argv, "--keypoints", keypoints_in);
  pcl::console::parse_argument (argc, argv, "--keypoints-out", keypoints_out);
  int print_rings = 0, inspect = -1;
  std::string inspect_prefix;
  pcl::console::parse_argument (argc, argv, "--print-rings", print_rings);
  pcl::console::parse_argument (argc, argv, "--inspect", inspect);
  pcl::console::parse_argument (argc, argv, "--inspect-out", inspect_prefix);
  const std::string mesh_path = argv[1];
  if (out_path.empty()) {
    pcl::console::print_error ("error: -o SIGNATURES.pcd is required (see --help)\n");
    return 1;
  }
  if (keypoints_out.empty())
    keypoints_out = out_path.substr (0, out_path.rfind ('.')) + "_keypoints.pcd";
  if (!apps::prepareOutputPath (out_path) || !apps::prepareOutputPath (keypoints_out))
    return 1;

  apps::Stopwatch total;
  pcl::PolygonMesh::Ptr polygon_mesh (new pcl::PolygonMesh);
  io::MeshSource source;
  std::string error;
  if (!io::loadPolygonMesh (mesh_path, *polygon_mesh, &error, &source)) {
    pcl::console::print_error ("error: %s\n", error.c_str());
    return 1;
  }
  mesh::MeshBuildSettings build;
  if (source == io::MeshSource::RangeScan) {
    build.orient_outward = false;
    build.viewpoint = io::RangeScanSettings().viewpoint;
  }
  auto tri_mesh = std::make_shared<mesh::TriangleMesh>();
  if (!io::toTriangleMesh (*polygon_mesh, *tri_mesh, build, &error)) {
    pcl::console::print_error ("error: %s: %s\n", mesh_path.c_str(), error.c_str());
    return 1;
  }
  std::cerr << mesh_path << ": " << tri_mesh->numVertices() << " vertices, "
            << tri_mesh->numFaces() << " faces; " << tri_mesh->diagnostics().summary()
            << "\n";

  const features::MCHMMSettings settings = apps::parseDescriptorSettings (argc, argv);
  auto describer = std::make_shared<features::MCHMMDescriber> (settings);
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

  std::cerr << "[2/3] rings, observations and HMM training (" << settings.num_threads
            << " thread(s))...\n";
  MCHMMEstimation<pcl::PointXYZ> estimation;
  estimation.setSettings (settings);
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
  return 0;
}
