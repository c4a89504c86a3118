#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/mesh/stanford_conf.h>

#include <pcl/common/transforms.h>
#include <pcl/io/pcd_io.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/conversions.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

using namespace pcl_mchmm;

namespace {

std::string
temp (const std::string& name)
{
  return ::testing::TempDir() + name;
}

pcl::PointCloud<pcl::PointXYZ>
verticesOf (const pcl::PolygonMesh& mesh)
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2 (mesh.cloud, cloud);
  return cloud;
}

} // namespace

TEST (MeshIO, RoundTripsThroughPlyObjAndOff)
{
  const mesh::TriangleMesh sphere = mesh::makeBumpySphere (1.0, 2, 4, 0.2, 5);
  pcl::PolygonMesh polygon_mesh;
  io::fromTriangleMesh (sphere, polygon_mesh);
  for (const std::string ext : {".ply", ".obj", ".off"}) {
    const std::string path = temp ("roundtrip" + ext);
    std::string error;
    ASSERT_TRUE (io::savePolygonMesh (path, polygon_mesh, &error))
        << ext << ": " << error;
    mesh::TriangleMesh back;
    ASSERT_TRUE (io::loadTriangleMesh (path, back, &error)) << ext << ": " << error;
    ASSERT_EQ (back.numVertices(), sphere.numVertices()) << ext;
    ASSERT_EQ (back.numFaces(), sphere.numFaces()) << ext;
    double max_error = 0.0;
    for (int v = 0; v < sphere.numVertices(); ++v)
      max_error = std::max (max_error, (back.vertex (v) - sphere.vertex (v)).norm());
    // PLY and OFF keep float precision; PCL's OBJ writer prints about 5 significant
    // digits.
    const double tolerance = ext == std::string (".obj") ? 1e-4 : 1e-6;
    EXPECT_LT (max_error, tolerance) << ext;
    EXPECT_NEAR (back.totalArea(), sphere.totalArea(), 10 * tolerance) << ext;
    std::remove (path.c_str());
  }
}

TEST (MeshIO, ClearErrorsOnBadFiles)
{
  pcl::PolygonMesh m;
  std::string error;
  EXPECT_FALSE (io::loadPolygonMesh ("/nonexistent/x.ply", m, &error));
  EXPECT_NE (error.find ("/nonexistent/x.ply"), std::string::npos);
  EXPECT_FALSE (io::loadPolygonMesh (temp ("x.stl"), m, &error));
  EXPECT_NE (error.find ("unknown mesh format"), std::string::npos);
  // A truncated PLY (header promises more than the body holds).
  {
    std::ofstream out (temp ("truncated.ply"));
    out << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float "
           "y\n"
           "property float z\nelement face 1\nproperty list uchar int "
           "vertex_indices\nend_header\n"
           "0 0 0\n1 0 0\n";
  }
  EXPECT_FALSE (io::loadPolygonMesh (temp ("truncated.ply"), m, &error));
  EXPECT_TRUE (m.polygons.empty());
  // An unorganized cloud without faces needs a reconstruction first.
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (int i = 0; i < 10; ++i)
    cloud.emplace_back (i, 0.5f * i, 0.f);
  pcl::io::savePCDFileBinary (temp ("cloud.pcd"), cloud);
  EXPECT_FALSE (io::loadPolygonMesh (temp ("cloud.pcd"), m, &error));
  EXPECT_NE (error.find ("unorganized"), std::string::npos);
  mesh::TriangleMesh tm;
  EXPECT_FALSE (
      io::toTriangleMesh (pcl::PolygonMesh(), tm, mesh::MeshBuildSettings(), &error));
}

TEST (MeshIO, OrganizedGridIsTriangulatedSkippingHolesAndDepthJumps)
{
  // A 30 x 20 grid at z = 0 with a hole and a step of 1.0 between columns 14 and 15.
  pcl::PointCloud<pcl::PointXYZ> grid (30, 20);
  for (int r = 0; r < 20; ++r)
    for (int c = 0; c < 30; ++c) {
      auto& p = grid.at (c, r);
      p.x = 0.01f * c;
      p.y = 0.01f * r;
      p.z = c < 15 ? 0.f : 1.f;
      if (r >= 5 && r < 8 && c >= 3 && c < 6)
        p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
    }
  pcl::PolygonMesh m;
  std::vector<int> cells;
  std::string error;
  ASSERT_TRUE (
      io::triangulateOrganizedCloud (grid, m, io::RangeScanSettings(), &error, &cells))
      << error;
  const auto vertices = verticesOf (m);
  EXPECT_EQ (vertices.size(), 30u * 20u - 9u);
  EXPECT_EQ (cells.size(), vertices.size());
  // Two sheets of 14 x 19 quads, two triangles each; the 16 quads touching the 3 x 3
  // hole lose their triangles except the 4 corner quads, which keep the one triangle on
  // their three valid cells.
  EXPECT_EQ (m.polygons.size(), 2u * (14 * 19 - 16) + 4u + 2u * (14 * 19));
  for (const auto& poly : m.polygons) {
    float zmin = 10.f, zmax = -10.f;
    for (auto idx : poly.vertices) {
      zmin = std::min (zmin, vertices[idx].z);
      zmax = std::max (zmax, vertices[idx].z);
    }
    EXPECT_EQ (zmin, zmax) << "a triangle crosses the depth jump";
  }
  mesh::TriangleMesh tm;
  mesh::MeshBuildSettings build;
  build.orient_outward = false;
  build.viewpoint = Eigen::Vector3d (0, 0, 100);
  ASSERT_TRUE (io::toTriangleMesh (m, tm, build, &error)) << error;
  EXPECT_EQ (tm.numComponents(), 2);
  for (const auto& n : tm.faceNormals())
    EXPECT_GT (n.z(), 0.999); // towards the sensor
}

