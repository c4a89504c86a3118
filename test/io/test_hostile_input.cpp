// Issue #21: every crashing cause of the mutation campaign, and the output hazards, as
// a test with a real outcome (the reader returns false with a message and an empty
// output; a valid file still loads with the right counts).
#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/common/file_checks.h>
#include <pcl_mchmm/common/gnuplot.h>
#include <pcl_mchmm/features/mchmm_signature.h>
#include <pcl_mchmm/io/checked_io.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/off_io.h>
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/mesh/stanford_conf.h>
#include <pcl_mchmm/point_types.h>
#include <pcl_mchmm/recognition/scene_truth.h>

#include <pcl/io/pcd_io.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

using namespace pcl_mchmm;
namespace fs = std::filesystem;

namespace {

std::string
fuzzCorpus (const std::string& kind, const std::string& target, const std::string& name)
{
  return std::string (PCL_MCHMM_FUZZ_DIR) + "/" + kind + "/" + target + "/" + name;
}

/// Loads a mesh file and expects a clean failure: false, a message naming the file,
/// an empty mesh.
void
expectMeshRejected (const std::string& path)
{
  pcl::PolygonMesh mesh;
  std::string error;
  EXPECT_FALSE (io::loadPolygonMesh (path, mesh, &error)) << path;
  EXPECT_NE (error.find (path), std::string::npos) << error;
  EXPECT_TRUE (mesh.cloud.data.empty() && mesh.polygons.empty()) << path;
}

const char* const kTetraAsciiPly =
    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
    "property float z\nelement face 4\nproperty list uchar int vertex_indices\n"
    "end_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

} // namespace

// --- OFF: header counts bounded by the file ------------------------------------------

