// mchmm_make_scenes: UWA-like cluttered scenes with exact ground truth (GitHub issue
// #7).
//
// Places 4-5 library models on a support plane, renders them with a virtual range
// scanner, triangulates the range image (skipping depth jumps) and writes, per scene,
// the mesh (binary PLY) and its ground truth (JSON: poses, occlusion, clutter, camera),
// plus an index with the occlusion histogram.
#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/off_io.h>
#include <pcl_mchmm/recognition/scene_generator.h>

#include <pcl/console/print.h>
#include <pcl/conversions.h>

#include "app_common.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

using namespace pcl_mchmm;
namespace po = boost::program_options;
using recognition::SceneSettings;

namespace {

bool
parsePair (const std::string& text, double& a, double& b)
{
  const auto comma = text.find (',');
  if (comma == std::string::npos)
    return false;
  char* end = nullptr;
  a = std::strtod (text.c_str(), &end);
  if (end != text.c_str() + comma)
    return false;
  const char* second = text.c_str() + comma + 1;
  b = std::strtod (second, &end);
  return end != second && *end == '\0';
}

bool
loadModel (const std::string& path, mesh::TriangleMesh& mesh, std::string& error)
{
  return io::loadTriangleMesh (path, mesh, &error);
}

double
polygonMeshArea (const pcl::PolygonMesh& mesh)
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2 (mesh.cloud, cloud);
  double area = 0.0;
  for (const auto& poly : mesh.polygons)
    for (std::size_t k = 2; k < poly.vertices.size(); ++k) {
      const Eigen::Vector3d a = cloud[poly.vertices[0]].getVector3fMap().cast<double>();
      const Eigen::Vector3d b =
          cloud[poly.vertices[k - 1]].getVector3fMap().cast<double>();
      const Eigen::Vector3d c = cloud[poly.vertices[k]].getVector3fMap().cast<double>();
      area += 0.5 * (b - a).cross (c - a).norm();
    }
  return area;
}

} // namespace

