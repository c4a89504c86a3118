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
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>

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
  // An unorganized cloud without faces is triangulated; a line of points has no
  // surface to give, and the message says what the file was.
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (int i = 0; i < 10; ++i)
    cloud.emplace_back (i, 0.5f * i, 0.f);
  pcl::io::savePCDFileBinary (temp ("cloud.pcd"), cloud);
  mesh::TriangleMesh line;
  EXPECT_FALSE (io::loadTriangleMesh (temp ("cloud.pcd"), line, &error));
  EXPECT_NE (error.find ("cloud.pcd"), std::string::npos) << error;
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

namespace {

/// n points spread evenly over the sphere |x - center| = radius (Fibonacci lattice).
pcl::PointCloud<pcl::PointXYZ>
sphereCloud (int n, double radius, const Eigen::Vector3d& center)
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  const double golden = M_PI * (3.0 - std::sqrt (5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n, r = std::sqrt (1.0 - z * z);
    const Eigen::Vector3d p =
        center + radius * Eigen::Vector3d (
                              r * std::cos (golden * i), r * std::sin (golden * i), z);
    cloud.emplace_back (static_cast<float> (p.x()),
                        static_cast<float> (p.y()),
                        static_cast<float> (p.z()));
  }
  return cloud;
}

} // namespace

TEST (PointCloudIO, SphereCloudTriangulatesToTheSphere)
{
  // 4,000 points on a sphere of radius 2 (spacing ~0.11): the mesh's vertices are the
  // points, so they lie on the sphere up to float rounding, and its area is 4 pi r^2 up
  // to the chords (a convex inscribed mesh has (edge / r)^2 / 12 < 0.1% less) and the
  // few non-Delaunay folds greedy projection leaves (measured: +0.3%). Tolerance: 2%.
  const double radius = 2.0;
  const Eigen::Vector3d center (10.0, -3.0, 1.0);
  const auto cloud = sphereCloud (4000, radius, center);
  pcl::PolygonMesh polygon_mesh;
  std::string error, summary;
  ASSERT_TRUE (io::triangulatePointCloud (cloud, polygon_mesh, {}, &error, &summary))
      << error;
  EXPECT_NE (summary.find ("greedy projection"), std::string::npos) << summary;
  mesh::TriangleMesh tm;
  ASSERT_TRUE (io::toTriangleMesh (polygon_mesh, tm, {}, &error)) << error;
  // No voxel grid: vertex i is point i.
  ASSERT_EQ (tm.numVertices(), 4000);
  double worst = 0.0;
  for (int v = 0; v < tm.numVertices(); ++v) {
    worst = std::max (worst, std::abs ((tm.vertex (v) - center).norm() - radius));
    EXPECT_LT ((tm.vertex (v) - cloud[v].getVector3fMap().cast<double>()).norm(),
               1e-12);
  }
  EXPECT_LT (worst, 1e-5);
  const double sphere_area = 4.0 * M_PI * radius * radius;
  std::cout << "sphere cloud: " << tm.numFaces() << " triangles, area "
            << tm.totalArea() << " vs 4 pi r^2 = " << sphere_area << "\n";
  EXPECT_NEAR (tm.totalArea() / sphere_area, 1.0, 0.02);
  // A closed surface over every point (Euler: F = 2 V - 4 for a sphere), with the
  // faces outward once oriented.
  EXPECT_EQ (tm.diagnostics().isolated_vertices, 0u);
  EXPECT_EQ (tm.diagnostics().boundary_edges, 0u);
  EXPECT_EQ (tm.numFaces(), 2 * tm.numVertices() - 4);
  int outward = 0;
  for (int f = 0; f < tm.numFaces(); ++f) {
    const auto& face = tm.face (f);
    const Eigen::Vector3d c =
        (tm.vertex (face[0]) + tm.vertex (face[1]) + tm.vertex (face[2])) / 3.0;
    outward += tm.faceNormals()[f].dot (c - center) > 0.0;
  }
  EXPECT_GT (outward, 0.99 * tm.numFaces());
}

