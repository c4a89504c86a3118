// Baselines of method.md §8 (geodesic spin image, exponential map descriptor) and PCL's
// SHOT, FPFH, spin images and RoPS through pcl_mchmm: analytic checks, rigid-copy
// matching, rigid-motion invariance.
#include <pcl_mchmm/features/baseline_estimation.h>
#include <pcl_mchmm/features/pcl_descriptors.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <pcl/io/pcd_io.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>

using namespace pcl_mchmm;

namespace {

constexpr double kSupportRatio =
    0.12; // larger than the paper's 5%: the test sphere is coarse (2,562 vertices)

mesh::TriangleMesh
bumpySphere (const Eigen::Isometry3d& motion = Eigen::Isometry3d::Identity())
{
  mesh::TriangleMesh m = mesh::makeBumpySphere (1.0, 4, 10, 0.25, 11);
  m.transform (motion);
  return m;
}

Eigen::Isometry3d
testMotion ()
{
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.rotate (
      Eigen::AngleAxisd (1.1, Eigen::Vector3d (0.3, -1.0, 0.5).normalized()));
  motion.translation() << 4.0, -1.0, 2.5;
  return motion;
}

std::vector<int>
spreadVertices (int count, int stride)
{
  std::vector<int> ids;
  for (int i = 0; i < count; ++i)
    ids.push_back (i * stride);
  return ids;
}

/// Rank-1 hits of a cost matrix whose truth is the diagonal (strictly better
/// competitors count against).
int
rankOneHits (const Eigen::MatrixXd& cost)
{
  int hits = 0;
  for (Eigen::Index i = 0; i < cost.rows(); ++i) {
    bool best = std::isfinite (cost (i, i));
    for (Eigen::Index j = 0; j < cost.cols(); ++j)
      if (j != i && !(cost (i, j) > cost (i, i)))
        best = false;
    hits += best;
  }
  return hits;
}

struct Described {
  std::vector<std::vector<float>> data;
  std::vector<int> orientations; // EMD only
};

/// d_K of the reference sphere, used for every copy: the axis-aligned bounding box,
/// hence a ratio of its diagonal, changes under rotation.
double
testRadius ()
{
  return kSupportRatio * bumpySphere().boundingBoxDiagonal();
}

Described
describeGSI (const mesh::TriangleMesh& m,
             const std::vector<int>& vertices,
             int threads = 1)
{
  features::GeodesicSpinImageSettings s;
  s.support_radius = testRadius();
  s.num_threads = threads;
  features::GeodesicSpinImageDescriber d (s);
  EXPECT_TRUE (d.setMesh (std::make_shared<mesh::TriangleMesh> (m)));
  std::vector<features::GeodesicSpinImage> out;
  EXPECT_TRUE (d.describe (vertices, out));
  Described r;
  for (const auto& g : out) {
    EXPECT_TRUE (g.valid) << g.reason;
    r.data.push_back (g.histogram);
  }
  return r;
}

Described
describeEMD (const mesh::TriangleMesh& m,
             const std::vector<int>& vertices,
             int threads = 1)
{
  features::ExponentialMapSettings s;
  s.support_radius = testRadius();
  s.num_threads = threads;
  features::ExponentialMapDescriber d (s);
  EXPECT_TRUE (d.setMesh (std::make_shared<mesh::TriangleMesh> (m)));
  std::vector<features::ExponentialMapDescription> out;
  EXPECT_TRUE (d.describe (vertices, out));
  Described r;
  for (const auto& e : out) {
    EXPECT_TRUE (e.valid) << e.reason;
    r.data.push_back (e.grid);
    r.orientations.push_back (e.orientations);
  }
  return r;
}

Eigen::MatrixXd
gsiCost (const Described& a, const Described& b)
{
  Eigen::MatrixXd c (a.data.size(), b.data.size());
  for (std::size_t i = 0; i < a.data.size(); ++i)
    for (std::size_t j = 0; j < b.data.size(); ++j)
      c (i, j) = -features::spinImageSimilarity (
          a.data[i].data(), b.data[j].data(), GSI_BINS, 3.0);
  return c;
}

Eigen::MatrixXd
emdCost (const Described& a, const Described& b)
{
  Eigen::MatrixXd c (a.data.size(), b.data.size());
  for (std::size_t i = 0; i < a.data.size(); ++i)
    for (std::size_t j = 0; j < b.data.size(); ++j)
      c (i, j) = -features::exponentialMapSimilarity (a.data[i].data(),
                                                      a.orientations[i],
                                                      b.data[j].data(),
                                                      b.orientations[j],
                                                      0.5);
  return c;
}

} // namespace