TEST (HostileOFF, HeaderCountsBoundedByWhatTheFileHolds)
{
  mesh::PolygonSoup soup;
  std::string error;
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE (mesh::parseOFF ("OFF\n100000000 1 0\n0 0 0\n", soup, &error));
  EXPECT_NE (error.find ("truncated"), std::string::npos) << error;
  EXPECT_FALSE (mesh::parseOFF ("OFF\n1000000000 1 0\n0 0 0\n", soup, &error));
  EXPECT_NE (error.find ("at most"), std::string::npos) << error;
  EXPECT_FALSE (
      mesh::parseOFF ("OFF\n3 999999999999 0\n0 0 0\n1 0 0\n0 1 0\n", soup, &error));
  EXPECT_NE (error.find ("at most"), std::string::npos) << error;
  EXPECT_FALSE (mesh::parseOFF (
      "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n1000000000 0 1 2\n", soup, &error));
  EXPECT_NE (error.find ("face 0 ends early"), std::string::npos) << error;
  EXPECT_TRUE (soup.vertices.empty() && soup.polygons.empty());
  // Rejected before any allocation: well under a second, not 30 s and 4 GB.
  EXPECT_LT (
      std::chrono::duration<double> (std::chrono::steady_clock::now() - start).count(),
      1.0);
  // The smallest valid file still parses.
  ASSERT_TRUE (
      mesh::parseOFF ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2", soup, &error))
      << error;
  EXPECT_EQ (soup.vertices.size(), 3u);
  EXPECT_EQ (soup.polygons.size(), 1u);
}

TEST (HostileOFF, CoordinatesMustBeFiniteFloats)
{
  mesh::PolygonSoup soup;
  std::string error;
  for (const char* bad : {"1e300", "nan", "inf", "-1e39"}) {
    const std::string text =
        std::string ("OFF\n3 1 0\n") + bad + " 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    EXPECT_FALSE (mesh::parseOFF (text, soup, &error)) << bad;
    EXPECT_NE (error.find ("bad coordinate"), std::string::npos) << error;
  }
  EXPECT_TRUE (mesh::parseOFF ("OFF\n3 1 0\n3e38 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", soup));
}

// --- TriangleMesh: a local zero-area threshold
// -----------------------------------------

TEST (HostileMesh, FarOutlierVertexDoesNotDropTheOtherFaces)
{
  const mesh::TriangleMesh sphere = mesh::makeIcosphere (10.0, 2); // 320 faces
  std::vector<Eigen::Vector3d> v = sphere.vertices();
  std::vector<std::vector<int>> faces;
  for (const auto& f : sphere.faces())
    faces.push_back ({f[0], f[1], f[2]});
  // At ~2^31, perpendicular to the edge it closes a face with (not a sliver itself).
  const Eigen::Vector3d edge = v[1] - v[0];
  const Eigen::Vector3d away = edge.cross (edge.unitOrthogonal()).normalized();
  v.push_back (v[0] + 2147483648.0 * away);
  faces.push_back ({0, 1, static_cast<int> (v.size()) - 1});
  mesh::TriangleMesh m;
  std::string error;
  ASSERT_TRUE (m.build (v, faces, mesh::MeshBuildSettings(), &error)) << error;
  // Before: the mean edge (inflated by the outlier) made 314 of 320 faces "zero-area".
  EXPECT_EQ (m.diagnostics().degenerate_faces, 0u);
  EXPECT_EQ (m.numFaces(), 321);
}

// --- PLY
// ------------------------------------------------------------------------------

TEST (HostilePLY, EveryRegressionReproducerIsRejectedCleanly)
{
  for (const char* name : {"element_face_minus_1.ply",
                           "huge_vertex_count.ply",
                           "vertex_count_2pow32.ply",
                           "range_grid_num_cols_smaller_than_grid.ply",
                           "range_grid_num_cols_larger_than_grid.ply",
                           "range_grid_index_past_vertices.ply",
                           "face_index_past_vertices.ply",
                           "binary_list_count_4e9.ply",
                           "no_end_header.ply",
                           "truncated_binary.ply",
                           "found_grid_size_without_range_grid.ply",
                           "found_header_line_leading_control_byte.ply",
                           "found_grid_size_after_the_elements.ply"})
    expectMeshRejected (fuzzCorpus ("regression", "ply", name));
}

TEST (HostilePLY, ValidAsciiBinaryAndRangeGridFilesStillLoad)
{
  for (const char* name :
       {"ascii_tetra.ply", "binary_tetra.ply", "big_endian_tetra.ply"}) {
    pcl::PolygonMesh mesh;
    std::string error;
    ASSERT_TRUE (io::loadPolygonMesh (fuzzCorpus ("corpus", "ply", name), mesh, &error))
        << error;
    EXPECT_EQ (mesh.cloud.width * mesh.cloud.height, 4u) << name;
    EXPECT_EQ (mesh.polygons.size(), 4u) << name;
  }
  pcl::PolygonMesh grid;
  io::MeshSource source;
  std::string error;
  ASSERT_TRUE (io::loadPolygonMesh (
      fuzzCorpus ("corpus", "ply", "range_grid_3x3.ply"), grid, &error, &source))
      << error;
  EXPECT_EQ (source, io::MeshSource::RangeScan);
  EXPECT_GT (grid.polygons.size(), 0u);
}

TEST (HostilePLY, HeaderChecksNameTheProblem)
{
  std::string error;
  std::string text = kTetraAsciiPly;
  EXPECT_TRUE (checkPLYData (text, &error)) << error;
  text.replace (text.find ("element face 4"), 14, "element face -1");
  EXPECT_FALSE (checkPLYData (text, &error, "t.ply"));
  EXPECT_NE (error.find ("t.ply: bad element line"), std::string::npos) << error;
}

// --- OBJ
// ------------------------------------------------------------------------------

TEST (HostileOBJ, EveryRegressionReproducerIsRejectedCleanly)
{
  for (const char* name : {"found_vertex_with_one_coordinate.obj",
                           "face_index_past_vertices.obj",
                           "face_index_zero.obj",
                           "relative_index_before_first_vertex.obj",
                           "vertex_nan.obj",
                           "vertex_beyond_float.obj",
                           "vertex_not_a_number.obj",
                           "no_vertices.obj"})
    expectMeshRejected (fuzzCorpus ("regression", "obj", name));
}

/// What PCL's OBJReader misread (tab-separated vertices, more normals than vertices, a
/// material library it would open: /dev/zero) is valid OBJ and loads as the
/// tetrahedron it holds (a "face" of two corners is dropped); so do the seeds (normals
/// and texture coordinates in the faces, negative indices, a quad).
TEST (HostileOBJ, ValidFilesLoadWithTheirVerticesAndFaces)
{
  struct Expected {
    const char* kind;
    const char* name;
    std::uint32_t vertices;
    std::size_t faces;
  };
  for (const Expected& e :
       {Expected{"regression", "valid_tab_separated_vertices.obj", 4, 4},
        Expected{"regression", "valid_more_normals_than_vertices.obj", 4, 4},
        Expected{"regression", "valid_material_library_dev_zero.obj", 4, 4},
        Expected{"corpus", "tetra.obj", 4, 4},
        Expected{"corpus", "tetra_normals_texcoords.obj", 4, 4},
        Expected{"corpus", "quad_negative_indices.obj", 4, 1}}) {
    pcl::PolygonMesh mesh;
    std::string error;
    ASSERT_TRUE (io::loadPolygonMesh (fuzzCorpus (e.kind, "obj", e.name), mesh, &error))
        << error;
    EXPECT_EQ (mesh.cloud.width * mesh.cloud.height, e.vertices) << e.name;
    ASSERT_EQ (mesh.polygons.size(), e.faces) << e.name;
  }
  // The quad's relative indices -4..-1 name vertices 0..3, in order.
  pcl::PolygonMesh quad;
  ASSERT_TRUE (io::loadPolygonMesh (
      fuzzCorpus ("corpus", "obj", "quad_negative_indices.obj"), quad));
  EXPECT_EQ (quad.polygons[0].vertices, (pcl::Indices{0, 1, 2, 3}));
}

/// A mesh PCL writes as OBJ reads back with the same vertices and faces.
TEST (HostileOBJ, FilesWrittenByPCLRoundTrip)
{
  const mesh::TriangleMesh sphere = mesh::makeIcosphere (2.0, 2);
  pcl::PolygonMesh written, read;
  io::fromTriangleMesh (sphere, written);
  const std::string path =
      (std::filesystem::temp_directory_path() / "pcl_mchmm_obj_round_trip.obj")
          .string();
  ASSERT_TRUE (io::savePolygonMesh (path, written));
  std::string error;
  ASSERT_TRUE (io::loadPolygonMesh (path, read, &error)) << error;
  std::remove (path.c_str());
  pcl::PointCloud<pcl::PointXYZ> a, b;
  pcl::fromPCLPointCloud2 (written.cloud, a);
  pcl::fromPCLPointCloud2 (read.cloud, b);
  ASSERT_EQ (a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_LT ((a[i].getVector3fMap() - b[i].getVector3fMap()).norm(), 1e-3f) << i;
  ASSERT_EQ (read.polygons.size(), written.polygons.size());
  for (std::size_t f = 0; f < read.polygons.size(); ++f)
    EXPECT_EQ (read.polygons[f].vertices, written.polygons[f].vertices) << f;
}

// --- PCD
// ------------------------------------------------------------------------------

TEST (HostilePCD, EveryRegressionReproducerIsRejectedCleanly)
{
  for (const char* name : {"header_only.pcd",
                           "header_only_binary.pcd",
                           "data_without_type.pcd",
                           "huge_width_points.pcd",
                           "width_height_not_points.pcd",
                           "binary_truncated.pcd",
                           "compressed_sizes_lie.pcd",
                           "type_f_size_2.pcd",
                           "size_without_fields.pcd",
                           "count_zero.pcd",
                           "header_line_of_white_space_and_short_lines.pcd",
                           "header_line_of_white_space.pcd",
                           "field_name_with_nul_bytes.pcd",
                           "keyword_after_data.pcd"}) {
    const std::string path = fuzzCorpus ("regression", "pcd", name);
    expectMeshRejected (path);
    // The keypoint path (--keypoints) and the caches read PCD through the same check.
    pcl::PointCloud<pcl::PointXYZ> keypoints;
    std::string error;
    EXPECT_FALSE (io::loadPCDFileChecked (path, keypoints, &error)) << name;
    EXPECT_TRUE (keypoints.empty());
  }
  // A well-formed file of no points (the fuzzer's UBSan report: PCL's conversion
  // indexes an empty cloud) is no mesh, and an empty keypoint cloud.
  const std::string path = fuzzCorpus ("regression", "pcd", "no_points.pcd");
  expectMeshRejected (path);
  pcl::PointCloud<pcl::PointXYZ> keypoints;
  std::string error;
  EXPECT_TRUE (io::loadPCDFileChecked (path, keypoints, &error)) << error;
  EXPECT_TRUE (keypoints.empty());
}

TEST (HostilePCD, AsciiLinesMustHoldAWholePointAndHeaderLinesMustNotBeBlank)
{
  // A header line of white space only ends PCL's header, which then reads the body
  // with no fields: the fuzzer's SEGV in PCDReader::read (regressions
  // header_line_of_white_space*.pcd). A data line with fewer values than a point is
  // corrupt (PCL would warn and read on); PCL trims each line first, so a trailing
  // vertical tab is no value; empty lines and lines after the last point do not count.
  const std::string header = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
                             "COUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n";
  std::string error;
  EXPECT_TRUE (checkPCDData (header + "0 0 0\n\n1 0 0\r\n 2 0 0 \nshort\n", &error))
      << error;
  // A header line of white space only ends PCL's header (regression
  // header_line_of_white_space.pcd); an empty one is skipped.
  EXPECT_TRUE (checkPCDData ("\n" + header + "0 0 0\n1 0 0\n2 0 0\n", &error)) << error;
  EXPECT_FALSE (checkPCDData ("\r\n" + header + "0 0 0\n1 0 0\n2 0 0\n", &error));
  EXPECT_FALSE (checkPCDData (" \n" + header + "0 0 0\n1 0 0\n2 0 0\n", &error));
  // PCL reads keyword lines after DATA as header (regression keyword_after_data.pcd).
  EXPECT_FALSE (
      checkPCDData (header + "# comment\nFIELDS a b c\n0 0 0\n1 0 0\n2 0 0\n", &error));
  EXPECT_NE (error.find ("follows DATA"), std::string::npos) << error;
  // (Values long enough for the size check, which comes first, to pass.)
  for (const std::string body : {"0.25 0.25 0.25\n1.25 0.25\n2.25 0.25 0.25\n",
                                 "0.25 0.25 0.25\n1.25 0.25 0.25\n2.25 0.25 \v\n",
                                 "0.25 0.25 0.25\n\n\n1.25\n2.25 0.25 0.25\n"}) {
    error.clear();
    EXPECT_FALSE (checkPCDData (header + body, &error)) << body;
    EXPECT_NE (error.find ("a point needs 3"), std::string::npos) << error;
  }
}

TEST (HostilePCD, FilesWrittenByPCLStillLoad)
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (int i = 0; i < 50; ++i)
    cloud.push_back (pcl::PointXYZ (i, 0.5f * i, -i));
  const std::string base = ::testing::TempDir() + "hostile_pcd_valid";
  ASSERT_EQ (pcl::io::savePCDFileASCII (base + "_a.pcd", cloud), 0);
  ASSERT_EQ (pcl::io::savePCDFileBinary (base + "_b.pcd", cloud), 0);
  ASSERT_EQ (pcl::io::savePCDFileBinaryCompressed (base + "_c.pcd", cloud), 0);
  for (const char* suffix : {"_a.pcd", "_b.pcd", "_c.pcd"}) {
    pcl::PointCloud<pcl::PointXYZ> back;
    std::string error;
    ASSERT_TRUE (io::loadPCDFileChecked (base + suffix, back, &error)) << error;
    ASSERT_EQ (back.size(), cloud.size()) << suffix;
    EXPECT_EQ (back[49].y, cloud[49].y) << suffix;
  }
  // The seed in the corpus: an organized 3 x 3 scan becomes a range-scan mesh.
  pcl::PolygonMesh mesh;
  io::MeshSource source;
  std::string error;
  ASSERT_TRUE (io::loadPolygonMesh (
      fuzzCorpus ("corpus", "pcd", "organized_3x3.pcd"), mesh, &error, &source))
      << error;
  EXPECT_EQ (source, io::MeshSource::RangeScan);
}

// --- signature cache
// ------------------------------------------------------------------

TEST (HostileSignature, NonFiniteOrOutOfRangeNumRingsIsInvalid)
{
  for (const char* name : {"num_rings_nan.pcd",
                           "num_rings_inf.pcd",
                           "num_rings_1e30.pcd",
                           "num_rings_minus_1e30.pcd",
                           "num_rings_15_5.pcd",
                           "num_rings_16.pcd",
                           "num_features_nan.pcd",
                           "num_features_0.pcd",
                           "num_features_6.pcd",
                           "num_features_4_5.pcd",
                           "observation_nan.pcd",
                           "self_score_inf.pcd",
                           "old_layout_4_features.pcd"}) {
    pcl::PointCloud<MCHMMSignature> sig;
    std::string error;
    ASSERT_TRUE (io::loadPCDFileChecked (
        fuzzCorpus ("regression", "signature", name), sig, &error))
        << error;
    ASSERT_EQ (sig.size(), 1u);
    hmm::CircularGaussianHMM model;
    hmm::MultiSequence observations;
    EXPECT_FALSE (fromSignature (sig[0], model, observations)) << name;
    EXPECT_TRUE (observations.empty()) << name;
  }
  pcl::PointCloud<MCHMMSignature> valid;
  ASSERT_TRUE (io::loadPCDFileChecked (
      fuzzCorpus ("corpus", "signature", "one_valid.pcd"), valid));
  hmm::CircularGaussianHMM model;
  hmm::MultiSequence observations;
  EXPECT_TRUE (fromSignature (valid[0], model, observations));
  EXPECT_EQ (observations.size(), 1u);
  EXPECT_EQ (model.dimension(), 4);
  // The layout of earlier versions (4 features, no num_features) is refused by the
  // loader the apps use, naming the field, instead of loading as zeros.
  std::string error;
  pcl::PointCloud<MCHMMSignature> old;
  EXPECT_FALSE (io::loadPCDFileWithEveryField (
      fuzzCorpus ("regression", "signature", "old_layout_4_features.pcd"),
      old,
      &error));
  EXPECT_NE (error.find ("mchmm_mean"), std::string::npos) << error;
  EXPECT_TRUE (old.empty());
  EXPECT_TRUE (io::loadPCDFileWithEveryField (
      fuzzCorpus ("corpus", "signature", "one_valid.pcd"), valid, &error))
      << error;
}

// --- Stanford .conf
// -------------------------------------------------------------------

TEST (HostileConf, PosesMustBeFiniteAndRigid)
{
  std::vector<mesh::ScanPose> poses;
  std::string error;
  EXPECT_FALSE (
      mesh::parseStanfordConf ("bmesh a.ply -1e300 0 0 0 0 0 1\n", poses, &error));
  EXPECT_NE (error.find ("translation"), std::string::npos) << error;
  EXPECT_FALSE (mesh::parseStanfordConf ("bmesh a.ply 0 0 0 0 0 0 7\n", poses, &error));
  EXPECT_NE (error.find ("unit quaternion"), std::string::npos) << error;
  EXPECT_FALSE (mesh::parseStanfordConf ("bmesh a.ply 0 0 0 0 0 0 0\n", poses, &error));
  EXPECT_TRUE (poses.empty());
  ASSERT_TRUE (mesh::parseStanfordConf (
      "bmesh a.ply 1 2 3 0 0 0.7071068 0.7071068\n", poses, &error))
      << error;
  ASSERT_EQ (poses.size(), 1u);
  EXPECT_NEAR (poses[0].scan_to_world.linear().determinant(), 1.0, 1e-12);
}

// --- scene JSON
// -----------------------------------------------------------------------

TEST (HostileSceneJSON, InvalidGroundTruthIsAnErrorNotAnException)
{
  for (const char* name : {"missing_mesh.json",
                           "mesh_is_number.json",
                           "model_to_scene_15_entries.json",
                           "model_to_scene_non_numeric.json",
                           "model_to_scene_not_rigid.json",
                           "occlusion_1_5.json",
                           "name_is_number.json",
                           "models_not_array.json",
                           "not_json.json",
                           "deep_nesting.json"}) {
    recognition::SceneTruth truth;
    std::string error;
    EXPECT_FALSE (recognition::readSceneTruth (
        fuzzCorpus ("regression", "scene_json", name), truth, &error))
        << name;
    EXPECT_FALSE (error.empty()) << name;
    EXPECT_TRUE (truth.mesh.empty() && truth.models.empty()) << name;
  }
  recognition::SceneTruth truth;
  std::string error;
  ASSERT_TRUE (recognition::readSceneTruth (
      fuzzCorpus ("corpus", "scene_json", "scene.json"), truth, &error))
      << error;
  EXPECT_EQ (truth.mesh, "scene_000.ply");
  ASSERT_EQ (truth.models.size(), 1u);
  EXPECT_EQ (truth.models[0].name, "chef");
  EXPECT_DOUBLE_EQ (truth.models[0].model_to_scene (1, 3), 20.0);
}

// --- outputs
// --------------------------------------------------------------------------

TEST (AtomicWrite, UniqueTemporaryCleanedOnFailureAndOnException)
{
  const std::string dir = ::testing::TempDir() + "atomic_write_test";
  fs::remove_all (dir);
  fs::create_directories (dir);
  const std::string target = dir + "/out.pcd";
  std::string first_tmp, second_tmp, error;
  EXPECT_FALSE (writeFileAtomically (
      target,
      [&] (const std::string& tmp) {
        first_tmp = tmp;
        return false;
      },
      &error));
  EXPECT_FALSE (writeFileAtomically (
      target,
      [&] (const std::string& tmp) -> bool {
        second_tmp = tmp;
        throw std::runtime_error ("writer threw (as pcl::IOException does)");
      },
      &error));
  EXPECT_NE (error.find ("writer threw"), std::string::npos) << error;
  EXPECT_NE (first_tmp, second_tmp);
  EXPECT_EQ (fs::path (first_tmp).extension(), ".pcd"); // PCL's writers look at it
  EXPECT_TRUE (fs::is_empty (dir)) << "temporary files left behind";
  ASSERT_TRUE (writeTextAtomically (target, "x", &error)) << error;
  EXPECT_EQ (std::distance (fs::directory_iterator (dir), fs::directory_iterator()), 1);
  // The file gets the mode a plain write would (mkstemps alone would leave 0600).
  const std::string plain = ::testing::TempDir() + "atomic_write_plain_mode";
  std::ofstream (plain) << "x";
  EXPECT_EQ (fs::status (target).permissions(), fs::status (plain).permissions());
}

TEST (AtomicWrite, LongNamesAndUnwritableFoldersFailWithoutThrowing)
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.push_back (pcl::PointXYZ (1, 2, 3));
  std::string error;
  const std::string long_name = ::testing::TempDir() + std::string (300, 'a') + ".pcd";
  EXPECT_FALSE (writeFileAtomically (
      long_name,
      [&] (const std::string& tmp) {
        return pcl::io::savePCDFileBinary (tmp, cloud) == 0;
      },
      &error));
  EXPECT_FALSE (error.empty());
  EXPECT_FALSE (writeTextAtomically ("/nonexistent_dir_for_test/x.json", "{}", &error));
  EXPECT_FALSE (error.empty());
}