TEST (PointCloudIO, FilesOfAllThreeKindsTakeTheirOwnPath)
{
  std::string error, note;
  io::MeshSource source;
  pcl::PolygonMesh m;
  // An unorganized cloud file: greedy projection, with a note saying so.
  const auto sphere = sphereCloud (2000, 1.0, Eigen::Vector3d::Zero());
  pcl::io::savePCDFileBinary (temp ("sphere_cloud.pcd"), sphere);
  ASSERT_TRUE (io::loadPolygonMesh (
      temp ("sphere_cloud.pcd"), m, &error, &source, {}, {}, &note))
      << error;
  EXPECT_EQ (source, io::MeshSource::PointCloud);
  EXPECT_NE (note.find ("unorganized point cloud"), std::string::npos) << note;
  EXPECT_GT (m.polygons.size(), 3000u);
  mesh::TriangleMesh tm;
  ASSERT_TRUE (io::loadTriangleMesh (temp ("sphere_cloud.pcd"), tm, &error)) << error;
  EXPECT_NEAR (tm.totalArea() / (4.0 * M_PI), 1.0, 0.02);
  // The voxel grid thins it (the spacing becomes the leaf).
  io::PointCloudSettings thinned;
  thinned.voxel_size = 0.15;
  ASSERT_TRUE (io::triangulatePointCloud (sphere, m, thinned, &error)) << error;
  EXPECT_LT (m.cloud.width * m.cloud.height, 1000u);

  // An organized cloud (a 12 x 8 grid of a plane, spacing 0.1) still takes the
  // range-grid path: 2 triangles per cell.
  pcl::PointCloud<pcl::PointXYZ> grid (12, 8);
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 12; ++c)
      grid.at (c, r) = pcl::PointXYZ (0.1f * c, 0.1f * r, 1.0f);
  pcl::io::savePCDFileBinary (temp ("organized.pcd"), grid);
  ASSERT_TRUE (
      io::loadPolygonMesh (temp ("organized.pcd"), m, &error, &source, {}, {}, &note))
      << error;
  EXPECT_EQ (source, io::MeshSource::RangeScan);
  EXPECT_EQ (m.polygons.size(), 2u * 11u * 7u);
  EXPECT_NE (note.find ("range scan"), std::string::npos) << note;
  // A mesh file: no note.
  ASSERT_TRUE (io::savePolygonMesh (temp ("sphere.ply"), m, &error)) << error;
  ASSERT_TRUE (
      io::loadPolygonMesh (temp ("sphere.ply"), m, &error, &source, {}, {}, &note))
      << error;
  EXPECT_EQ (source, io::MeshSource::Surface);
  EXPECT_TRUE (note.empty());
}

TEST (PointCloudIO, EmptyAndNonFiniteCloudsAreClearErrors)
{
  pcl::PolygonMesh m;
  std::string error;
  const pcl::PointCloud<pcl::PointXYZ> empty;
  EXPECT_FALSE (io::triangulatePointCloud (empty, m, {}, &error));
  EXPECT_NE (error.find ("0 finite points"), std::string::npos) << error;
  EXPECT_TRUE (m.polygons.empty());

  pcl::PointCloud<pcl::PointXYZ> nan_only;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 50; ++i)
    nan_only.emplace_back (nan, nan, nan);
  nan_only.is_dense = false;
  // Without an error string the reason goes to PCL_ERROR, with the function's name.
  ::testing::internal::CaptureStderr();
  EXPECT_FALSE (io::triangulatePointCloud (nan_only, m));
  const std::string logged = ::testing::internal::GetCapturedStderr();
  EXPECT_NE (logged.find ("[pcl_mchmm::io::triangulatePointCloud]"), std::string::npos)
      << logged;
  EXPECT_NE (logged.find ("0 finite points"), std::string::npos) << logged;

  // The same from a file, with the file named.
  pcl::io::savePCDFileBinary (temp ("nan_only.pcd"), nan_only);
  EXPECT_FALSE (io::loadPolygonMesh (temp ("nan_only.pcd"), m, &error));
  EXPECT_NE (error.find ("nan_only.pcd"), std::string::npos) << error;
  EXPECT_NE (error.find ("unorganized point cloud"), std::string::npos) << error;
  EXPECT_NE (error.find ("finite"), std::string::npos) << error;

  // All points at one place: no spacing.
  pcl::PointCloud<pcl::PointXYZ> same (20, 1, pcl::PointXYZ (1.f, 2.f, 3.f));
  EXPECT_FALSE (io::triangulatePointCloud (same, m, {}, &error));
  EXPECT_NE (error.find ("coincide"), std::string::npos) << error;
  // Bad settings.
  io::PointCloudSettings bad;
  bad.voxel_size = -1.0;
  EXPECT_FALSE (io::triangulatePointCloud (
      sphereCloud (100, 1.0, Eigen::Vector3d::Zero()), m, bad, &error));
  EXPECT_NE (error.find ("PointCloudSettings"), std::string::npos) << error;
}

TEST (PointCloudIO, UwaChefCloudLoads)
{
  const std::string path = dataPath ("uwa/chef.pcd");
  if (!fileExists (path))
    GTEST_SKIP() << path << " not found (set PCL_MCHMM_DATA_DIR)";
  mesh::TriangleMesh tm;
  std::string error, note;
  ASSERT_TRUE (io::loadTriangleMesh (path, tm, &error, {}, {}, &note)) << error;
  std::cout << path << ": " << note << "\n";
  // 5,092 points, all finite: every vertex is a point of the file, most in triangles.
  EXPECT_LE (tm.numVertices(), 5092);
  EXPECT_GT (tm.numVertices(), 5000);
  EXPECT_GT (tm.numFaces(), 8000);
  EXPECT_LT (tm.diagnostics().isolated_vertices, 0.05 * tm.numVertices());
}