TEST (GeodesicPatchField, MixedVoronoiAreasSumToTheArea)
{
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 12, 0.3, 5);
  std::vector<double> areas;
  features::mixedVoronoiAreas (m.vertices(), m.faces(), areas);
  double sum = 0.0;
  for (double a : areas)
    sum += a;
  EXPECT_NEAR (sum, 4.0, 1e-12);
  for (std::size_t v = 0; v < areas.size(); ++v)
    EXPECT_NEAR (areas[v], m.vertexAreas()[v], 1e-12)
        << v; // same definition as TriangleMesh's
}

TEST (GeodesicSpinImage, FlatDiscHasZeroHeightAndMeanRadiusTwoThirdsOfTheSupport)
{
  // On a plane beta = 0 everywhere (all mass in the middle column) and the
  // area-weighted mean of alpha over a disc of radius d_K is 2/3 d_K; bilinear
  // splatting preserves the mean.
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 60, 0.25, 3);
  features::GeodesicSpinImageSettings s;
  s.support_radius = 0.5;
  features::GeodesicSpinImageDescriber d (s);
  ASSERT_TRUE (d.setMesh (std::make_shared<mesh::TriangleMesh> (m)));
  int centre = 0;
  for (int v = 0; v < m.numVertices(); ++v)
    if (m.vertex (v).norm() < m.vertex (centre).norm())
      centre = v;
  std::vector<features::GeodesicSpinImage> out;
  ASSERT_TRUE (d.describe ({centre}, out));
  ASSERT_TRUE (out[0].valid) << out[0].reason;
  double middle = 0.0, mean_alpha = 0.0, total = 0.0;
  for (int r = 0; r < GSI_ROWS; ++r)
    for (int c = 0; c < GSI_COLS; ++c) {
      const double h = out[0].histogram[r * GSI_COLS + c];
      total += h;
      middle += c == GSI_IMAGE_WIDTH ? h : 0.0;
      mean_alpha += h * r * (0.5 / GSI_IMAGE_WIDTH);
    }
  EXPECT_NEAR (total, 1.0, 1e-5);
  EXPECT_NEAR (middle, 1.0, 1e-5);
  EXPECT_NEAR (mean_alpha,
               2.0 / 3.0 * 0.5,
               0.01); // FMM and the disc's polygonal border: ~1% of d_K
}

TEST (GeodesicSpinImage, SimilarityIsJohnsonHebertsAndRejectsTooLittleOverlap)
{
  std::vector<float> a (GSI_BINS, 0.f), b (GSI_BINS, 0.f);
  for (int k = 0; k < 10; ++k) {
    a[k] = 0.1f * (k + 1);
    b[k] = 0.2f * (k + 1) + 0.05f; // affine in a: R = 1 (clamped)
  }
  const double r = 1.0 - 1e-7;
  EXPECT_NEAR (features::spinImageSimilarity (a.data(), b.data(), GSI_BINS, 3.0),
               std::atanh (r) * std::atanh (r) - 3.0 / 7.0,
               1e-6);
  EXPECT_NEAR (
      features::spinImageSimilarity (a.data(), b.data(), GSI_BINS, 3.0, true), r, 1e-9);
  std::vector<float> c (GSI_BINS, 0.f);
  c[0] = c[1] = c[2] = 1.f; // three common bins: N - 3 = 0
  EXPECT_EQ (features::spinImageSimilarity (a.data(), c.data(), GSI_BINS, 3.0),
             -std::numeric_limits<double>::infinity());
}

