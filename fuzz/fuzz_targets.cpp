#include "fuzz_targets.h"

#include <pcl_mchmm/features/mchmm_signature.h>
#include <pcl_mchmm/io/checked_io.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/off_io.h>
#include <pcl_mchmm/mesh/stanford_conf.h>
#include <pcl_mchmm/point_types.h>
#include <pcl_mchmm/recognition/scene_truth.h>

#include <pcl/console/print.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace pcl_mchmm {
namespace fuzz {

namespace {

/// A broken contract: report and abort, which the fuzzer and the replay treat as a
/// crash.
void
require (bool condition, const char* what)
{
  if (!condition) {
    std::fprintf (stderr, "fuzz contract violated: %s\n", what);
    std::abort();
  }
}

/// PCL's readers take file names only: the input goes to a per-process file.
std::string
writeTemporary (const std::string& bytes, const std::string& extension)
{
  static const bool quiet = [] {
    pcl::console::setVerbosityLevel (pcl::console::L_ALWAYS);
    return true;
  }();
  (void)quiet;
  const char* dir = std::getenv ("TMPDIR");
  const std::string path = std::string (dir != nullptr ? dir : "/tmp") +
                           "/pcl_mchmm_fuzz_" + std::to_string (::getpid()) + extension;
  std::ofstream out (path, std::ios::binary | std::ios::trunc);
  out.write (bytes.data(), static_cast<std::streamsize> (bytes.size()));
  return path;
}

void
loadMeshFile (const std::string& path)
{
  pcl::PolygonMesh mesh;
  std::string error;
  if (!io::loadPolygonMesh (path, mesh, &error)) {
    require (mesh.cloud.data.empty() && mesh.polygons.empty(), "failed load not empty");
    require (!error.empty(), "failed load without a message");
    return;
  }
  mesh::TriangleMesh triangles;
  io::toTriangleMesh (mesh, triangles, mesh::MeshBuildSettings(), &error);
}

} // namespace

void
fuzzOFF (const std::string& bytes)
{
  mesh::PolygonSoup soup;
  std::string error;
  if (!mesh::parseOFF (bytes, soup, &error)) {
    require (!error.empty(), "failed OFF parse without a message");
    return;
  }
  for (const auto& v : soup.vertices)
    require (v.allFinite(), "non-finite OFF vertex accepted");
  mesh::TriangleMesh triangles;
  triangles.build (soup.vertices, soup.polygons, mesh::MeshBuildSettings(), &error);
}

void
fuzzPLY (const std::string& bytes)
{
  const std::string path = writeTemporary (bytes, ".ply");
  loadMeshFile (path);
  pcl::PointCloud<pcl::PointXYZ> cloud;
  if (!io::loadPLYFileChecked (path, cloud))
    require (cloud.empty(), "failed PLY load not empty");
  std::remove (path.c_str());
}

void
fuzzPCD (const std::string& bytes)
{
  const std::string path = writeTemporary (bytes, ".pcd");
  loadMeshFile (path);
  pcl::PointCloud<pcl::PointXYZINormal> keypoints;
  if (!io::loadPCDFileChecked (path, keypoints))
    require (keypoints.empty(), "failed PCD load not empty");
  std::remove (path.c_str());
}

void
fuzzOBJ (const std::string& bytes)
{
  const std::string path = writeTemporary (bytes, ".obj");
  loadMeshFile (path);
  std::remove (path.c_str());
}

void
fuzzConf (const std::string& bytes)
{
  std::vector<mesh::ScanPose> poses;
  std::string error;
  if (!mesh::parseStanfordConf (bytes, poses, &error)) {
    require (poses.empty() && !error.empty(), "failed .conf parse not empty");
    return;
  }
  for (const auto& p : poses) {
    require (p.scan_to_world.matrix().allFinite(), "non-finite .conf pose");
    const Eigen::Matrix3d r = p.scan_to_world.linear();
    require ((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-6,
             "non-rotation .conf pose");
  }
}

void
fuzzSignaturePCD (const std::string& bytes)
{
  const std::string path = writeTemporary (bytes, ".pcd");
  pcl::PointCloud<MCHMMSignature> signatures;
  if (io::loadPCDFileChecked (path, signatures))
    for (const auto& s : signatures) {
      hmm::CircularGaussianHMM model;
      hmm::MultiSequence observations;
      if (!fromSignature (s, model, observations)) {
        require (observations.empty(), "rejected signature left observations");
        continue;
      }
      require (!observations.empty() &&
                   static_cast<int> (observations.size()) <= MCHMM_MAX_RINGS,
               "accepted signature with a bad ring count");
      model.logLikelihood (observations, true);
    }
  else
    require (signatures.empty(), "failed signature load not empty");
  std::remove (path.c_str());
}

void
fuzzSceneJSON (const std::string& bytes)
{
  recognition::SceneTruth truth;
  std::string error;
  if (!recognition::parseSceneTruth (bytes, truth, &error)) {
    require (truth.mesh.empty() && truth.models.empty() && !error.empty(),
             "failed scene parse not empty");
    return;
  }
  require (!truth.mesh.empty(), "accepted scene without a mesh");
  for (const auto& m : truth.models)
    require (m.occlusion >= 0.0 && m.occlusion <= 1.0 && m.bbox_diagonal > 0.0 &&
                 m.model_to_scene.allFinite(),
             "accepted an invalid scene instance");
}

Target
targetByName (const std::string& name)
{
  if (name == "off")
    return fuzzOFF;
  if (name == "ply")
    return fuzzPLY;
  if (name == "pcd")
    return fuzzPCD;
  if (name == "obj")
    return fuzzOBJ;
  if (name == "conf")
    return fuzzConf;
  if (name == "signature")
    return fuzzSignaturePCD;
  if (name == "scene_json")
    return fuzzSceneJSON;
  return nullptr;
}

} // namespace fuzz
} // namespace pcl_mchmm
