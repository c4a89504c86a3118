// mchmm_describe: detects salient keypoints on a mesh and computes their MC-HMM signatures.
#include "app_common.h"

#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/features/mchmm_estimation.h>
#include <pcl_mchmm/io/mesh_io.h>

#include <pcl/common/point_tests.h>
#include <pcl/console/parse.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/kdtree/kdtree_flann.h>

#include <iostream>

using namespace pcl_mchmm;

namespace {

void
printHelp (const char* program)
{
  std::cout
      << "Usage: " << program << " MESH -o SIGNATURES.pcd [options]\n\n"
      << "Detects salient keypoints on MESH (.off, .ply, .obj, or a Stanford range-scan .ply / organized\n"
      << ".pcd, which is triangulated) and writes one MC-HMM signature per keypoint (binary PCD).\n\n"
      << "Options:\n"
      << "  -o FILE              output signatures (required)\n"
      << "  --keypoints-out FILE also write the keypoints (PointNormal PCD; default SIGNATURES_keypoints.pcd)\n"
      << "  --keypoints FILE     describe these points (PCD, snapped to the nearest vertex) instead of\n"
      << "                       detecting keypoints\n"
      << "  --print-rings N      print the geodesic rings of the first N keypoints\n"
      << apps::descriptorSettingsHelp () << "  -h, --help           this text\n";
}

template <typename CloudT>
bool
savePCD (const std::string& path, const CloudT& cloud)
{
  std::string error;
  const bool ok = writeFileAtomically (
      path, [&] (const std::string& tmp) { return pcl::io::savePCDFileBinary (tmp, cloud) == 0; },
      &error);
  if (!ok)
    pcl::console::print_error ("error: %s\n", error.c_str ());
  return ok;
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
  int print_rings = 0;
  pcl::console::parse_argument (argc, argv, "--print-rings", print_rings);
  const std::string mesh_path = argv[1];
  if (out_path.empty ()) {
    pcl::console::print_error ("error: -o SIGNATURES.pcd is required (see --help)\n");
    return 1;
  }
  if (keypoints_out.empty ())
    keypoints_out = out_path.substr (0, out_path.rfind ('.')) + "_keypoints.pcd";

  apps::Stopwatch total;
  pcl::PolygonMesh::Ptr polygon_mesh (new pcl::PolygonMesh);
  io::MeshSource source;
  std::string error;
  if (!io::loadPolygonMesh (mesh_path, *polygon_mesh, &error, &source)) {
    pcl::console::print_error ("error: %s\n", error.c_str ());
    return 1;
  }
  mesh::MeshBuildSettings build;
  if (source == io::MeshSource::RangeScan) {
    build.orient_outward = false;
    build.viewpoint = io::RangeScanSettings ().viewpoint;
  }
  auto tri_mesh = std::make_shared<mesh::TriangleMesh> ();
  if (!io::toTriangleMesh (*polygon_mesh, *tri_mesh, build, &error)) {
    pcl::console::print_error ("error: %s: %s\n", mesh_path.c_str (), error.c_str ());
    return 1;
  }
  std::cerr << mesh_path << ": " << tri_mesh->numVertices () << " vertices, " << tri_mesh->numFaces ()
            << " faces; " << tri_mesh->diagnostics ().summary () << "\n";

  const features::MCHMMSettings settings = apps::parseDescriptorSettings (argc, argv);
  auto describer = std::make_shared<features::MCHMMDescriber> (settings);
  std::cerr << "[1/3] curvature and saliency...\n";
  if (!describer->setMesh (tri_mesh, &error)) {
    pcl::console::print_error ("error: %s\n", error.c_str ());
    return 1;
  }

  auto vertices_cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  pcl::fromPCLPointCloud2 (polygon_mesh->cloud, *vertices_cloud);
  pcl::IndicesPtr keypoint_indices (new pcl::Indices);
  if (!keypoints_in.empty ()) {
    pcl::PointCloud<pcl::PointXYZ> given;
    if (pcl::io::loadPCDFile (keypoints_in, given) < 0 || given.empty ()) {
      pcl::console::print_error ("error: %s: cannot read keypoints\n", keypoints_in.c_str ());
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
    keypoint_indices->assign (describer->saliency ().keypoints.begin (),
                              describer->saliency ().keypoints.end ());
  std::cerr << "      " << keypoint_indices->size () << " keypoints, support radius d_K = "
            << describer->supportRadius () << "\n";
  if (keypoint_indices->empty ()) {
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
  estimation.setDescriber (describer);
  pcl::PointCloud<MCHMMSignature> signatures;
  estimation.compute (signatures);
  if (signatures.size () != keypoint_indices->size ()) {
    pcl::console::print_error ("error: the descriptor computation failed\n");
    return 1;
  }

  std::cerr << "[3/3] writing " << out_path << " and " << keypoints_out << "\n";
  pcl::PointCloud<pcl::PointNormal> keypoints;
  for (const auto idx : *keypoint_indices) {
    pcl::PointNormal p;
    p.getVector3fMap () = tri_mesh->vertex (idx).cast<float> ();
    p.getNormalVector3fMap () = describer->curvature ().normals[idx].cast<float> ();
    p.curvature = static_cast<float> (describer->saliency ().saliency[idx]);
    keypoints.push_back (p);
  }
  if (!savePCD (out_path, signatures) || !savePCD (keypoints_out, keypoints))
    return 1;

  for (int k = 0; k < std::min<int> (print_rings, keypoint_indices->size ()); ++k) {
    geodesic::KeypointRings rings;
    describer->rings ((*keypoint_indices)[k], rings);
    std::cout << "keypoint " << k << " (vertex " << (*keypoint_indices)[k] << "): " << rings.valid_rings
              << "/" << rings.rings.size () << " valid rings, patch " << rings.patch_faces
              << " faces after " << rings.refinement_levels << " refinement level(s)\n";
    for (std::size_t r = 0; r < rings.rings.size (); ++r) {
      const auto& ring = rings.rings[r];
      double mean_radius = 0.0;
      for (const auto& s : ring.samples)
        mean_radius += (s.position - tri_mesh->vertex (rings.vertex)).norm ();
      if (!ring.samples.empty ())
        mean_radius /= ring.samples.size ();
      std::printf ("  ring %2zu  d_r %.4g  samples %3zu  length %.4g  mean |s - v| %.4g  coverage %.2f  "
                   "components %d%s%s\n",
                   r + 1, ring.radius, ring.samples.size (), ring.length, mean_radius, ring.coverage,
                   ring.components, ring.closed ? "  closed" : "  open", ring.valid ? "" : "  INVALID");
    }
  }

  const auto& t = describer->timings ();
  std::cout << "described " << signatures.size () - estimation.getNumberOfInvalid () << " of "
            << signatures.size () << " keypoints (" << estimation.getNumberOfInvalid ()
            << " invalid) in " << total.seconds () << " s wall\n"
            << "  curvature " << t.curvature << " s, saliency " << t.saliency
            << " s (wall); rings " << t.rings << " s, observations " << t.observations << " s, HMM "
            << t.hmm << " s (CPU, summed over threads)\n";
  return 0;
}
