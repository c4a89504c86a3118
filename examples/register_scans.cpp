// Registers two partially overlapping range scans (e.g. the Stanford bunny's bun000 and
// bun045): saliency keypoints -> MC-HMM signatures -> one-to-one assignment -> rigid
// RANSAC, in one call for the pair (registration::registerSignaturesMCHMM).
//
// Usage: register_scans SOURCE_SCAN TARGET_SCAN [GROUND_TRUTH.conf]
// With a Stanford .conf the pose is compared with the ground truth, and the program
// fails when the rotation is off by more than 5 degrees.
#include <pcl_mchmm/features/mchmm_estimation.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/keypoints/mesh_saliency_keypoint.h>
#include <pcl_mchmm/mesh/stanford_conf.h>
#include <pcl_mchmm/registration/pairwise_registration.h>

#include <filesystem>
#include <iostream>

namespace {

struct View {
  pcl::PolygonMesh::Ptr mesh{new pcl::PolygonMesh};
  pcl::PointCloud<pcl::PointXYZ>::Ptr keypoints{new pcl::PointCloud<pcl::PointXYZ>};
  std::vector<Eigen::Vector3d> positions;
  pcl::PointCloud<pcl_mchmm::MCHMMSignature>::Ptr signatures{
      new pcl::PointCloud<pcl_mchmm::MCHMMSignature>};
};

bool
describeScan (View& view, double d_K)
{
  // A range scan is open and seen from one side: faces are oriented towards the
  // scanner, not outward.
  pcl_mchmm::mesh::MeshBuildSettings build;
  build.orient_outward = false;
  build.viewpoint = pcl_mchmm::io::RangeScanSettings().viewpoint;
  // Two views share only the keypoints of their overlap, so partial views need more
  // keypoints than a whole model: a lower saliency threshold, a smaller suppression
  // radius and a higher cap (what mchmm_register uses).
  pcl_mchmm::keypoints::SaliencySettings saliency;
  saliency.threshold = 0.02;
  saliency.nms_radius_ratio = 0.2;
  saliency.max_keypoints = 200;
  saliency.support_radius = d_K;
  saliency.num_threads = 2;
  pcl_mchmm::MeshSaliencyKeypoint detector;
  detector.setInputMesh (view.mesh);
  detector.setMeshBuildSettings (build);
  detector.setSaliencySettings (saliency);
  detector.compute (*view.keypoints);

  // Registration uses the first wave's observations (preset v1), with shorter training.
  pcl_mchmm::features::MCHMMSettings settings =
      pcl_mchmm::features::MCHMMSettings::v1();
  settings.hmm.kmeans_restarts = 3;
  settings.hmm.max_iterations = 40;
  pcl_mchmm::MCHMMEstimation<pcl::PointXYZ> mchmm;
  mchmm.setSettings (settings);
  mchmm.setInputMesh (view.mesh);
  mchmm.setMeshBuildSettings (build);
  mchmm.setInputCloud (view.keypoints);
  mchmm.setRadiusSearch (d_K);
  mchmm.setNumberOfThreads (2);
  mchmm.compute (*view.signatures);
  for (const auto& p : *view.keypoints)
    view.positions.push_back (p.getVector3fMap().cast<double>());
  return !view.keypoints->empty() && view.signatures->size() == view.keypoints->size();
}

} // namespace

int
main (int argc, char** argv)
{
  if (argc != 3 && argc != 4) {
    std::cerr << "Usage: " << argv[0]
              << " SOURCE_SCAN TARGET_SCAN [GROUND_TRUTH.conf]\n";
    return 2;
  }
  View source, target;
  std::string error;
  if (!pcl_mchmm::io::loadPolygonMesh (argv[1], *source.mesh, &error) ||
      !pcl_mchmm::io::loadPolygonMesh (argv[2], *target.mesh, &error)) {
    std::cerr << "error: " << error << "\n";
    return 1;
  }
  // One d_K for both views: 5% of the source scan's bounding-box diagonal.
  pcl_mchmm::mesh::TriangleMesh source_mesh;
  if (!pcl_mchmm::io::toTriangleMesh (*source.mesh, source_mesh, {}, &error)) {
    std::cerr << "error: " << error << "\n";
    return 1;
  }
  const double d_K = 0.05 * source_mesh.boundingBoxDiagonal();
  if (!describeScan (source, d_K) || !describeScan (target, d_K)) {
    std::cerr << "error: no keypoints could be described\n";
    return 1;
  }
  std::cout << "d_K " << d_K << ": " << source.keypoints->size() << " and "
            << target.keypoints->size() << " keypoints\n";

  pcl_mchmm::registration::PairwiseRegistrationSettings settings;
  settings.ransac.inlier_threshold = 0.25 * d_K; // tau_in, scan units
  settings.score.prefilter_top_k = 10; // exact scores for the 10 model-closest targets
  settings.score.num_threads = 2;
  pcl_mchmm::registration::PairwiseRegistrationResult result;
  if (!pcl_mchmm::registration::registerSignaturesMCHMM (source.signatures,
                                                         source.positions,
                                                         target.signatures,
                                                         target.positions,
                                                         settings,
                                                         result)) {
    std::cerr << "error: no pose: " << result.message << "\n";
    return 1;
  }
  std::cout << result.candidates.size() << " one-to-one candidates, "
            << result.inliers.size() << " RANSAC inliers\npose (target <- source):\n"
            << result.transformation << "\n";

  if (argc == 4) {
    std::vector<pcl_mchmm::mesh::ScanPose> poses;
    if (!pcl_mchmm::mesh::readStanfordConf (argv[3], poses, &error)) {
      std::cerr << "error: " << error << "\n";
      return 1;
    }
    const auto world = [&] (const char* path) {
      const std::string name = std::filesystem::path (path).filename().string();
      for (const auto& p : poses)
        if (std::filesystem::path (p.file).filename().string() == name)
          return p.scan_to_world.matrix();
      return Eigen::Matrix4d (Eigen::Matrix4d::Zero());
    };
    const Eigen::Matrix4d truth = world (argv[2]).inverse() * world (argv[1]);
    const Eigen::Matrix3d delta =
        result.transformation.topLeftCorner<3, 3>().transpose() *
        truth.topLeftCorner<3, 3>();
    const double degrees =
        std::acos (std::clamp ((delta.trace() - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / M_PI;
    std::cout << "rotation error against the ground truth: " << degrees << " deg\n";
    if (!(degrees < 5.0))
      return 1;
  }
  return 0;
}
