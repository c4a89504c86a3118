#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/mesh/off_io.h>
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/mesh/stanford_conf.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

using namespace pcl_mchmm::mesh;

TEST (OFF, ParsesCommentsBlankLinesPolygonsAndColours)
{
  const std::string text = "# a comment\n\nOFF\n# counts follow\n4 2 0\n"
                           "0 0 0\n1 0 0  # trailing comment\n1 1 0\n\n0 1 0\n"
                           "3 0 1 2 255 0 0\n4 0 1 2 3\n";
  PolygonSoup soup;
  std::string error;
  ASSERT_TRUE (parseOFF (text, soup, &error)) << error;
  ASSERT_EQ (soup.vertices.size(), 4u);
  ASSERT_EQ (soup.polygons.size(), 2u);
  EXPECT_EQ (soup.polygons[0], (std::vector<int>{0, 1, 2}));
  EXPECT_EQ (soup.polygons[1], (std::vector<int>{0, 1, 2, 3}));
  EXPECT_DOUBLE_EQ (soup.vertices[2].y(), 1.0);
}

TEST (OFF, ColouredVariantIgnoresTheExtras)
{
  PolygonSoup soup;
  std::string error;
  ASSERT_TRUE (parseOFF (
      "COFF\n3 1 0\n0 0 0 192 192 192 255\n1 0 0 1 2 3 4\n0 1 0 5 6 7 8\n3 0 1 2\n",
      soup,
      &error))
      << error;
  EXPECT_EQ (soup.vertices[1], Eigen::Vector3d (1, 0, 0));
  EXPECT_EQ (soup.polygons[0], (std::vector<int>{0, 1, 2}));
}

TEST (OFF, CountsOnTheKeywordLine)
{
  PolygonSoup soup;
  ASSERT_TRUE (parseOFF ("OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", soup));
  EXPECT_EQ (soup.polygons.size(), 1u);
}