int
run (int argc, char** argv)
{
  SceneSettings settings;
  std::vector<std::string> model_args;
  std::string out_dir, rotation = "uniform";
  std::string size_range = apps::formatDefault (settings.min_diagonal) + "," +
                           apps::formatDefault (settings.max_diagonal);
  std::string models_per_scene =
      std::to_string (settings.min_models) + "," + std::to_string (settings.max_models);
  int count = 50;
  apps::CommandLine cli (
      "--models M1 M2 ... -o DIR [options]",
      "Generates UWA-like cluttered range scenes with exact ground truth. Each scene "
      "places min..max distinct\nlibrary models, scaled to a physical size, in random "
      "non-intersecting poses on a support plane, packed in\nfront of and against one "
      "another; a virtual range scanner (z-buffer, pinhole) renders it with depth\n"
      "noise and the range image is triangulated (depth jumps skipped).\n\n"
      "Writes DIR/scene_XXX.ply (binary PLY, scene frame = camera frame, mm), "
      "DIR/scene_XXX.json (ground truth:\nper model name, file, scale, 4x4 row-major "
      "pose of the scaled model, occlusion, areas; scene clutter;\ncamera intrinsics) "
      "and DIR/scenes.json (index + occlusion histogram). The same seed gives\n"
      "byte-identical files.");
  cli.add() ("models",
             po::value (&model_args)->multitoken()->required()->value_name ("M..."),
             "model files (.off, .ply, .obj) or bare names looked up in "
             "$PCL_MCHMM_DATA_DIR/models and /uwa (required)") (
      "out,o",
      po::value (&out_dir)->required()->value_name ("DIR"),
      "output folder (required; created)") (
      "count", apps::bound (count, "N"), "number of scenes (1..100000)") (
      "seed", apps::bound (settings.seed, "S"), "master seed") (
      "size-range",
      apps::bound (size_range, "A,B"),
      "bounding-box diagonal range of placed models, mm (one size by default, the "
      "size the recognizer scales its library to; mchmm_eval_recognition refuses "
      "scenes whose range differs from its --model-size)") (
      "models-per-scene", apps::bound (models_per_scene, "A,B"), "models per scene") (
      "standoff",
      apps::bound (settings.standoff, "D"),
      "camera distance to the scene centre, mm") (
      "elevation",
      apps::bound (settings.elevation_deg, "E"),
      "camera elevation above the table, degrees") (
      "front-probability",
      apps::bound (settings.front_probability, "P"),
      "placement mix: probability of a model in front of another") (
      "lean-probability",
      apps::bound (settings.lean_probability, "P"),
      "placement mix: probability of a model leaning against another") (
      "rotation",
      apps::bound (rotation, "uniform|upright"),
      "orientation sampling (upright uses +y as up)");
  apps::addScannerOptions (cli, settings);
  cli.addCheck ([&] (const po::variables_map&) -> std::string {
    double x = 0.0, y = 0.0;
    if (count <= 0 || count > 100000)
      return "--count must be in 1..100000 (got " + std::to_string (count) + ")";
    if (!parsePair (size_range, x, y))
      return "--size-range needs MIN,MAX in mm";
    settings.min_diagonal = x;
    settings.max_diagonal = y;
    if (!parsePair (models_per_scene, x, y) || x != std::floor (x) ||
        y != std::floor (y))
      return "--models-per-scene needs MIN,MAX integers";
    settings.min_models = static_cast<int> (x);
    settings.max_models = static_cast<int> (y);
    if (rotation != "uniform" && rotation != "upright")
      return "--rotation must be uniform or upright";
    settings.rotation_mode = rotation == "uniform"
                                 ? recognition::RotationMode::Uniform
                                 : recognition::RotationMode::UprightYaw;
    return "";
  });
  if (const auto status = cli.parse (argc, argv))
    return *status;
  const auto bad = [] (const std::string& message) {
    pcl::console::print_error ("error: %s (see --help)\n", message.c_str());
    return 2;
  };
  std::string error;
  if (!settings.validate (&error))
    return bad (error);

  // Library.
  recognition::SceneGenerator generator (settings);
  nlohmann::json library = nlohmann::json::array();
  std::vector<std::string> files;
  for (const auto& name : model_args) {
    const std::string path = apps::resolveModelPath (name);
    if (path.empty()) {
      pcl::console::print_error ("error: model '%s' not found (neither a file nor a "
                                 "name in %s/models or /uwa)\n",
                                 name.c_str(),
                                 dataDirectory().c_str());
      return 1;
    }
    mesh::TriangleMesh model;
    if (!loadModel (path, model, error)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return 1;
    }
    const std::string stem = std::filesystem::path (path).stem().string();
    if (!generator.addModel (stem, model, &error)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return 1;
    }
    files.push_back (path);
    library.push_back ({{"name", stem},
                        {"file", path},
                        {"vertices", model.numVertices()},
                        {"faces", model.numFaces()},
                        {"bbox_diagonal", model.boundingBoxDiagonal()},
                        {"area", model.totalArea()}});
    std::cerr << "model " << stem << ": " << model.numVertices() << " vertices, "
              << model.numFaces() << " faces (" << path << ")\n";
  }
  std::error_code ec;
  std::filesystem::create_directories (out_dir, ec);
  if (ec || !std::filesystem::is_directory (out_dir)) {
    pcl::console::print_error ("error: cannot create the output folder '%s'\n",
                               out_dir.c_str());
    return 1;
  }

  const recognition::CameraIntrinsics camera = settings.camera();
  const nlohmann::json camera_json = {
      {"width", camera.width},
      {"height", camera.height},
      {"fx", camera.fx},
      {"fy", camera.fy},
      {"cx", camera.cx},
      {"cy", camera.cy},
      {"horizontal_fov_deg", camera.horizontalFovDegrees()},
      {"standoff", settings.standoff},
      {"elevation_deg", settings.elevation_deg},
      {"noise_sigma", settings.noise_sigma},
      {"max_incidence_deg", settings.max_incidence_deg},
      {"frame",
       "scene frame = camera frame: camera at the origin, x right, y down, "
       "z forward; pixel (u, v) centre at image point (u, v)"}};
  const int digits = std::max (3, static_cast<int> (std::to_string (count - 1).size()));
  auto sceneName = [&] (int i) {
    std::string n = std::to_string (i);
    return "scene_" + std::string (digits - n.size(), '0') + n;
  };

  constexpr int kBins = 20;
  std::vector<int> histogram (kBins, 0);
  int instances = 0, at_most_84 = 0;
  nlohmann::json scenes = nlohmann::json::array();
  apps::Stopwatch total;
  long long total_vertices = 0;
  for (int i = 0; i < count; ++i) {
    apps::Stopwatch clock;
    recognition::GeneratedScene scene;
    if (!generator.generate (i, scene, &error)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return 1;
    }
    pcl::PointCloud<pcl::PointXYZ> cloud (camera.width, camera.height);
    cloud.is_dense = false;
    for (std::size_t p = 0; p < cloud.size(); ++p)
      cloud[p].getVector3fMap() = scene.points[p].cast<float>();
    io::RangeScanSettings range;
    range.viewpoint = Eigen::Vector3d::Zero(); // the scanner sits at the scene origin
    pcl::PolygonMesh range_mesh;
    if (!io::triangulateOrganizedCloud (cloud, range_mesh, range, &error)) {
      pcl::console::print_error ("error: scene %d: %s\n", i, error.c_str());
      return 1;
    }
    const std::string name = sceneName (i);
    if (!io::savePolygonMesh (out_dir + "/" + name + ".ply", range_mesh, &error)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return 1;
    }
    const long long vertices =
        static_cast<long long> (range_mesh.cloud.width) * range_mesh.cloud.height;
    total_vertices += vertices;
    const double mesh_area = polygonMeshArea (range_mesh);
    double visible_sum = 0.0;
    nlohmann::json models = nlohmann::json::array(), summary = nlohmann::json::array();
    for (const auto& m : scene.models) {
      visible_sum += m.visible_area;
      models.push_back (
          {{"name", m.name},
           {"file", files[m.library_index]},
           {"scale", m.scale},
           {"bbox_diagonal",
            m.scale * library[m.library_index]["bbox_diagonal"].get<double>()},
           {"model_to_scene", apps::rowMajor (m.model_to_scene)},
           {"model_to_scene_similarity", apps::rowMajor (m.similarity())},
           {"occlusion", m.occlusion},
           {"visible_area", m.visible_area},
           {"total_area", m.total_area},
           {"clutter", m.clutter},
           {"visible_points", m.visible_points},
           {"placement", m.placement}});
      summary.push_back ({{"name", m.name}, {"occlusion", m.occlusion}});
      ++instances;
      histogram[std::min (kBins - 1, static_cast<int> (m.occlusion * kBins))]++;
      if (m.occlusion <= 0.84)
        ++at_most_84;
    }
    const nlohmann::json truth = {
        {"scene", name},
        {"mesh", name + ".ply"},
        {"units", "mm"},
        {"seed", settings.seed},
        {"index", i},
        {"pose_convention",
         "model_to_scene is rigid (row-major 4x4) and maps the SCALED model: p_scene = "
         "R (scale * "
         "p_file) + t; model_to_scene_similarity maps the file's vertices directly"},
        {"occlusion_definition",
         "1 - visible model area / total model area, visible area from the z-buffer "
         "(pixels with a return won by the model, each weighted by its footprint)"},
        {"camera", camera_json},
        {"support_plane",
         {{"plane_to_scene", apps::rowMajor (scene.plane_to_scene)},
          {"size", settings.plane_size}}},
        {"clutter", scene.clutter},
        {"scene_visible_area", scene.scene_area},
        {"range_mesh",
         {{"vertices", vertices},
          {"faces", range_mesh.polygons.size()},
          {"area", mesh_area}}},
        {"clutter_range_mesh",
         mesh_area > 0.0 ? std::max (0.0, 1.0 - visible_sum / mesh_area) : 0.0},
        {"valid_points", scene.valid_points},
        {"models", models}};
    if (!apps::writeJson (out_dir + "/" + name + ".json", truth))
      return 1;
    scenes.push_back ({{"scene", name},
                       {"models", summary},
                       {"clutter", scene.clutter},
                       {"vertices", vertices},
                       {"faces", range_mesh.polygons.size()}});
    std::ostringstream occ;
    for (const auto& m : scene.models)
      occ << ' ' << m.name << '=' << std::lround (100.0 * m.occlusion) << '%';
    std::cerr << "[" << (i + 1) << "/" << count << "] " << name << ": "
              << scene.models.size() << " models," << occ.str() << ", clutter "
              << std::lround (100.0 * scene.clutter) << "%, " << vertices
              << " vertices, " << range_mesh.polygons.size() << " faces, "
              << clock.seconds() << " s\n";
  }

  nlohmann::json bins = nlohmann::json::array();
  for (int b = 0; b < kBins; ++b)
    bins.push_back ({{"from", b * (1.0 / kBins)},
                     {"to", (b + 1) * (1.0 / kBins)},
                     {"count", histogram[b]}});
  const nlohmann::json index = {
      {"count", count},
      {"seed", settings.seed},
      {"library", library},
      {"camera", camera_json},
      {"settings",
       {{"models_per_scene", {settings.min_models, settings.max_models}},
        {"size_range", {settings.min_diagonal, settings.max_diagonal}},
        {"front_probability", settings.front_probability},
        {"lean_probability", settings.lean_probability},
        {"rotation",
         settings.rotation_mode == recognition::RotationMode::Uniform ? "uniform"
                                                                      : "upright"},
        {"plane_size", settings.plane_size},
        {"collision_voxel", settings.collision_voxel},
        {"max_occlusion", settings.max_occlusion}}},
      {"instances", instances},
      {"instances_occlusion_le_84", at_most_84},
      {"occlusion_histogram", bins},
      {"scenes", scenes}};
  if (!apps::writeJson (out_dir + "/scenes.json", index))
    return 1;
  std::cerr << "\nocclusion histogram (" << instances << " instances):\n";
  for (int b = 0; b < kBins; ++b)
    if (histogram[b] > 0)
      std::cerr << "  " << 5 * b << "-" << 5 * (b + 1) << "%: " << histogram[b] << "\n";
  std::cerr << "  <= 84%: " << at_most_84 << "\n"
            << count << " scenes in " << total.seconds() << " s ("
            << total.seconds() / count << " s/scene), mean " << total_vertices / count
            << " vertices\n";
  return 0;
}

int
main (int argc, char** argv)
{
  return apps::guardedMain (argc, argv, run);
}