TEST (AtomicWrite, RefusesToReplaceAnInputFile)
{
  const std::string path = ::testing::TempDir() + "input_mesh_not_to_clobber.ply";
  std::ofstream (path) << kTetraAsciiPly;
  pcl::PolygonMesh mesh;
  std::string error;
  ASSERT_TRUE (io::loadPolygonMesh (path, mesh, &error)) << error;
  EXPECT_TRUE (isInputFile (path));
  // Through another spelling of the same file, too.
  const std::string other = ::testing::TempDir() + "./input_mesh_not_to_clobber.ply";
  EXPECT_FALSE (writeTextAtomically (other, "signatures", &error));
  EXPECT_NE (error.find ("refusing to overwrite"), std::string::npos) << error;
  EXPECT_FALSE (io::savePolygonMesh (path, mesh, &error));
  std::ifstream in (path);
  std::string first_line;
  std::getline (in, first_line);
  EXPECT_EQ (first_line, "ply");
  EXPECT_TRUE (isSameFile (path, other));
}

TEST (AtomicWrite, ExtensionComesFromTheFileNameNotTheFolder)
{
  const std::string dir = ::testing::TempDir() + "out.v1.2";
  fs::create_directories (dir);
  pcl::PolygonMesh mesh;
  io::fromTriangleMesh (mesh::makeIcosphere (1.0, 1), mesh);
  std::string error;
  // No extension in the file name: an error, not a write to "out.v1.2" + ...
  EXPECT_FALSE (io::savePolygonMesh (dir + "/mesh", mesh, &error));
  EXPECT_NE (error.find ("unknown mesh format ''"), std::string::npos) << error;
  ASSERT_TRUE (io::savePolygonMesh (dir + "/mesh.ply", mesh, &error)) << error;
  EXPECT_TRUE (fs::exists (dir + "/mesh.ply"));
}

TEST (Gnuplot, PathsAreNeverSplicedIntoTheScript)
{
  if (std::system ("gnuplot --version > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "gnuplot is not installed";
  const std::string dir = ::testing::TempDir() + "gnuplot_test";
  fs::remove_all (dir);
  fs::create_directories (dir);
  // The attack (a relative FILE, so that the path has no other '/'): had the
  // name reached the script, gnuplot would have created `marker` in the working folder.
  const std::string marker = "pcl_mchmm_gnuplot_injected_marker";
  fs::remove (marker);
  const std::string png = dir + "/p'; system 'touch " + marker + "'; set output 'q.png";
  std::string error;
  ASSERT_TRUE (renderGnuplotPNG (
      png,
      "set title " + gnuplotQuote ("it's a 'title'\nsystem 'touch " + marker + "'") +
          "\nplot '-' with lines notitle\n0 0\n1 1\ne\n",
      300,
      200,
      &error))
      << error;
  EXPECT_FALSE (fs::exists (marker)) << "a file name ran a gnuplot command";
  ASSERT_TRUE (fs::exists (png));
  EXPECT_GT (fs::file_size (png), 100u);
  EXPECT_EQ (std::distance (fs::directory_iterator (dir), fs::directory_iterator()), 1);
}