TEST (OFF, ErrorsCarryTheLineNumber)
{
  PolygonSoup soup;
  std::string error;
  EXPECT_FALSE (parseOFF ("", soup, &error, "x.off"));
  EXPECT_NE (error.find ("empty"), std::string::npos);
  EXPECT_FALSE (parseOFF ("PLY\n", soup, &error, "x.off"));
  EXPECT_NE (error.find ("x.off:1:"), std::string::npos);
  EXPECT_FALSE (parseOFF ("4OFF\n1 0 0\n", soup, &error, "x.off"));
  EXPECT_NE (error.find ("not supported"), std::string::npos);
  // Truncated vertex list: the error names the line where the input ended.
  EXPECT_FALSE (parseOFF ("OFF\n3 1 0\n0 0 0\n1 0 0\n", soup, &error, "x.off"));
  EXPECT_NE (error.find ("truncated"), std::string::npos) << error;
  EXPECT_NE (error.find ("vertex 2 of 3"), std::string::npos) << error;
  EXPECT_FALSE (
      parseOFF ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n", soup, &error, "x.off"));
  EXPECT_NE (error.find ("face 0 ends early"), std::string::npos) << error;
  EXPECT_FALSE (parseOFF (
      "OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", soup, &error, "x.off"));
  EXPECT_NE (error.find ("x.off:4:"), std::string::npos) << error;
  EXPECT_FALSE (
      parseOFF ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n", soup, &error, "x.off"));
  EXPECT_NE (error.find ("x.off:6:"), std::string::npos) << error;
  EXPECT_FALSE (
      parseOFF ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", soup, &error, "x.off"));
  EXPECT_NE (error.find ("at least 3"), std::string::npos) << error;
  EXPECT_FALSE (parseOFF ("OFF\n-3 1 0\n", soup, &error, "x.off"));
  EXPECT_FALSE (readOFF ("/nonexistent/file.off", soup, &error));
  EXPECT_NE (error.find ("cannot open"), std::string::npos);
}

TEST (OFF, WriteReadRoundTripIsExact)
{
  const TriangleMesh sphere = makeBumpySphere (1.3, 2, 5, 0.2, 3);
  PolygonSoup soup;
  soup.vertices = sphere.vertices();
  for (const auto& f : sphere.faces())
    soup.polygons.push_back ({f[0], f[1], f[2]});
  const std::string path = ::testing::TempDir() + "roundtrip.off";
  std::string error;
  ASSERT_TRUE (writeOFF (path, soup, &error)) << error;
  PolygonSoup back;
  ASSERT_TRUE (readOFF (path, back, &error)) << error;
  ASSERT_EQ (back.vertices.size(), soup.vertices.size());
  for (std::size_t i = 0; i < soup.vertices.size(); ++i)
    EXPECT_EQ (back.vertices[i], soup.vertices[i]);
  EXPECT_EQ (back.polygons, soup.polygons);
  std::remove (path.c_str());
}

TEST (OFF, ReadsToscaWithItsKnownQuirks)
{
  const std::string path = pcl_mchmm::dataPath ("tosca/david0.off");
  if (!pcl_mchmm::fileExists (path))
    GTEST_SKIP() << "data not found: " << path << " (set PCL_MCHMM_DATA_DIR)";
  PolygonSoup soup;
  std::string error;
  ASSERT_TRUE (readOFF (path, soup, &error)) << error;
  EXPECT_EQ (soup.vertices.size(), 52565u);
  TriangleMesh mesh;
  ASSERT_TRUE (mesh.build (soup.vertices, soup.polygons, MeshBuildSettings(), &error))
      << error;
  // Counted independently (a plain Python edge count over the file): 157,598 edges of
  // which 100 are boundary edges, mean edge length 0.4729. The data README's "270
  // boundary edges, mean edge 1.0" does not match this file; its 170 inconsistently
  // wound edges and diagonal of 235 do.
  EXPECT_EQ (mesh.numEdges(), 157598);
  EXPECT_EQ (mesh.diagnostics().boundary_edges, 100u);
  EXPECT_EQ (mesh.diagnostics().inconsistent_edges, 170u);
  EXPECT_NEAR (mesh.boundingBoxDiagonal(), 235.0, 1.0);
  EXPECT_NEAR (mesh.meanEdgeLength(), 0.47288, 1e-4);
  // After repair, every interior edge is consistently wound.
  std::size_t inconsistent = 0;
  for (int e = 0; e < mesh.numEdges(); ++e) {
    if (mesh.edgeFaces().degree (e) != 2)
      continue;
    const int a = mesh.edges()[e][0], b = mesh.edges()[e][1];
    int forward = 0;
    for (const int* f = mesh.edgeFaces().begin (e); f != mesh.edgeFaces().end (e); ++f)
      for (int k = 0; k < 3; ++k)
        forward += mesh.face (*f)[k] == a && mesh.face (*f)[(k + 1) % 3] == b;
    inconsistent += forward != 1;
  }
  EXPECT_EQ (inconsistent, 0u);
}

TEST (StanfordConf, ReadsPosesWithTheVerifiedConvention)
{
  const std::string dir = ::testing::TempDir();
  const std::string path = dir + "test.conf";
  {
    std::ofstream out (path);
    out << "camera 0 0 0 0 0 0 1\n\nbmesh a.ply 1 2 3 0 0 0 1\n"
        << "bmesh b.ply 0 0 0 0 0 0.7071067811865476 0.7071067811865476\n";
  }
  std::vector<ScanPose> poses;
  std::string error;
  ASSERT_TRUE (readStanfordConf (path, poses, &error)) << error;
  ASSERT_EQ (poses.size(), 2u);
  EXPECT_EQ (poses[0].file, "a.ply");
  EXPECT_TRUE (poses[0].scan_to_world.linear().isIdentity (1e-15));
  EXPECT_EQ (poses[0].scan_to_world.translation(), Eigen::Vector3d (1, 2, 3));
  // q = 90 degrees about z; p_world = R(q)^T p, so the x axis maps to -y.
  const Eigen::Vector3d x_world = poses[1].scan_to_world * Eigen::Vector3d::UnitX();
  EXPECT_NEAR ((x_world - Eigen::Vector3d (0, -1, 0)).norm(), 0.0, 1e-12);
  // Writing and reading back gives the same poses.
  ASSERT_TRUE (writeStanfordConf (dir + "back.conf", poses, &error)) << error;
  std::vector<ScanPose> back;
  ASSERT_TRUE (readStanfordConf (dir + "back.conf", back, &error));
  ASSERT_EQ (back.size(), 2u);
  EXPECT_LT (rotationErrorDegrees (back[1].scan_to_world.linear(),
                                   poses[1].scan_to_world.linear()),
             1e-6);
  {
    std::ofstream out (path);
    out << "bmesh a.ply 1 2 3 0 0\n";
  }
  EXPECT_FALSE (readStanfordConf (path, poses, &error));
  EXPECT_NE (error.find (":1:"), std::string::npos);
}
