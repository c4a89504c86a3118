// mchmm_recognize: recognise library models in one cluttered scene (GitHub issue #7).
// Prints each recognised model with its pose and score, writes them to JSON and,
// optionally, a screenshot with the recognised models overlaid on the scene in colours
// (the paper's Fig. 7). Point clouds without faces (e.g. UWA's chef.pcd / rs1.pcd) are
// triangulated first by io::triangulatePointCloud (voxel grid + normals + greedy
// projection), models and scene on one voxel grid.
#include <pcl_mchmm/io/mesh_io.h>

#include "app_common.h"
#include "recognition_app_common.h"
#if PCL_MCHMM_HAVE_VISUALIZATION
#include <pcl/visualization/pcl_visualizer.h>
#endif

#include <filesystem>

using namespace pcl_mchmm;
namespace po = boost::program_options;

int
run (int argc, char** argv)
{
  apps::CommandLine cli (
      "--models M... --scene SCENE -o RESULT.json [options]",
      "Recognises library models in one cluttered scene (mesh, range PLY, or a point "
      "cloud without faces,\nwhich is triangulated first); prints and writes each "
      "recognised model with its pose and verification\nscores. Exit status 1 when no "
      "model is recognised.");
  std::string scene_path, out, shot, desc_name = "mchmm", group_name,
                                     cache = apps::defaultCacheDir(), vp_text = "0,0,0";
  std::vector<std::string> models;
  double model_size = recognition::kDefaultModelDiagonal, voxel = 0.0;
  recognition::RecognitionSettings settings;
  cli.add() ("models",
             po::value (&models)->multitoken()->required()->value_name ("M..."),
             "model files (.off, .ply, .obj, .pcd) or bare names looked up in "
             "$PCL_MCHMM_DATA_DIR/models and /uwa (required)") (
      "scene",
      po::value (&scene_path)->required()->value_name ("SCENE"),
      "the scene "
      "(required)") ("out,o",
                     po::value (&out)->required()->value_name ("FILE"),
                     "result JSON (required)") (
      "descriptor", apps::bound (desc_name, "mchmm|shot|rops|fpfh"), "descriptor") (
      "grouping",
      apps::optional (group_name, "fitting|gc|hough|prerejective"),
      "correspondence grouping (default fitting for mchmm, gc for shot and rops, "
      "prerejective for fpfh)") ("screenshot",
                                 apps::optional (shot, "FILE.png"),
                                 "overlay of the recognised models on the scene") (
      "triangulate-voxel",
      apps::bound (voxel, "V"),
      "voxel size for clouds without faces (0 = 0.5 x support radius)") (
      "viewpoint",
      apps::bound (vp_text, "X,Y,Z"),
      "scanner position in the scene frame");
  apps::addRecognitionOptions (cli, settings, model_size, cache);
  if (const auto status = cli.parse (argc, argv))
    return *status;
  if (!apps::prepareOutputPath (out) || !apps::prepareOutputPath (shot))
    return 1;
  {
    double x, y, z;
    char rest = 0;
    if (std::sscanf (vp_text.c_str(), "%lf,%lf,%lf%c", &x, &y, &z, &rest) != 3) {
      std::cerr << "error: --viewpoint needs X,Y,Z\n";
      return 2;
    }
    settings.verification.viewpoint = Eigen::Vector3d (x, y, z);
  }
  recognition::DescriptorType descriptor;
  recognition::GroupingType grouping = recognition::GroupingType::Fitting;
  const bool known = recognition::parseDescriptorType (desc_name, descriptor);
  if (known)
    grouping = recognition::defaultGrouping (descriptor);
  if (!known ||
      (!group_name.empty() && !recognition::parseGroupingType (group_name, grouping))) {
    std::cerr << "error: bad --descriptor or --grouping\n";
    return 2;
  }
  if (voxel <= 0.0)
    voxel = 0.5 * settings.support_radius;
  apps::Stopwatch clock;
  // Models: point clouds are triangulated (and cached as meshes next to the
  // descriptors).
  // One voxel grid for models and scene, so that both have the same sampling; a model
  // cloud is a whole object (faces outward), the scene one scan (faces towards the
  // scanner).
  io::PointCloudSettings model_cloud;
  model_cloud.voxel_size = voxel;
  io::PointCloudSettings scene_cloud = model_cloud;
  scene_cloud.viewpoint = settings.verification.viewpoint;
  scene_cloud.orient_towards_viewpoint = true;
  std::vector<std::string> model_files;
  bool cloud_models = false;
  for (const auto& name : models) {
    const std::string path = apps::resolveModelPath (name);
    pcl::PolygonMesh pm;
    io::MeshSource source = io::MeshSource::Surface;
    std::string error, note;
    if (!path.empty() &&
        !io::loadPolygonMesh (path, pm, &error, &source, {}, model_cloud, &note)) {
      std::cerr << "error: " << error << "\n";
      return 1;
    }
    if (source == io::MeshSource::PointCloud) {
      std::cerr << path << ": " << note << "\n";
      mesh::TriangleMesh m;
      if (!io::toTriangleMesh (
              pm, m, io::meshBuildSettings (source, {}, model_cloud), &error)) {
        std::cerr << "error: " << path << ": " << error << "\n";
        return 1;
      }
      io::fromTriangleMesh (m, pm);
      std::filesystem::create_directories (cache);
      const std::string mesh_path =
          cache + "/" + std::filesystem::path (path).stem().string() + ".ply";
      if (!io::savePolygonMesh (mesh_path, pm, &error)) {
        std::cerr << "error: " << error << "\n";
        return 1;
      }
      model_files.push_back (mesh_path);
      cloud_models = true;
    }
    else
      model_files.push_back (name);
  }
  // A model triangulated here has the scene's own sampling (one voxel grid for both),
  // so unless --model-max-edge says otherwise it is described as triangulated:
  // splitting its facets would make it finer than the scene it is matched against (the
  // default split is for library meshes coarser than the scans).
  if (cloud_models && settings.model_max_edge_ratio > 0.0 &&
      !cli.given ("model-max-edge")) {
    settings.model_max_edge_ratio = 0.0;
    std::cerr << "models triangulated from point clouds are described as "
                 "triangulated (--model-max-edge 0)\n";
  }
  recognition::RecognitionByFitting rec;
  rec.setSettings (settings);
  rec.setDescriptor (descriptor);
  rec.setGrouping (grouping);
  if (!apps::loadLibrary (rec, model_files, model_size, cache))
    return 1;
  const double library_seconds = clock.seconds();

  std::string error;
  const std::shared_ptr<mesh::TriangleMesh> scene =
      apps::loadScene (scene_path, settings.verification.viewpoint, error, scene_cloud);
  if (!scene) {
    std::cerr << "error: " << error << "\n";
    return 1;
  }
  apps::Stopwatch run;
  std::vector<recognition::RecognitionHypothesis> found;
  if (!rec.setScene (scene, &error) || !rec.recognize (found, &error)) {
    std::cerr << "error: " << error << "\n";
    return 1;
  }
  const double seconds = run.seconds();
  const auto& t = rec.timings();
  std::cout << scene_path << ": " << scene->numVertices() << " vertices, "
            << rec.sceneKeypoints().size() << " keypoints; " << found.size()
            << " model(s) recognised in " << seconds << " s (setup " << t.scene_setup
            << ", describe " << t.scene_describe << ", match " << t.matching
            << ", hypotheses " << t.hypotheses << ", icp+verify " << t.icp_verify
            << "; library " << library_seconds << " s)\n";
  nlohmann::json list = nlohmann::json::array();
  for (const auto& h : found) {
    std::cout << "  " << h.name << ": inliers " << h.pose_inliers << "/"
              << h.correspondences << ", visible fraction "
              << h.verification.visible_fraction << ", model fraction "
              << h.verification.model_fraction << ", explained "
              << h.verification.explained << "\n  pose (model -> scene):\n"
              << h.pose << "\n";
    list.push_back ({{"model", h.name},
                     {"model_to_scene", apps::rowMajor (h.pose)},
                     {"ransac_inliers", h.pose_inliers},
                     {"correspondences", h.correspondences},
                     {"visible_fraction", h.verification.visible_fraction},
                     {"model_fraction", h.verification.model_fraction},
                     {"explained_scene_vertices", h.verification.explained},
                     {"round", h.round}});
  }
  nlohmann::json result = {{"scene", scene_path},
                           {"descriptor", recognition::toString (descriptor)},
                           {"grouping", recognition::toString (grouping)},
                           {"support_radius", settings.support_radius},
                           {"scene_vertices", scene->numVertices()},
                           {"scene_keypoints", rec.sceneKeypoints().size()},
                           {"seconds", seconds},
                           {"recognised", list}};
  if (!apps::writeJson (out, result))
    return 1;

  if (!shot.empty()) {
#if PCL_MCHMM_HAVE_VISUALIZATION
    if (std::getenv ("DISPLAY") == nullptr) {
      std::cerr << "error: --screenshot needs a display; run under xvfb-run -a -s "
                   "\"-screen 0 1280x1024x24\"\n";
      return 1;
    }
    // With an interactor: saveScreenshot goes through the interactor style and
    // dereferences null without one (PCL 1.13).
    pcl::visualization::PCLVisualizer viewer ("mchmm_recognize");
    viewer.setBackgroundColor (1.0, 1.0, 1.0);
    viewer.setSize (1280, 960);
    pcl::PolygonMesh scene_pm;
    io::fromTriangleMesh (*scene, scene_pm);
    viewer.addPolygonMesh (scene_pm, "scene");
    viewer.setPointCloudRenderingProperties (
        pcl::visualization::PCL_VISUALIZER_COLOR, 0.7, 0.7, 0.7, "scene");
    const double colours[6][3] = {{0.9, 0.1, 0.1},
                                  {0.1, 0.6, 0.1},
                                  {0.1, 0.3, 0.9},
                                  {0.9, 0.6, 0.0},
                                  {0.7, 0.1, 0.8},
                                  {0.0, 0.7, 0.7}};
    for (std::size_t k = 0; k < found.size(); ++k) {
      const auto& lm = rec.model (found[k].model);
      std::vector<Eigen::Vector3d> v = lm.mesh->vertices();
      for (auto& p : v)
        p = found[k].pose.topLeftCorner<3, 3>() * p +
            found[k].pose.topRightCorner<3, 1>();
      mesh::TriangleMesh moved;
      moved.build (v, lm.mesh->faces());
      pcl::PolygonMesh pm;
      io::fromTriangleMesh (moved, pm);
      const std::string id = "model" + std::to_string (k);
      viewer.addPolygonMesh (pm, id);
      const double* c = colours[k % 6];
      viewer.setPointCloudRenderingProperties (
          pcl::visualization::PCL_VISUALIZER_COLOR, c[0], c[1], c[2], id);
      viewer.addText (found[k].name,
                      10,
                      940 - 22 * static_cast<int> (k),
                      18,
                      c[0],
                      c[1],
                      c[2],
                      "label" + id);
    }
    viewer.resetCamera();
    // Look from the scanner: camera at the viewpoint, towards the scene centre.
    Eigen::Vector4f centroid = Eigen::Vector4f::Zero();
    for (const auto& p : scene->vertices())
      centroid.head<3>() += p.cast<float>();
    centroid /= static_cast<float> (scene->numVertices());
    const Eigen::Vector3d vp = settings.verification.viewpoint;
    viewer.setCameraPosition (
        vp.x(), vp.y(), vp.z(), centroid.x(), centroid.y(), centroid.z(), 0, -1, 0);
    viewer.spinOnce (50);
    viewer.saveScreenshot (shot);
    std::cout << "screenshot " << shot << "\n";
#else
    std::cerr << "error: built without PCL visualization; no screenshot\n";
    return 1;
#endif
  }
  if (found.empty()) {
    std::cerr << "no model recognised in " << scene_path << "\n";
    return 1;
  }
  return 0;
}

int
main (int argc, char** argv)
{
  return apps::guardedMain (argc, argv, run);
}
