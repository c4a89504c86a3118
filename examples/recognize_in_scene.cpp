// Recognises a model in a cluttered scan by fitting (e.g. the UWA Chef in scene rs1,
// both point clouds in metres): the two clouds are triangulated on one voxel grid, the
// model is described once, then the scene's keypoints are matched to it, a rigid RANSAC
// proposes poses and ICP plus a visibility check accept or reject them
// (recognition::RecognitionByFitting).
//
// Usage: recognize_in_scene MODEL SCENE [SUPPORT_RADIUS [VOXEL]]
// SUPPORT_RADIUS d_K (default 0.03, scene units) and VOXEL (default 0.004) suit the
// UWA scans; the scanner is at the scene's origin. Fails when nothing is recognised.
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/recognition/recognition_by_fitting.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

int
main (int argc, char** argv)
{
  using namespace pcl_mchmm;
  if (argc < 3) {
    std::cerr << "usage: recognize_in_scene MODEL SCENE [SUPPORT_RADIUS [VOXEL]]\n";
    return 2;
  }
  const std::string model_path = argv[1], scene_path = argv[2];
  recognition::RecognitionSettings settings;
  settings.support_radius = argc > 3 ? std::stod (argv[3]) : 0.03;
  const double voxel = argc > 4 ? std::stod (argv[4]) : 0.004;
  // A model triangulated from a cloud already has the scan's sampling: describe it as
  // it is rather than splitting its facets.
  settings.model_max_edge_ratio = 0.0;

  // One voxel grid for both, so model and scene have the same sampling. The model is a
  // whole object (faces outward); the scene is one scan (faces towards the scanner).
  io::PointCloudSettings model_cloud;
  model_cloud.voxel_size = voxel;
  io::PointCloudSettings scene_cloud = model_cloud;
  scene_cloud.viewpoint = settings.verification.viewpoint;
  scene_cloud.orient_towards_viewpoint = true;
  auto model = std::make_shared<mesh::TriangleMesh>();
  auto scene = std::make_shared<mesh::TriangleMesh>();
  std::string error;
  if (!io::loadTriangleMesh (model_path, *model, &error, {}, model_cloud) ||
      !io::loadTriangleMesh (scene_path, *scene, &error, {}, scene_cloud)) {
    std::cerr << "error: " << error << "\n";
    return 1;
  }

  recognition::RecognitionByFitting recognizer;
  recognizer.setSettings (settings);
  const std::string name = std::filesystem::path (model_path).stem().string();
  std::vector<recognition::RecognitionHypothesis> found;
  if (!recognizer.addModel (name, model, &error) ||
      !recognizer.setScene (scene, &error) || !recognizer.recognize (found, &error)) {
    std::cerr << "error: " << error << "\n";
    return 1;
  }
  std::cout << scene_path << ": " << found.size() << " model(s) recognised\n";
  for (const auto& h : found)
    std::cout << "  " << h.name << ": " << h.pose_inliers << " RANSAC inliers of "
              << h.correspondences << " pairs, visible fraction "
              << h.verification.visible_fraction << "\n  pose (model -> scene):\n"
              << h.pose << "\n";
  return found.empty() ? 1 : 0;
}
