// MeshSaliencyKeypoint is a thin PCL-style layer: it must give exactly the detector's
// keypoints (same vertices, same order) and fail visibly on bad input.
#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/keypoints/mesh_saliency_keypoint.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <pcl/conversions.h>

#include <gtest/gtest.h>

using namespace pcl_mchmm;

namespace {

/// Checks the class against MeshSaliencyDetector on the same mesh and settings.
void
expectSameAsDetector (const pcl::PolygonMesh::ConstPtr& polygon_mesh,
                      const keypoints::SaliencySettings& settings)
{
  MeshSaliencyKeypoint detector;
  detector.setInputMesh (polygon_mesh);
  detector.setSaliencySettings (settings);
  MeshSaliencyKeypoint::PointCloudOut keypoints;
  detector.compute (keypoints);

  mesh::TriangleMesh mesh;
  ASSERT_TRUE (io::toTriangleMesh (*polygon_mesh, mesh));
  keypoints::SaliencyResult expected;
  ASSERT_TRUE (keypoints::MeshSaliencyDetector (settings).compute (mesh, expected));
  ASSERT_FALSE (expected.keypoints.empty());

  const auto indices = detector.getKeypointsIndices();
  ASSERT_EQ (indices->indices.size(), expected.keypoints.size());
  ASSERT_EQ (keypoints.size(), expected.keypoints.size());
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2 (polygon_mesh->cloud, cloud);
  for (std::size_t k = 0; k < keypoints.size(); ++k) {
    EXPECT_EQ (indices->indices[k], expected.keypoints[k]);
    // The keypoint is the input vertex itself.
    EXPECT_EQ (keypoints[k].getVector3fMap(),
               cloud[indices->indices[k]].getVector3fMap());
  }
  EXPECT_EQ (detector.getSaliency().saliency, expected.saliency);
}

} // namespace

TEST (MeshSaliencyKeypoint, SameKeypointsAsTheDetectorOnABumpySphere)
{
  auto polygon_mesh = pcl::make_shared<pcl::PolygonMesh>();
  io::fromTriangleMesh (mesh::makeBumpySphere (1.0, 4, 6, 0.15, 7), *polygon_mesh);
  keypoints::SaliencySettings settings;
  settings.support_radius = 0.3;
  settings.num_threads = 2;
  expectSameAsDetector (polygon_mesh, settings);
}

TEST (MeshSaliencyKeypoint, SameKeypointsAsTheDetectorOnARealMesh)
{
  const std::string path = dataPath ("models/mushroom.off");
  if (!fileExists (path))
    GTEST_SKIP() << "no " << path;
  auto polygon_mesh = pcl::make_shared<pcl::PolygonMesh>();
  ASSERT_TRUE (io::loadPolygonMesh (path, *polygon_mesh));
  expectSameAsDetector (polygon_mesh, keypoints::SaliencySettings());
}

TEST (MeshSaliencyKeypoint, SettersReachTheDetector)
{
  auto polygon_mesh = pcl::make_shared<pcl::PolygonMesh>();
  io::fromTriangleMesh (mesh::makeBumpySphere (1.0, 4, 6, 0.15, 7), *polygon_mesh);
  MeshSaliencyKeypoint detector;
  detector.setInputMesh (polygon_mesh);
  detector.setRadius (0.3);
  detector.setNumberOfThreads (2);
  EXPECT_EQ (detector.getRadius(), 0.3);
  EXPECT_EQ (detector.getNumberOfThreads(), 2);
  MeshSaliencyKeypoint::PointCloudOut keypoints;
  detector.compute (keypoints);
  EXPECT_FALSE (keypoints.empty());
  EXPECT_DOUBLE_EQ (detector.getSaliency().support_radius, 0.3);
}

TEST (MeshSaliencyKeypoint, BadInputGivesAnEmptyResult)
{
  MeshSaliencyKeypoint detector;
  MeshSaliencyKeypoint::PointCloudOut keypoints;
  keypoints.push_back (pcl::PointXYZ (1, 2, 3)); // stale content must go
  detector.compute (keypoints);                  // no mesh
  EXPECT_TRUE (keypoints.empty());
  EXPECT_TRUE (detector.getKeypointsIndices()->indices.empty());

  detector.setInputMesh (pcl::make_shared<pcl::PolygonMesh>()); // empty mesh
  detector.compute (keypoints);
  EXPECT_TRUE (keypoints.empty());

  auto polygon_mesh = pcl::make_shared<pcl::PolygonMesh>();
  io::fromTriangleMesh (mesh::makeBumpySphere (1.0, 4, 6, 0.15, 7), *polygon_mesh);
  detector.setInputMesh (polygon_mesh);
  keypoints::SaliencySettings bad;
  bad.threshold = 2.0; // outside [0, 1]
  detector.setSaliencySettings (bad);
  detector.compute (keypoints);
  EXPECT_TRUE (keypoints.empty());
  EXPECT_TRUE (detector.getKeypointsIndices()->indices.empty());
}
