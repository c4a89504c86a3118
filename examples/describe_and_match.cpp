// Describes two meshes and matches them: saliency keypoints -> MC-HMM signatures ->
// correspondences -> optimal one-to-one assignment -> rigid RANSAC.
//
// Usage: describe_and_match SOURCE_MESH TARGET_MESH
// e.g.   describe_and_match tosca/cat0.off tosca/cat1.off
//
// TOSCA poses of one class share their vertex numbering, so the example also counts
// the matches whose target keypoint lies within d_K / 4 of the source keypoint's own
// vertex on the target.
#include <pcl_mchmm/features/mchmm_estimation.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/keypoints/mesh_saliency_keypoint.h>
#include <pcl_mchmm/registration/correspondence_estimation_mchmm.h>
#include <pcl_mchmm/registration/correspondence_rejection_one_to_one_assignment.h>
#include <pcl_mchmm/registration/correspondence_rejection_rigid_ransac.h>

#include <pcl/common/common.h>
#include <pcl/conversions.h>

#include <iostream>

namespace {

using Signatures = pcl::PointCloud<pcl_mchmm::MCHMMSignature>;
using Keypoints = pcl::PointCloud<pcl::PointXYZ>;

/// Keypoints and signatures of one mesh, with the support radius d_K both sides share.
bool
describe (const pcl::PolygonMesh::Ptr& mesh,
          double d_K,
          Keypoints::Ptr& keypoints,
          pcl::PointIndicesConstPtr& vertices,
          Signatures::Ptr& signatures)
{
  keypoints.reset (new Keypoints);
  signatures.reset (new Signatures);
  pcl_mchmm::MeshSaliencyKeypoint detector;
  detector.setInputMesh (mesh);
  detector.setRadius (d_K); // the NMS radius and border margin follow d_K
  detector.setNumberOfThreads (2);
  detector.compute (*keypoints);
  vertices = detector.getKeypointsIndices(); // their vertex indices in the mesh

  pcl_mchmm::MCHMMEstimation<pcl::PointXYZ> mchmm; // a pcl::Feature
  mchmm.setInputMesh (mesh);                       // search surface + polygons
  mchmm.setInputCloud (keypoints);                 // where to describe
  mchmm.setRadiusSearch (d_K);                     // support radius, mesh units
  mchmm.setNumberOfThreads (2);
  mchmm.compute (*signatures); // NaN signature + is_dense = false when invalid
  return !keypoints->empty() && signatures->size() == keypoints->size();
}

} // namespace

int
main (int argc, char** argv)
{
  if (argc != 3) {
    std::cerr << "Usage: " << argv[0] << " SOURCE_MESH TARGET_MESH\n";
    return 2;
  }
  pcl::PolygonMesh::Ptr source (new pcl::PolygonMesh), target (new pcl::PolygonMesh);
  std::string error;
  if (!pcl_mchmm::io::loadPolygonMesh (argv[1], *source, &error) ||
      !pcl_mchmm::io::loadPolygonMesh (argv[2], *target, &error)) {
    std::cerr << "error: " << error << "\n";
    return 1;
  }
  // One d_K for both meshes: 5% of the source's bounding-box diagonal.
  pcl::PointCloud<pcl::PointXYZ> source_vertices;
  pcl::fromPCLPointCloud2 (source->cloud, source_vertices);
  pcl::PointXYZ lo, hi;
  pcl::getMinMax3D (source_vertices, lo, hi);
  const double d_K = 0.05 * (hi.getVector3fMap() - lo.getVector3fMap()).norm();

  Keypoints::Ptr source_keypoints, target_keypoints;
  pcl::PointIndicesConstPtr source_vertex, target_vertex;
  Signatures::Ptr source_signatures, target_signatures;
  if (!describe (source, d_K, source_keypoints, source_vertex, source_signatures) ||
      !describe (target, d_K, target_keypoints, target_vertex, target_signatures)) {
    std::cerr << "error: no keypoints could be described\n";
    return 1;
  }
  std::cout << "d_K " << d_K << ": " << source_keypoints->size() << " and "
            << target_keypoints->size() << " keypoints\n";

  pcl_mchmm::registration::CorrespondenceEstimationMCHMM matcher;
  matcher.setInputSource (source_signatures);
  matcher.setInputTarget (target_signatures);
  matcher.setScoreType (pcl_mchmm::hmm::ScoreType::JuangRabiner);
  matcher.setNumberOfThreads (2);
  pcl::Correspondences candidates; // .distance: lower is better
  matcher.determineTopKCorrespondences (candidates, 5);

  pcl::Correspondences one_to_one, inliers;
  pcl_mchmm::registration::CorrespondenceRejectorOneToOneAssignment assignment;
  assignment.getRemainingCorrespondences (candidates, one_to_one);

  pcl_mchmm::registration::CorrespondenceRejectorRigidRANSAC ransac;
  ransac.setInputSource (source_keypoints);
  ransac.setInputTarget (target_keypoints);
  ransac.setInlierThreshold (0.25 * d_K); // tau_in, mesh units: no default fits all
  ransac.getRemainingCorrespondences (one_to_one, inliers);
  const Eigen::Matrix4f pose = ransac.getBestTransformation(); // target ~ pose * source
  std::cout << candidates.size() << " candidates, " << one_to_one.size()
            << " one-to-one, RANSAC " << inliers.size() << " inliers\n";

  // TOSCA: the same vertex on the target is the true correspondent.
  pcl::PointCloud<pcl::PointXYZ> target_vertices;
  pcl::fromPCLPointCloud2 (target->cloud, target_vertices);
  int correct = 0;
  if (target_vertices.size() == source_vertices.size())
    for (const auto& c : one_to_one) {
      const auto& twin = target_vertices[source_vertex->indices[c.index_query]];
      correct +=
          ((*target_keypoints)[c.index_match].getVector3fMap() - twin.getVector3fMap())
              .norm() < 0.25 * d_K;
    }
  std::cout << correct << " of " << one_to_one.size()
            << " one-to-one matches within d_K/4 of the true vertex\n";
  if (inliers.empty()) {
    std::cerr << "error: RANSAC found no pose\n";
    return 1;
  }
  std::cout << "pose (target <- source):\n" << pose << "\n";
  return 0;
}