TEST (ExponentialMap, IsExactOnAPlane)
{
  // On a plane the exponential map is the identity of the tangent plane; without
  // rescaling to the (first order) FMM distance the upwind averaging reproduces it to
  // rounding.
  const mesh::TriangleMesh m = mesh::makeGridPlane (1.0, 40, 0.3, 9);
  geodesic::RingSettings rings;
  rings.support_radius = 0.5;
  geodesic::GeodesicRingExtractor extractor (m, rings);
  int centre = 0;
  for (int v = 0; v < m.numVertices(); ++v)
    if (m.vertex (v).norm() < m.vertex (centre).norm())
      centre = v;
  features::GeodesicPatchField field;
  std::string reason;
  ASSERT_TRUE (features::computeGeodesicPatchField (
      extractor, centre, m.vertexNormals()[centre], field, &reason))
      << reason;
  features::ExponentialMapSettings s;
  s.rescale_to_geodesic = false;
  std::vector<Eigen::Vector2d> u;
  features::ExponentialMapDescriber::embed (field, s, u);
  int checked = 0;
  double worst = 0.0;
  for (int v = 0; v < field.patch->numVertices(); ++v) {
    if (!u[v].allFinite())
      continue;
    const Eigen::Vector3d d = field.patch->vertices[v] - field.origin;
    worst = std::max (
        worst, (u[v] - Eigen::Vector2d (d.dot (field.e1), d.dot (field.e2))).norm());
    ++checked;
  }
  EXPECT_GT (checked, 500);
  EXPECT_LT (worst, 1e-9);
}

TEST (ExponentialMap, SelfSimilarityIsOneAndThreadsDoNotMatter)
{
  const mesh::TriangleMesh m = bumpySphere();
  const auto kp = spreadVertices (6, 397);
  const Described one = describeEMD (m, kp, 1), two = describeEMD (m, kp, 2);
  for (std::size_t i = 0; i < kp.size(); ++i) {
    ASSERT_EQ (one.data[i].size(), two.data[i].size());
    EXPECT_EQ (std::memcmp (one.data[i].data(),
                            two.data[i].data(),
                            sizeof (float) * one.data[i].size()),
               0);
    EXPECT_NEAR (features::exponentialMapSimilarity (one.data[i].data(),
                                                     one.orientations[i],
                                                     one.data[i].data(),
                                                     one.orientations[i],
                                                     0.5),
                 1.0,
                 1e-9);
  }
  const Described g1 = describeGSI (m, kp, 1), g2 = describeGSI (m, kp, 2);
  for (std::size_t i = 0; i < kp.size(); ++i)
    EXPECT_EQ (g1.data[i], g2.data[i]);
}

// Rigid copies: every baseline must rank the true correspondent first, and its
// descriptor must be invariant within the tolerance measured here (printed, and
// recorded in the README).
TEST (Baselines, GeodesicSpinImageRigidCopy)
{
  const auto kp = spreadVertices (12, 211);
  const Described a = describeGSI (bumpySphere(), kp),
                  b = describeGSI (bumpySphere (testMotion()), kp);
  EXPECT_EQ (rankOneHits (gsiCost (a, b)), 12);
  double worst = 0.0;
  for (std::size_t i = 0; i < kp.size(); ++i)
    for (int k = 0; k < GSI_BINS; ++k)
      worst = std::max (worst, double (std::abs (a.data[i][k] - b.data[i][k])));
  std::printf ("[ measured ] GSI max |bin difference| under the rigid motion: %.3g\n",
               worst);
  RecordProperty ("gsi_max_bin_difference", std::to_string (worst));
  EXPECT_LT (worst, 1e-5); // bins are ~1e-2; the motion only perturbs rounding
}