TEST (MeshIO, StanfordBunnyScansMeshAndRegisterWithTheirConf)
{
  const std::string dir = dataPath ("stanford/bunny/");
  if (!fileExists (dir + "bun000.ply"))
    GTEST_SKIP() << "data not found: " << dir << " (set PCL_MCHMM_DATA_DIR)";
  std::vector<mesh::ScanPose> poses;
  std::string error;
  ASSERT_TRUE (mesh::readStanfordConf (dir + "bun.conf", poses, &error)) << error;
  ASSERT_EQ (poses.size(), 10u);
  auto pose_of = [&] (const std::string& file) {
    for (const auto& p : poses)
      if (p.file == file)
        return p.scan_to_world;
    ADD_FAILURE() << file << " not in bun.conf";
    return Eigen::Isometry3d::Identity();
  };

  pcl::PolygonMesh scan0, scan45;
  io::MeshSource source;
  ASSERT_TRUE (io::loadPolygonMesh (dir + "bun000.ply", scan0, &error, &source))
      << error;
  EXPECT_EQ (source, io::MeshSource::RangeScan);
  ASSERT_TRUE (io::loadPolygonMesh (dir + "bun045.ply", scan45, &error)) << error;
  const auto cloud0 = verticesOf (scan0);
  // 40,256 valid cells; the few isolated ones (no valid neighbour within the depth-jump
  // gate) are dropped.
  EXPECT_GT (cloud0.size(), 0.99 * 40256);
  EXPECT_LE (cloud0.size(), 40256u);
  EXPECT_GT (scan0.polygons.size(), 70000u);

  mesh::TriangleMesh tm;
  ASSERT_TRUE (io::loadTriangleMesh (dir + "bun000.ply", tm, &error)) << error;
  // The scan spacing is about 0.5 mm (edges include the quad diagonals).
  EXPECT_GT (tm.meanEdgeLength(), 0.0005);
  EXPECT_LT (tm.meanEdgeLength(), 0.0012);
  int towards = 0;
  for (const auto& n : tm.faceNormals())
    towards += n.z() > 0.0;
  EXPECT_GT (towards, 0.95 * tm.numFaces());

  // The registration check of the issue: median distance bun045 -> bun000 below 1 mm
  // after bun.conf.
  pcl::PointCloud<pcl::PointXYZ> world0, world45;
  pcl::transformPointCloud (
      cloud0, world0, pose_of ("bun000.ply").matrix().cast<float>());
  pcl::transformPointCloud (
      verticesOf (scan45), world45, pose_of ("bun045.ply").matrix().cast<float>());
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud (world0.makeShared());
  std::vector<float> distances;
  pcl::Indices nn (1);
  std::vector<float> d2 (1);
  for (const auto& p : world45) {
    tree.nearestKSearch (p, 1, nn, d2);
    distances.push_back (std::sqrt (d2[0]));
  }
  std::nth_element (
      distances.begin(), distances.begin() + distances.size() / 2, distances.end());
  const float median = distances[distances.size() / 2];
  EXPECT_LT (median, 0.001f);
  RecordProperty ("median_bun045_to_bun000_mm", std::to_string (1000.0 * median));
  // The naive convention (R p + t) must be far off: the test would not catch a wrong
  // reading otherwise.
  Eigen::Isometry3d naive = pose_of ("bun045.ply");
  naive.linear() = naive.linear().transpose().eval();
  pcl::transformPointCloud (verticesOf (scan45), world45, naive.matrix().cast<float>());
  distances.clear();
  for (const auto& p : world45) {
    tree.nearestKSearch (p, 1, nn, d2);
    distances.push_back (std::sqrt (d2[0]));
  }
  std::nth_element (
      distances.begin(), distances.begin() + distances.size() / 2, distances.end());
  EXPECT_GT (distances[distances.size() / 2], 0.003f);
}
