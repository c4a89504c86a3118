#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/keypoints/mesh_saliency_keypoint.h>

#include <pcl/console/print.h>

namespace pcl_mchmm {

void
MeshSaliencyKeypoint::compute (PointCloudOut& output)
{
  output.clear();
  output.is_dense = true;
  result_ = keypoints::SaliencyResult();
  keypoints_indices_ = pcl::make_shared<pcl::PointIndices>();
  if (!input_mesh_) {
    PCL_ERROR ("[pcl_mchmm::MeshSaliencyKeypoint::compute] No input mesh given "
               "(setInputMesh).\n");
    return;
  }
  mesh::TriangleMesh mesh;
  std::string error;
  if (!io::toTriangleMesh (*input_mesh_, mesh, build_settings_, &error)) {
    PCL_ERROR ("[pcl_mchmm::MeshSaliencyKeypoint::compute] %s\n", error.c_str());
    return;
  }
  if (!keypoints::MeshSaliencyDetector (settings_).compute (mesh, result_, &error)) {
    PCL_ERROR ("[pcl_mchmm::MeshSaliencyKeypoint::compute] %s\n", error.c_str());
    return;
  }
  // TriangleMesh keeps the cloud's vertex order, so its indices are the cloud's.
  for (const int v : result_.keypoints) {
    keypoints_indices_->indices.push_back (v);
    const Eigen::Vector3d& p = mesh.vertex (v);
    output.push_back (pcl::PointXYZ (static_cast<float> (p.x()),
                                     static_cast<float> (p.y()),
                                     static_cast<float> (p.z())));
  }
}

} // namespace pcl_mchmm