TEST (Baselines, ExponentialMapRigidCopy)
{
  const auto kp = spreadVertices (12, 211);
  const Described a = describeEMD (bumpySphere(), kp),
                  b = describeEMD (bumpySphere (testMotion()), kp);
  EXPECT_EQ (rankOneHits (emdCost (a, b)), 12);
  double worst = 1.0;
  for (std::size_t i = 0; i < kp.size(); ++i)
    worst = std::min (worst,
                      features::exponentialMapSimilarity (a.data[i].data(),
                                                          a.orientations[i],
                                                          b.data[i].data(),
                                                          b.orientations[i],
                                                          0.5));
  std::printf ("[ measured ] EMD min NCC(descriptor, moved descriptor): 1 - %.3g\n",
               1.0 - worst);
  RecordProperty ("emd_min_ncc_deficit", std::to_string (1.0 - worst));
  // Measured 1 - 3.3e-3: the frame axis e1 (a global axis) changes with the motion and
  // the dominant orientation, from a 36-bin histogram refined by a parabola, undoes it
  // only up to the binning; the grid is then resampled at slightly rotated cell
  // centres.
  EXPECT_GT (worst, 1.0 - 1e-2);
}

TEST (Baselines, PCLDescriptorsRigidCopy)
{
  const auto kp = spreadVertices (12, 211);
  const mesh::TriangleMesh ref = bumpySphere(), moved = bumpySphere (testMotion());
  const double radius = kSupportRatio * ref.boundingBoxDiagonal();
  // Tolerances on max_i |d_i - d'_i| / |d_i|, measured (see the printout) and set ~10x
  // above.
  const std::vector<std::pair<features::PCLDescriptorType, double>> types = {
      {features::PCLDescriptorType::SHOT, 1e-3},
      {features::PCLDescriptorType::FPFH, 1e-3},
      {features::PCLDescriptorType::SpinImage, 1e-3},
      {features::PCLDescriptorType::RoPS, 1e-3}};
  for (const auto& [type, tolerance] : types) {
    Eigen::MatrixXf a, b;
    std::vector<char> va, vb;
    std::string error;
    ASSERT_TRUE (
        features::computePCLDescriptors (type, ref, kp, radius, 2, a, va, &error))
        << error;
    ASSERT_TRUE (
        features::computePCLDescriptors (type, moved, kp, radius, 2, b, vb, &error))
        << error;
    ASSERT_EQ (a.rows(), 12);
    const Eigen::MatrixXd cost = features::euclideanCostMatrix (a, va, b, vb);
    EXPECT_EQ (rankOneHits (cost), 12) << features::toString (type);
    double worst = 0.0;
    for (int i = 0; i < 12; ++i) {
      ASSERT_GT (a.row (i).norm(), 0.f)
          << features::toString (type) << " keypoint " << i;
      worst =
          std::max (worst, double ((a.row (i) - b.row (i)).norm() / a.row (i).norm()));
    }
    std::printf (
        "[ measured ] %s max relative descriptor change under the rigid motion: %.3g\n",
        features::toString (type).c_str(),
        worst);
    RecordProperty (features::toString (type) + "_max_relative_change",
                    std::to_string (worst));
    EXPECT_LT (worst, tolerance) << features::toString (type);
  }
}

TEST (Baselines, PCLDescriptorsOnAPointSurfaceMatchTheMeshOverload)
{
  // The surface overload (recognition's resampled model clouds) is the same
  // computation: given the mesh's points, normals and triangles it returns the same
  // rows.
  const auto kp = spreadVertices (8, 97);
  const mesh::TriangleMesh ref = bumpySphere();
  const double radius = kSupportRatio * ref.boundingBoxDiagonal();
  features::DescriptorSurface surface;
  surface.points = ref.vertices();
  surface.normals = ref.vertexNormals();
  surface.triangles = ref.faces();
  for (auto type : {features::PCLDescriptorType::SHOT,
                    features::PCLDescriptorType::FPFH,
                    features::PCLDescriptorType::RoPS}) {
    Eigen::MatrixXf a, b;
    std::vector<char> va, vb;
    std::string error;
    ASSERT_TRUE (
        features::computePCLDescriptors (type, ref, kp, radius, 1, a, va, &error))
        << error;
    ASSERT_TRUE (
        features::computePCLDescriptors (type, surface, kp, radius, 1, b, vb, &error))
        << error;
    EXPECT_EQ (a, b) << features::toString (type);
    EXPECT_EQ (va, vb);
  }
  // Clear errors, no output, on a surface that cannot be described.
  Eigen::MatrixXf out;
  std::vector<char> valid;
  std::string error;
  features::DescriptorSurface no_triangles = surface;
  no_triangles.triangles.clear();
  EXPECT_FALSE (features::computePCLDescriptors (features::PCLDescriptorType::RoPS,
                                                 no_triangles,
                                                 kp,
                                                 radius,
                                                 1,
                                                 out,
                                                 valid,
                                                 &error));
  EXPECT_NE (error.find ("triangles"), std::string::npos) << error;
  features::DescriptorSurface short_normals = surface;
  short_normals.normals.pop_back();
  EXPECT_FALSE (features::computePCLDescriptors (features::PCLDescriptorType::SHOT,
                                                 short_normals,
                                                 kp,
                                                 radius,
                                                 1,
                                                 out,
                                                 valid,
                                                 &error));
  EXPECT_NE (error.find ("normals"), std::string::npos) << error;
  EXPECT_EQ (out.size(), 0);
}

TEST (Baselines, PCLFeatureLayersMatchTheCoreAndRoundTripThroughPCD)
{
  const mesh::TriangleMesh m = bumpySphere();
  pcl::PolygonMesh::Ptr poly (new pcl::PolygonMesh);
  io::fromTriangleMesh (m, *poly);
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::fromPCLPointCloud2 (poly->cloud, *cloud);
  const auto kp = spreadVertices (4, 601);
  pcl::IndicesPtr indices (new pcl::Indices (kp.begin(), kp.end()));
  const double radius = kSupportRatio * m.boundingBoxDiagonal();

  GeodesicSpinImageEstimation<pcl::PointXYZ> gsi;
  gsi.setInputCloud (cloud);
  gsi.setIndices (indices);
  gsi.setInputMesh (poly);
  gsi.setRadiusSearch (radius);
  pcl::PointCloud<GeodesicSpinImageSignature> gsi_out;
  gsi.compute (gsi_out);
  ASSERT_EQ (gsi_out.size(), 4u);
  EXPECT_TRUE (gsi_out.is_dense);
  const Described core = describeGSI (m, kp);
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < GSI_BINS; ++k)
      EXPECT_NEAR (gsi_out[i].histogram[k],
                   core.data[i][k],
                   1e-5); // PolygonMesh stores float coordinates

  ExponentialMapEstimation<pcl::PointXYZ> emd;
  emd.setInputCloud (cloud);
  emd.setIndices (indices);
  emd.setInputMesh (poly);
  emd.setRadiusSearch (radius);
  pcl::PointCloud<ExponentialMapSignature> emd_out;
  emd.compute (emd_out);
  ASSERT_EQ (emd_out.size(), 4u);
  EXPECT_EQ (emd.getNumberOfInvalid(), 0u);
  for (const auto& s : emd_out)
    EXPECT_GE (s.num_orientations, 1.f);

  pcl::DefaultPointRepresentation<GeodesicSpinImageSignature> representation;
  EXPECT_EQ (representation.getNumberOfDimensions(), GSI_BINS);
  const std::string path = ::testing::TempDir() + "emd.pcd";
  ASSERT_EQ (pcl::io::savePCDFileBinary (path, emd_out), 0);
  pcl::PointCloud<ExponentialMapSignature> back;
  ASSERT_EQ (pcl::io::loadPCDFile (path, back), 0);
  ASSERT_EQ (back.size(), emd_out.size());
  for (std::size_t i = 0; i < back.size(); ++i)
    EXPECT_EQ (std::memcmp (&back[i], &emd_out[i], sizeof (ExponentialMapSignature)),
               0);
  std::remove (path.c_str());

  // Bad input: no polygons and a surface that cannot be triangulated (points on one
  // line) -> empty output, no crash. (A polygon-less cloud that can be triangulated is
  // described: MeshFeatureBase meshes it.)
  auto line = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (int i = 0; i < 20; ++i)
    line->emplace_back (0.1f * i, 0.f, 0.f);
  GeodesicSpinImageEstimation<pcl::PointXYZ> bad;
  bad.setInputCloud (line);
  bad.setRadiusSearch (radius);
  pcl::PointCloud<GeodesicSpinImageSignature> none;
  bad.compute (none);
  EXPECT_TRUE (none.empty());
}
