#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/common/file_checks.h>
#include <pcl_mchmm/features/pcl_descriptors.h>
#include <pcl_mchmm/io/checked_io.h>
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/mesh/stanford_conf.h>
#include <pcl_mchmm/point_types.h>
#include <pcl_mchmm/recognition/recognition_by_fitting.h>
#include <pcl_mchmm/recognition/scene_generator.h>
#include <pcl_mchmm/registration/assignment.h>
#include <pcl_mchmm/surface/mesh_subdivision.h>

#include <pcl/features/board.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/io/pcd_io.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/recognition/cg/geometric_consistency.h>
#include <pcl/recognition/cg/hough_3d.h>
#include <pcl/registration/sample_consensus_prerejective.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <Eigen/SVD>

#include "cloud_conversion.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <map>
#include <mutex>
#include <numeric>
#include <sstream>
#include <unordered_map>

namespace pcl_mchmm {
namespace recognition {

namespace {

double
secondsSince (std::chrono::steady_clock::time_point start)
{
  return std::chrono::duration<double> (std::chrono::steady_clock::now() - start)
      .count();
}

bool
fail (std::string* error, const std::string& message)
{
  if (error != nullptr)
    *error = message;
  return false;
}

/// FNV-1a (64 bit) over the bytes of a model cache's two PCD files, in hex: what the
/// .meta records at save and loadModel compares.
bool
cacheChecksum (const std::string& path, std::string& sum, std::string* error)
{
  std::uint64_t h = 1469598103934665603ull;
  for (const std::string& file : {path + ".keypoints.pcd", path}) {
    std::string bytes;
    if (!readWholeFile (file, bytes, error))
      return false;
    for (const unsigned char c : bytes)
      h = (h ^ c) * 1099511628211ull;
  }
  std::ostringstream out;
  out << std::hex << h;
  sum = out.str();
  return true;
}

/// A baseline model's histograms as a binary PCD with one FLOAT32 field "histogram" of
/// as many values as the descriptor has (352 SHOT, 135 RoPS, 33 FPFH).
bool
saveHistograms (const std::string& path, const Eigen::MatrixXf& histograms)
{
  pcl::PCLPointCloud2 cloud;
  pcl::PCLPointField field;
  field.name = "histogram";
  field.offset = 0;
  field.datatype = pcl::PCLPointField::FLOAT32;
  field.count = static_cast<std::uint32_t> (histograms.cols());
  cloud.fields.push_back (field);
  cloud.width = static_cast<std::uint32_t> (histograms.rows());
  cloud.height = 1;
  cloud.is_dense = true;
  cloud.point_step = static_cast<std::uint32_t> (sizeof (float) * histograms.cols());
  cloud.row_step = cloud.point_step * cloud.width;
  cloud.data.resize (cloud.row_step);
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows =
      histograms;
  std::memcpy (cloud.data.data(), rows.data(), cloud.data.size());
  pcl::PCDWriter writer;
  return writer.writeBinary (path, cloud) == 0;
}

/// saveHistograms' file back; false unless it is exactly that layout.
bool
loadHistograms (const std::string& path, Eigen::MatrixXf& histograms)
{
  pcl::PCLPointCloud2 cloud;
  if (!io::loadPCDFileChecked (path, cloud) || cloud.fields.size() != 1)
    return false;
  const pcl::PCLPointField& f = cloud.fields[0];
  const std::size_t n = static_cast<std::size_t> (cloud.width) * cloud.height;
  if (f.name != "histogram" || f.datatype != pcl::PCLPointField::FLOAT32 ||
      f.count == 0 || f.offset != 0 || cloud.point_step != sizeof (float) * f.count ||
      cloud.data.size() != n * cloud.point_step)
    return false;
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows (
      static_cast<Eigen::Index> (n), static_cast<Eigen::Index> (f.count));
  std::memcpy (rows.data(), cloud.data.data(), cloud.data.size());
  histograms = rows;
  return true;
}

using detail::toCloud;

pcl::PointCloud<pcl::Normal>::Ptr
toNormals (const std::vector<Eigen::Vector3d>& normals)
{
  pcl::PointCloud<pcl::Normal>::Ptr cloud (new pcl::PointCloud<pcl::Normal>);
  cloud->resize (normals.size());
  for (std::size_t i = 0; i < normals.size(); ++i)
    (*cloud)[i].getNormalVector3fMap() = normals[i].cast<float>();
  return cloud;
}

/** Deterministic voxel subsampling: the lowest-index vertex of every occupied voxel. */
std::vector<int>
voxelSample (const std::vector<Eigen::Vector3d>& points, double voxel)
{
  std::map<std::tuple<long, long, long>, int> first;
  for (int i = 0; i < static_cast<int> (points.size()); ++i) {
    const auto key =
        std::make_tuple (static_cast<long> (std::floor (points[i].x() / voxel)),
                         static_cast<long> (std::floor (points[i].y() / voxel)),
                         static_cast<long> (std::floor (points[i].z() / voxel)));
    first.emplace (key, i);
  }
  std::vector<int> out;
  out.reserve (first.size());
  for (const auto& kv : first)
    out.push_back (kv.second);
  std::sort (out.begin(), out.end());
  return out;
}

/** Points drawn uniformly over the surface, about one per spacing^2 of area (stochastic
 * rounding per face, fixed seed: deterministic), with their face normals. */
void
sampleSurface (const mesh::TriangleMesh& mesh,
               double spacing,
               std::vector<Eigen::Vector3d>& points,
               std::vector<Eigen::Vector3d>& normals)
{
  points.clear();
  normals.clear();
  mesh::SplitMix64 rng (0x5eed5u);
  const auto& F = mesh.faces();
  const auto& A = mesh.faceAreas();
  const auto& FN = mesh.faceNormals();
  for (std::size_t f = 0; f < F.size(); ++f) {
    const double expected = A[f] / (spacing * spacing);
    int n = static_cast<int> (expected);
    n += rng.uniform() < expected - n;
    for (int k = 0; k < n; ++k) {
      double u = rng.uniform(), v = rng.uniform();
      if (u + v > 1.0) {
        u = 1.0 - u;
        v = 1.0 - v;
      }
      const Eigen::Vector3d a = mesh.vertex (F[f][0]), b = mesh.vertex (F[f][1]),
                            c = mesh.vertex (F[f][2]);
      points.push_back (a + u * (b - a) + v * (c - a));
      normals.push_back (FN[f]);
    }
  }
}

} // namespace

bool
parseDescriptorType (const std::string& name, DescriptorType& type)
{
  if (name == "mchmm")
    type = DescriptorType::MCHMM;
  else if (name == "shot")
    type = DescriptorType::SHOT;
  else if (name == "rops")
    type = DescriptorType::RoPS;
  else if (name == "fpfh")
    type = DescriptorType::FPFH;
  else
    return false;
  return true;
}

bool
parseGroupingType (const std::string& name, GroupingType& type)
{
  if (name == "fitting")
    type = GroupingType::Fitting;
  else if (name == "gc")
    type = GroupingType::GC;
  else if (name == "hough")
    type = GroupingType::Hough;
  else if (name == "prerejective")
    type = GroupingType::Prerejective;
  else
    return false;
  return true;
}

std::string
toString (DescriptorType type)
{
  switch (type) {
  case DescriptorType::MCHMM:
    return "mchmm";
  case DescriptorType::SHOT:
    return "shot";
  case DescriptorType::RoPS:
    return "rops";
  case DescriptorType::FPFH:
    return "fpfh";
  }
  return "unknown";
}

GroupingType
defaultGrouping (DescriptorType type)
{
  switch (type) {
  case DescriptorType::MCHMM:
    return GroupingType::Fitting;
  case DescriptorType::FPFH:
    return GroupingType::Prerejective;
  default:
    return GroupingType::GC;
  }
}

bool
BaselineSettings::validate (std::string* error) const
{
  auto bad = [&] (const std::string& what) {
    if (error)
      *error = "BaselineSettings: " + what;
    return false;
  };
  auto positive = [] (double x) { return x > 0.0 && std::isfinite (x); };
  if (!positive (scene_sampling_ratio) || !positive (model_sampling_ratio))
    return bad ("scene_sampling_ratio and model_sampling_ratio must be > 0");
  if (!std::isfinite (surface_spacing_ratio))
    return bad ("surface_spacing_ratio must be finite");
  if (!positive (normal_radius_ratio))
    return bad ("normal_radius_ratio must be > 0");
  if (!positive (shot_radius_ratio) || !positive (rops_radius_ratio) ||
      !positive (fpfh_radius_ratio))
    return bad ("shot/rops/fpfh_radius_ratio must be > 0");
  if (!(max_squared_distance > 0.0))
    return bad ("max_squared_distance must be > 0 (+inf: no cut)");
  if (!positive (gc_size_ratio) || gc_threshold < 3)
    return bad ("gc_size_ratio must be > 0 and gc_threshold >= 3");
  if (hypotheses_per_model < 1)
    return bad ("hypotheses_per_model must be >= 1");
  if (prerejective_iterations < 1 || prerejective_randomness < 1)
    return bad ("prerejective_iterations and prerejective_randomness must be >= 1");
  if (!(prerejective_similarity > 0.0 && prerejective_similarity < 1.0))
    return bad ("prerejective_similarity must be in (0, 1)");
  if (!positive (prerejective_inlier_ratio))
    return bad ("prerejective_inlier_ratio must be > 0");
  if (!(prerejective_inclusion_fraction >= 0.0 &&
        prerejective_inclusion_fraction <= 1.0))
    return bad ("prerejective_inclusion_fraction must be in [0, 1]");
  return true;
}

std::string
toString (GroupingType type)
{
  switch (type) {
  case GroupingType::Fitting:
    return "fitting";
  case GroupingType::GC:
    return "gc";
  case GroupingType::Hough:
    return "hough";
  case GroupingType::Prerejective:
    return "prerejective";
  }
  return "unknown";
}

void
poseError (const Eigen::Matrix4d& estimate,
           const Eigen::Matrix4d& truth,
           double& rotation_deg,
           double& translation)
{
  rotation_deg = mesh::rotationErrorDegrees (estimate.topLeftCorner<3, 3>(),
                                             truth.topLeftCorner<3, 3>());
  translation = (estimate.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm();
}

// --- RecognitionByFitting ------------------------------------------------------------

RecognitionByFitting::RecognitionByFitting() = default;
RecognitionByFitting::~RecognitionByFitting() = default;

double
RecognitionByFitting::saliencyDiagonal() const
{
  return settings_.descriptor.saliency.diagonal > 0.0
             ? settings_.descriptor.saliency.diagonal
             : settings_.support_radius / 0.05;
}

double
RecognitionByFitting::icpStartGate() const
{
  return settings_.icp_start_gate > 0.0 ? settings_.icp_start_gate
                                        : settings_.support_radius;
}

Eigen::Matrix4d
RecognitionByFitting::refinedPose (const LibraryModel& model,
                                   const Eigen::Matrix4d& pose) const
{
  return verifier_->icp (model.samples,
                         model.sample_normals,
                         pose,
                         icpStartGate(),
                         settings_.icp_iterations,
                         settings_.icp_check_iteration,
                         settings_.icp_min_visible_fraction);
}

double
RecognitionByFitting::inlierThreshold() const
{
  return settings_.ransac.inlier_threshold > 0.0 ? settings_.ransac.inlier_threshold
                                                 : 0.5 * settings_.support_radius;
}

Eigen::Vector4d
RecognitionByFitting::supportPlane (const mesh::TriangleMesh& scene) const
{
  const double dk = settings_.support_radius;
  const double tol = settings_.support_plane_distance_ratio * dk;
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();
  if (tol > 0.0) {
    // RANSAC plane on a 0.25 d_K voxel subsample (PCL's SACSegmentation is seeded with
    // a constant unless setRandom is called: deterministic).
    const std::vector<int> sub = voxelSample (scene.vertices(), 0.25 * dk);
    std::vector<Eigen::Vector3d> pts;
    for (int v : sub)
      pts.push_back (scene.vertex (v));
    pcl::SACSegmentation<pcl::PointXYZ> seg;
    seg.setModelType (pcl::SACMODEL_PLANE);
    seg.setMethodType (pcl::SAC_RANSAC);
    // Fitted tightly (0.1 d_K, ~6 sigma of the generated scanner noise) so that curved
    // objects cannot pass for a plane (two sphere caps tangent to one plane hold ~25%
    // of a scan within 0.25 d_K); the exclusion band is then tol.
    seg.setDistanceThreshold (std::min (tol, 0.1 * dk));
    seg.setMaxIterations (500);
    seg.setInputCloud (toCloud (pts));
    pcl::PointIndices inliers;
    pcl::ModelCoefficients coefficients;
    seg.segment (inliers, coefficients);
    // Only a dominant plane (> 30% of the scene) is a support plane.
    if (coefficients.values.size() == 4 && inliers.indices.size() > 0.3 * pts.size())
      for (int k = 0; k < 4; ++k)
        plane[k] = coefficients.values[k];
  }
  return plane;
}

namespace {

/// Whether `p` lies within `tol` of `plane` (never, for a zero plane).
bool
onPlane (const Eigen::Vector4d& plane, const Eigen::Vector3d& p, double tol)
{
  const double n = plane.head<3>().norm();
  return n > 0.0 && std::abs (plane.head<3>().dot (p) + plane[3]) / n < tol;
}

} // namespace

std::vector<int>
RecognitionByFitting::selectSceneKeypoints (const mesh::TriangleMesh& scene,
                                            const std::vector<int>& candidates) const
{
  std::vector<int> out;
  const double tol = settings_.support_plane_distance_ratio * settings_.support_radius;
  const Eigen::Vector4d plane = supportPlane (scene);
  // A vertex on or next to a depth-jump border gets no valid rings (measured: ~70% of
  // the grid vertices rejected by the describer on generated scenes were), so those
  // are skipped before the costly description.
  const auto& nbrs = scene.vertexNeighbors();
  auto nearBorder = [&] (int v) {
    if (scene.isBoundaryVertex (v) || nbrs.degree (v) < 3)
      return true;
    for (const int* u = nbrs.begin (v); u != nbrs.end (v); ++u)
      if (scene.isBoundaryVertex (*u))
        return true;
    return false;
  };
  for (int v : candidates)
    if (!nearBorder (v) && !onPlane (plane, scene.vertex (v), tol))
      out.push_back (v);
  // Over the cap: the most salient ones (candidates in saliency order), or an even
  // subset of a grid (candidates in vertex order, i.e. image rows).
  const std::size_t cap = std::max (0, settings_.scene_keypoints);
  if (out.size() > cap) {
    std::vector<int> kept;
    const bool grid = settings_.scene_keypoint_spacing > 0.0;
    for (std::size_t k = 0; k < cap; ++k)
      kept.push_back (out[grid ? k * out.size() / cap : k]);
    out.swap (kept);
  }
  return out;
}

bool
RecognitionByFitting::describeMesh (const mesh::TriangleMesh::ConstPtr& mesh,
                                    bool is_scene,
                                    std::vector<Eigen::Vector3d>& kp,
                                    std::vector<Eigen::Vector3d>& kn,
                                    std::vector<int>& kv,
                                    std::vector<features::KeypointDescription>& mchmm,
                                    Eigen::MatrixXf& histograms,
                                    std::string* error)
{
  kp.clear();
  kn.clear();
  kv.clear();
  mchmm.clear();
  histograms.resize (0, 0);
  const double dk = settings_.support_radius;
  if (!(dk > 0.0) || !std::isfinite (dk))
    return fail (error, "RecognitionByFitting: support_radius must be > 0");
  auto start = std::chrono::steady_clock::now();
  if (descriptor_ == DescriptorType::MCHMM) {
    features::MCHMMSettings s = settings_.descriptor;
    s.support_radius = dk;
    s.num_threads = settings_.num_threads;
    // Scene: more candidates than needed, since those on the support plane are dropped.
    s.saliency.max_keypoints =
        is_scene ? 4 * settings_.scene_keypoints : settings_.model_keypoints;
    // The detector's filter scale eps follows its size reference D; left to default,
    // D is each mesh's own box diagonal, so a scene (a metre of clutter) is filtered
    // ~4x coarser than a 275 mm model and their keypoints land on different spots.
    // One metric D for models and scene makes eps a shared length like d_K.
    s.saliency.diagonal = saliencyDiagonal();
    const bool grid = is_scene ? settings_.scene_keypoint_spacing > 0.0
                               : settings_.model_keypoint_spacing > 0.0;
    s.compute_saliency = !grid || s.observations.usesSaliency();
    if (is_scene) {
      s.saliency.threshold = settings_.scene_saliency_threshold;
      s.saliency.nms_radius_ratio = settings_.scene_nms_radius_ratio;
      s.saliency.border_margin_ratio = settings_.scene_border_margin_ratio;
    }
    features::MCHMMDescriber describer (s);
    std::string why;
    if (!describer.setMesh (mesh, &why))
      return fail (error, why);
    if (is_scene)
      timings_.scene_setup += secondsSince (start);
    start = std::chrono::steady_clock::now();
    std::vector<int> vertices =
        grid ? voxelSample (mesh->vertices(),
                            (is_scene ? settings_.scene_keypoint_spacing
                                      : settings_.model_keypoint_spacing) *
                                dk)
             : describer.saliency().keypoints;
    if (is_scene)
      vertices = selectSceneKeypoints (*mesh, vertices);
    std::vector<features::KeypointDescription> all;
    describer.describe (vertices, all);
    for (auto& d : all)
      if (d.valid) {
        kv.push_back (d.vertex);
        kp.push_back (mesh->vertex (d.vertex));
        kn.push_back (describer.curvature().normals[d.vertex]);
        mchmm.push_back (std::move (d));
      }
    if (is_scene)
      timings_.scene_describe += secondsSince (start);
    return true;
  }
  if (!describeBaseline (*mesh, is_scene, kp, kn, kv, histograms, error))
    return false;
  if (is_scene)
    timings_.scene_describe += secondsSince (start);
  return true;
}

bool
RecognitionByFitting::describeBaseline (const mesh::TriangleMesh& mesh,
                                        bool is_scene,
                                        std::vector<Eigen::Vector3d>& kp,
                                        std::vector<Eigen::Vector3d>& kn,
                                        std::vector<int>& kv,
                                        Eigen::MatrixXf& histograms,
                                        std::string* error)
{
  const BaselineSettings& b = settings_.baseline;
  std::string why;
  if (!b.validate (&why))
    return fail (error, "RecognitionByFitting: " + why);
  const double dk = settings_.support_radius;
  // The support surface and, per point, the mesh vertex it is (-1 for a resampled
  // model point).
  features::DescriptorSurface surface;
  std::vector<int> vertex_of;
  if (!is_scene && descriptor_ != DescriptorType::RoPS && b.surface_spacing_ratio > 0.0)
    sampleSurface (mesh, b.surface_spacing_ratio * dk, surface.points, surface.normals);
  else {
    surface.points = mesh.vertices();
    surface.normals = mesh.vertexNormals();
    if (descriptor_ == DescriptorType::RoPS)
      surface.triangles = mesh.faces();
  }
  vertex_of.assign (surface.points.size(), -1);
  if (surface.points.size() == mesh.vertices().size())
    std::iota (vertex_of.begin(), vertex_of.end(), 0);
  if (is_scene) {
    for (std::size_t i = 0; i < surface.points.size(); ++i)
      if (surface.normals[i].dot (settings_.verification.viewpoint -
                                  surface.points[i]) < 0.0)
        surface.normals[i] = -surface.normals[i];
    // The table is no model surface: off the support plane only, so that neither the
    // keypoints nor the supports of the objects' lower parts see it.
    const double tol = settings_.support_plane_distance_ratio * dk;
    const Eigen::Vector4d plane =
        b.remove_support_plane ? supportPlane (mesh) : Eigen::Vector4d::Zero();
    std::vector<int> index (surface.points.size(), -1);
    features::DescriptorSurface kept;
    std::vector<int> kept_vertex;
    for (std::size_t i = 0; i < surface.points.size(); ++i)
      if (!onPlane (plane, surface.points[i], tol)) {
        index[i] = static_cast<int> (kept.points.size());
        kept.points.push_back (surface.points[i]);
        kept.normals.push_back (surface.normals[i]);
        kept_vertex.push_back (static_cast<int> (i));
      }
    for (const auto& t : surface.triangles)
      if (index[t[0]] >= 0 && index[t[1]] >= 0 && index[t[2]] >= 0)
        kept.triangles.emplace_back (index[t[0]], index[t[1]], index[t[2]]);
    surface = std::move (kept);
    vertex_of.swap (kept_vertex);
  }
  if (surface.points.empty())
    return fail (error, "RecognitionByFitting: no surface left to describe");
  {
    // Descriptors that bin normal angles need normals from one metric scale on both
    // sides: 1-ring normals of a scan with 0.3 mm noise on 1.2 mm pixels tilt by ~20
    // degrees, while a 3 mm-edge model's are smooth. PCA normals over
    // normal_radius_ratio d_K, oriented like the surface's.
    auto cloud = toCloud (surface.points);
    pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne;
    ne.setNumberOfThreads (std::max (1, settings_.num_threads));
    ne.setRadiusSearch (b.normal_radius_ratio * dk);
    ne.setInputCloud (cloud);
    pcl::PointCloud<pcl::Normal> pca;
    ne.compute (pca);
    for (std::size_t i = 0; i < surface.points.size(); ++i) {
      const Eigen::Vector3d n = pca[i].getNormalVector3fMap().cast<double>();
      if (n.allFinite() && n.norm() > 0.5)
        surface.normals[i] = n.dot (surface.normals[i]) < 0.0 ? -n : n;
    }
  }
  const std::vector<int> samples =
      voxelSample (surface.points,
                   (is_scene ? b.scene_sampling_ratio : b.model_sampling_ratio) * dk);
  features::PCLDescriptorType type = features::PCLDescriptorType::SHOT;
  double radius = b.shot_radius_ratio * dk;
  if (descriptor_ == DescriptorType::RoPS) {
    type = features::PCLDescriptorType::RoPS;
    radius = b.rops_radius_ratio * dk;
  }
  else if (descriptor_ == DescriptorType::FPFH) {
    type = features::PCLDescriptorType::FPFH;
    radius = b.fpfh_radius_ratio * dk;
  }
  Eigen::MatrixXf all;
  std::vector<char> valid;
  if (!features::computePCLDescriptors (
          type, surface, samples, radius, settings_.num_threads, all, valid, &why))
    return fail (error, "RecognitionByFitting: " + why);
  std::vector<int> rows;
  for (std::size_t i = 0; i < samples.size(); ++i)
    if (valid[i]) {
      rows.push_back (static_cast<int> (i));
      kp.push_back (surface.points[samples[i]]);
      kn.push_back (surface.normals[samples[i]]);
      kv.push_back (vertex_of[samples[i]]);
    }
  histograms.resize (static_cast<Eigen::Index> (rows.size()), all.cols());
  for (std::size_t r = 0; r < rows.size(); ++r)
    histograms.row (static_cast<Eigen::Index> (r)) = all.row (rows[r]);
  return true;
}

void
RecognitionByFitting::addPreparedModel (LibraryModel&& m)
{
  // Verification / ICP samples: about model_samples vertices on a voxel grid.
  const double voxel = std::sqrt (m.mesh->totalArea() /
                                  std::max (1, settings_.verification.model_samples));
  m.samples.clear();
  m.sample_normals.clear();
  for (int v : voxelSample (m.mesh->vertices(), voxel)) {
    m.samples.push_back (m.mesh->vertex (v));
    m.sample_normals.push_back (m.mesh->vertexNormals()[v]);
  }
  // The JR self terms L̄_ii depend on the model alone: computed once here, not for
  // every scene (~0.6 s of serial work per scene for 2,700 model keypoints).
  m.self_terms.assign (m.mchmm.size(), 0.0);
  m.self_terms_normalized = settings_.score.normalized;
  const int n = static_cast<int> (m.mchmm.size());
#pragma omp parallel for schedule(dynamic, 8)                                          \
    num_threads(std::max(1, settings_.num_threads))
  for (int i = 0; i < n; ++i)
    m.self_terms[i] = hmm::meanLogLikelihood (
        m.mchmm[i].model, m.mchmm[i].observations, m.self_terms_normalized);
  models_.push_back (std::move (m));
}

bool
RecognitionByFitting::libraryMesh (
    const std::shared_ptr<const mesh::TriangleMesh>& mesh,
    std::shared_ptr<const mesh::TriangleMesh>& out,
    std::string* error) const
{
  out = mesh;
  double max_edge = 0.0;
  if (descriptor_ == DescriptorType::MCHMM)
    max_edge = settings_.model_max_edge_ratio;
  else if (descriptor_ == DescriptorType::RoPS)
    max_edge = settings_.baseline.surface_spacing_ratio;
  if (!(max_edge > 0.0))
    return true;
  auto split = std::make_shared<mesh::TriangleMesh>();
  std::string why;
  if (!surface::subdivideLongEdges (
          *mesh, max_edge * settings_.support_radius, *split, &why))
    return fail (error, "RecognitionByFitting: " + why);
  out = split;
  return true;
}

bool
RecognitionByFitting::addModel (const std::string& name,
                                std::shared_ptr<const mesh::TriangleMesh> mesh,
                                std::string* error)
{
  if (!mesh || mesh->empty())
    return fail (error, "addModel: model '" + name + "' is empty");
  LibraryModel m;
  m.name = name;
  if (!libraryMesh (mesh, m.mesh, error))
    return false;
  if (!describeMesh (m.mesh,
                     false,
                     m.keypoints,
                     m.keypoint_normals,
                     m.keypoint_vertices,
                     m.mchmm,
                     m.histograms,
                     error))
    return false;
  if (m.keypoints.size() < 3)
    return fail (error,
                 "addModel: model '" + name + "' gave fewer than 3 valid keypoints");
  addPreparedModel (std::move (m));
  return true;
}

std::vector<std::pair<std::string, double>>
RecognitionByFitting::cacheSettings (const mesh::TriangleMesh& mesh) const
{
  std::vector<std::pair<std::string, double>> out = {
      {"support_radius", settings_.support_radius},
      {"vertices", mesh.numVertices()},
      {"diagonal", mesh.boundingBoxDiagonal()},
      {"saliency_diagonal", saliencyDiagonal()},
      {"model_keypoint_spacing", settings_.model_keypoint_spacing},
      {"model_max_edge_ratio", settings_.model_max_edge_ratio},
      {"model_keypoints", settings_.model_keypoints},
      {"baseline_model_sampling", settings_.baseline.model_sampling_ratio},
      {"baseline_surface_spacing", settings_.baseline.surface_spacing_ratio},
      {"baseline_normal_radius", settings_.baseline.normal_radius_ratio},
      {"baseline_shot_radius", settings_.baseline.shot_radius_ratio},
      {"baseline_rops_radius", settings_.baseline.rops_radius_ratio},
      {"baseline_fpfh_radius", settings_.baseline.fpfh_radius_ratio}};
  for (const auto& [name, value] :
       features::descriptionFingerprint (settings_.descriptor))
    out.emplace_back ("descriptor." + name, value);
  return out;
}

bool
RecognitionByFitting::saveModel (int index,
                                 const std::string& path,
                                 std::string* error) const
{
  if (index < 0 || index >= numModels())
    return fail (error, "saveModel: no model " + std::to_string (index));
  const LibraryModel& m = models_[index];
  pcl::PointCloud<pcl::PointXYZINormal> kp;
  for (std::size_t i = 0; i < m.keypoints.size(); ++i) {
    pcl::PointXYZINormal p;
    p.getVector3fMap() = m.keypoints[i].cast<float>();
    p.getNormalVector3fMap() = m.keypoint_normals[i].cast<float>();
    p.intensity = static_cast<float> (m.keypoint_vertices[i]);
    kp.push_back (p);
  }
  // Atomic: every file goes to a unique temporary name first (writeFileAtomically);
  // the old .meta (which makes a cache loadable) is removed before and the new one
  // written last, so an interrupted save leaves no cache that would load, never a
  // mixed one.
  std::remove ((path + ".meta").c_str());
  std::string why;
  const auto savePCD = [&] (const std::string& target, const auto& cloud) {
    return writeFileAtomically (
        target,
        [&] (const std::string& tmp) {
          return pcl::io::savePCDFileBinary (tmp, cloud) == 0;
        },
        &why);
  };
  bool ok = savePCD (path + ".keypoints.pcd", kp);
  if (ok && descriptor_ == DescriptorType::MCHMM) {
    pcl::PointCloud<MCHMMSignature> sig;
    for (const auto& d : m.mchmm) {
      MCHMMSignature s;
      toSignature (d.model, d.observations, s);
      sig.push_back (s);
    }
    ok = savePCD (path, sig);
  }
  else if (ok)
    ok = writeFileAtomically (
        path,
        [&] (const std::string& tmp) { return saveHistograms (tmp, m.histograms); },
        &why);
  std::ostringstream meta;
  meta << "descriptor " << toString (descriptor_) << "\n" << std::setprecision (17);
  for (const auto& [key, value] : cacheSettings (*m.mesh))
    meta << key << " " << value << "\n";
  std::string sum;
  ok = ok && cacheChecksum (path, sum, &why);
  meta << "checksum " << sum << "\n";
  if (!ok || !writeTextAtomically (path + ".meta", meta.str(), &why))
    return fail (error, "saveModel: cannot write " + path + " (" + why + ")");
  return true;
}

bool
RecognitionByFitting::loadModel (const std::string& name,
                                 std::shared_ptr<const mesh::TriangleMesh> mesh,
                                 const std::string& path,
                                 std::string* error)
{
  if (!mesh || mesh->empty())
    return fail (error, "loadModel: model '" + name + "' is empty");
  std::ifstream meta (path + ".meta");
  if (!meta)
    return fail (error, "loadModel: no cache " + path);
  std::shared_ptr<const mesh::TriangleMesh> described;
  if (!libraryMesh (mesh, described, error))
    return false;
  std::map<std::string, std::string> kv;
  std::string key, value;
  while (meta >> key >> value)
    kv[key] = value;
  bool same = kv["descriptor"] == toString (descriptor_);
  for (const auto& [k, v] : cacheSettings (*described))
    same =
        same && kv.count (k) &&
        std::abs (std::atof (kv[k].c_str()) - v) <= 1e-9 * std::max (1.0, std::abs (v));
  if (!same)
    return fail (error,
                 "loadModel: cache " + path + " is for other settings or another mesh");
  // A cache whose files were changed after the save (truncated, bit flips that still
  // parse) is not loaded: the caller describes the model again.
  std::string sum;
  if (!cacheChecksum (path, sum, error) || kv["checksum"] != sum)
    return fail (
        error, "loadModel: cache " + path + " does not match its checksum (corrupted)");
  LibraryModel m;
  m.name = name;
  m.mesh = described;
  pcl::PointCloud<pcl::PointXYZINormal> kp;
  if (!io::loadPCDFileChecked (path + ".keypoints.pcd", kp))
    return fail (error, "loadModel: cannot read " + path + ".keypoints.pcd");
  // The vertex index rides in a float: finite, integral and in range before any cast
  // (-1 for a baseline's resampled point, which is no mesh vertex).
  const float lowest = descriptor_ == DescriptorType::MCHMM ? 0.f : -1.f;
  for (const auto& p : kp)
    if (!(p.intensity >= lowest && p.intensity < described->numVertices()) ||
        p.intensity != std::floor (p.intensity) || !p.getVector3fMap().allFinite() ||
        !p.getNormalVector3fMap().allFinite())
      return fail (error, "loadModel: invalid keypoint in " + path + ".keypoints.pcd");
  if (descriptor_ == DescriptorType::MCHMM) {
    pcl::PointCloud<MCHMMSignature> sig;
    std::string why;
    if (!io::loadPCDFileWithEveryField (path, sig, &why) || sig.size() != kp.size())
      return fail (error,
                   "loadModel: cannot read " + path + (why.empty() ? "" : ": " + why));
    for (std::size_t i = 0; i < sig.size(); ++i) {
      features::KeypointDescription d;
      d.vertex = static_cast<int> (kp[i].intensity);
      d.valid = fromSignature (sig[i], d.model, d.observations);
      if (!d.valid)
        return fail (error, "loadModel: invalid signature in " + path);
      m.mchmm.push_back (std::move (d));
    }
  }
  else if (!loadHistograms (path, m.histograms) ||
           m.histograms.rows() != static_cast<Eigen::Index> (kp.size()) ||
           !m.histograms.allFinite())
    return fail (error, "loadModel: cannot read " + path);
  for (const auto& p : kp) {
    m.keypoints.push_back (p.getVector3fMap().cast<double>());
    m.keypoint_normals.push_back (p.getNormalVector3fMap().cast<double>());
    m.keypoint_vertices.push_back (static_cast<int> (p.intensity));
  }
  addPreparedModel (std::move (m));
  return true;
}

bool
RecognitionByFitting::setScene (std::shared_ptr<const mesh::TriangleMesh> scene,
                                std::string* error)
{
  timings_ = RecognitionTimings();
  scene_ = scene;
  cost_.clear();
  if (!scene || scene->empty())
    return fail (error, "setScene: the scene mesh is empty");
  if (grouping_ == GroupingType::Prerejective && descriptor_ != DescriptorType::FPFH &&
      descriptor_ != DescriptorType::SHOT)
    return fail (error,
                 "setScene: the prerejective grouping needs fpfh or shot features");
  if (!describeMesh (scene,
                     true,
                     scene_keypoints_,
                     scene_normals_,
                     scene_vertices_,
                     scene_mchmm_,
                     scene_histograms_,
                     error))
    return false;
  scene_active_.assign (scene_keypoints_.size(), 1);
  auto start = std::chrono::steady_clock::now();
  verifier_.reset (new SceneVerifier);
  if (!verifier_->setScene (scene, settings_.verification, error))
    return false;
  timings_.scene_setup += secondsSince (start);

  start = std::chrono::steady_clock::now();
  cost_.resize (models_.size());
  if (descriptor_ == DescriptorType::MCHMM) {
    // Rows are the scene keypoints here, so the pre-filter keeps, per scene keypoint,
    // its top-k model keypoints (the dense model side is the one to shortlist); JR and
    // Smyth are symmetric, so the transpose is the model x scene matrix itself.
    std::vector<hmm::ScoredKeypoint> scene_side;
    for (const auto& d : scene_mchmm_)
      scene_side.push_back (hmm::makeScoredKeypoint (
          d.model, d.observations, settings_.score.normalized));
    hmm::ScoreMatrixSettings ss = settings_.score;
    ss.num_threads = settings_.num_threads;
    for (std::size_t m = 0; m < models_.size(); ++m) {
      const LibraryModel& lm = models_[m];
      std::vector<hmm::ScoredKeypoint> model_side;
      for (std::size_t i = 0; i < lm.mchmm.size(); ++i) {
        hmm::ScoredKeypoint k;
        k.model = &lm.mchmm[i].model;
        k.observations = &lm.mchmm[i].observations;
        // Cached at addModel / loadModel (computeCostMatrix recomputes them when the
        // normalisation has changed since).
        k.self_term = lm.self_terms[i];
        k.self_term_normalized = lm.self_terms_normalized;
        k.has_self_term = true;
        model_side.push_back (k);
      }
      std::string why;
      Eigen::MatrixXd scene_by_model;
      if (!hmm::computeCostMatrix (scene_side, model_side, ss, scene_by_model, &why))
        return fail (error, "setScene: cost matrix: " + why);
      cost_[m] = scene_by_model.transpose();
    }
  }
  else {
    // Squared L2 between the histograms (brute force; deterministic).
    const Eigen::MatrixXf& S = scene_histograms_;
    const Eigen::VectorXf s2 = S.rowwise().squaredNorm();
    for (std::size_t m = 0; m < models_.size(); ++m) {
      const Eigen::MatrixXf& M = models_[m].histograms;
      if (M.cols() != S.cols())
        return fail (error,
                     "setScene: model " + models_[m].name +
                         " was described with another descriptor");
      Eigen::MatrixXf D = -2.0f * (M * S.transpose());
      D.colwise() += M.rowwise().squaredNorm();
      D.rowwise() += s2.transpose();
      cost_[m] = D.cast<double>().cwiseMax (0.0);
    }
  }
  timings_.matching += secondsSince (start);
  return true;
}

bool
RecognitionByFitting::correspondences (int index, pcl::Correspondences& out) const
{
  out.clear();
  if (index < 0 || index >= static_cast<int> (cost_.size()))
    return false;
  Eigen::MatrixXd C = cost_[index];
  for (int j = 0; j < C.cols(); ++j)
    if (!scene_active_[j])
      C.col (j).setConstant (std::numeric_limits<double>::infinity());
  if (descriptor_ != DescriptorType::MCHMM) {
    // PCL convention: for each scene keypoint its nearest model descriptor, kept when
    // the squared distance is below max_squared_distance (+inf by default).
    for (int j = 0; j < C.cols(); ++j) {
      if (!scene_active_[j] || C.rows() == 0)
        continue;
      Eigen::Index i;
      const double d = C.col (j).minCoeff (&i);
      if (d < settings_.baseline.max_squared_distance)
        out.emplace_back (static_cast<int> (i), j, static_cast<float> (d));
    }
  }
  else if (settings_.matches_per_scene_keypoint > 0) {
    for (int j = 0; j < C.cols(); ++j) {
      std::vector<int> rows;
      for (int i = 0; i < C.rows(); ++i)
        if (std::isfinite (C (i, j)))
          rows.push_back (i);
      const std::size_t k =
          std::min<std::size_t> (settings_.matches_per_scene_keypoint, rows.size());
      std::partial_sort (
          rows.begin(), rows.begin() + k, rows.end(), [&] (int a, int b) {
            return C (a, j) < C (b, j) || (C (a, j) == C (b, j) && a < b);
          });
      for (std::size_t r = 0; r < k; ++r)
        out.emplace_back (rows[r], j, static_cast<float> (C (rows[r], j)));
    }
  }
  else {
    std::vector<int> row_to_col;
    registration::AssignmentSettings as;
    as.dummy_quantile = settings_.assignment_quantile;
    if (!registration::solveAssignment (C, row_to_col, nullptr, as))
      return false;
    for (int i = 0; i < static_cast<int> (row_to_col.size()); ++i)
      if (row_to_col[i] >= 0 && std::isfinite (C (i, row_to_col[i])))
        out.emplace_back (i, row_to_col[i], static_cast<float> (C (i, row_to_col[i])));
  }
  std::stable_sort (out.begin(),
                    out.end(),
                    [] (const pcl::Correspondence& a, const pcl::Correspondence& b) {
                      return a.distance < b.distance;
                    });
  return true;
}

void
RecognitionByFitting::hypothesesFor (int index,
                                     std::vector<RecognitionHypothesis>& out) const
{
  out.clear();
  pcl::Correspondences corr;
  if (!correspondences (index, corr) || corr.size() < 3)
    return;
  const LibraryModel& model = models_[index];
  auto make = [&] (const Eigen::Matrix4d& pose, int inliers) {
    RecognitionHypothesis h;
    h.model = index;
    h.name = model.name;
    h.pose = pose;
    h.correspondences = static_cast<int> (corr.size());
    h.pose_inliers = inliers;
    out.push_back (h);
  };
  const double tau_in = inlierThreshold();
  const bool pcl_baseline = descriptor_ != DescriptorType::MCHMM;
  const int max_hypotheses = pcl_baseline ? settings_.baseline.hypotheses_per_model
                                          : settings_.max_hypotheses_per_model;
  if (grouping_ == GroupingType::Prerejective) {
    Eigen::Matrix4d pose;
    int inliers = 0;
    if (prerejectivePose (index, pose, inliers))
      make (pose, inliers);
    return;
  }
  if (grouping_ == GroupingType::Fitting) {
    std::vector<std::pair<int, int>> pairs;
    for (const auto& c : corr)
      pairs.emplace_back (c.index_query, c.index_match);
    registration::RigidRANSACSettings rs = settings_.ransac;
    rs.inlier_threshold = tau_in;
    // Sequential RANSAC: the consensus of a clutter pose can beat the true one (on
    // generated scenes 4-16 of ~110 assignment pairs are right), so after each pose its
    // inliers are set aside and the rest is searched again; verification decides.
    for (int h = 0; h < max_hypotheses && pairs.size() >= 3; ++h) {
      registration::RigidRANSACResult result;
      // The normals only act with rs.normal_lever > 0 (default 0).
      if (!registration::estimateRigidRANSAC (model.keypoints,
                                              scene_keypoints_,
                                              pairs,
                                              rs,
                                              result,
                                              model.keypoint_normals,
                                              scene_normals_))
        break;
      make (result.transformation, static_cast<int> (result.inliers.size()));
      std::vector<char> used (pairs.size(), 0);
      for (int k : result.inliers)
        used[k] = 1;
      std::vector<std::pair<int, int>> rest;
      for (std::size_t k = 0; k < pairs.size(); ++k)
        if (!used[k])
          rest.push_back (pairs[k]);
      pairs.swap (rest);
    }
    return;
  }
  auto model_cloud = toCloud (model.keypoints);
  auto scene_cloud = toCloud (scene_keypoints_);
  pcl::CorrespondencesPtr cptr (new pcl::Correspondences (corr));
  std::vector<Eigen::Matrix4f, Eigen::aligned_allocator<Eigen::Matrix4f>> poses;
  std::vector<pcl::Correspondences> clusters;
  if (grouping_ == GroupingType::GC) {
    pcl::GeometricConsistencyGrouping<pcl::PointXYZ, pcl::PointXYZ> gc;
    if (pcl_baseline) {
      gc.setGCSize (settings_.baseline.gc_size_ratio * settings_.support_radius);
      gc.setGCThreshold (settings_.baseline.gc_threshold);
    }
    else {
      gc.setGCSize (settings_.gc_size > 0.0 ? settings_.gc_size : tau_in);
      gc.setGCThreshold (settings_.gc_threshold);
    }
    gc.setInputCloud (model_cloud);
    gc.setSceneCloud (scene_cloud);
    gc.setModelSceneCorrespondences (cptr);
    gc.recognize (poses, clusters);
  }
  else {
    // BOARD frames on the keypoints, over the full surfaces.
    auto frames = [&] (const std::vector<Eigen::Vector3d>& kp,
                       const mesh::TriangleMesh& mesh,
                       bool towards_viewpoint) {
      pcl::BOARDLocalReferenceFrameEstimation<pcl::PointXYZ,
                                              pcl::Normal,
                                              pcl::ReferenceFrame>
          rf;
      std::vector<Eigen::Vector3d> N = mesh.vertexNormals();
      if (towards_viewpoint)
        for (std::size_t i = 0; i < N.size(); ++i)
          if (N[i].dot (settings_.verification.viewpoint -
                        mesh.vertex (static_cast<int> (i))) < 0.0)
            N[i] = -N[i];
      rf.setFindHoles (true);
      rf.setRadiusSearch (settings_.support_radius);
      rf.setInputCloud (toCloud (kp));
      rf.setInputNormals (toNormals (N));
      rf.setSearchSurface (toCloud (mesh.vertices()));
      pcl::PointCloud<pcl::ReferenceFrame>::Ptr out (
          new pcl::PointCloud<pcl::ReferenceFrame>);
      rf.compute (*out);
      return out;
    };
    pcl::Hough3DGrouping<pcl::PointXYZ,
                         pcl::PointXYZ,
                         pcl::ReferenceFrame,
                         pcl::ReferenceFrame>
        hough;
    hough.setHoughBinSize (settings_.hough_bin > 0.0 ? settings_.hough_bin
                                                     : settings_.support_radius);
    hough.setHoughThreshold (settings_.hough_threshold);
    hough.setUseInterpolation (true);
    hough.setUseDistanceWeight (false);
    hough.setInputCloud (model_cloud);
    hough.setInputRf (frames (model.keypoints, *model.mesh, false));
    hough.setSceneCloud (scene_cloud);
    hough.setSceneRf (frames (scene_keypoints_, *scene_, true));
    hough.setModelSceneCorrespondences (cptr);
    hough.recognize (poses, clusters);
  }
  std::vector<int> order (poses.size());
  std::iota (order.begin(), order.end(), 0);
  std::stable_sort (order.begin(), order.end(), [&] (int a, int b) {
    return clusters[a].size() > clusters[b].size();
  });
  // Gotcha 1: a cluster whose RANSAC failed comes back with the identity pose.
  order.erase (std::remove_if (order.begin(),
                               order.end(),
                               [&] (int k) {
                                 const Eigen::Matrix4d T = poses[k].cast<double>();
                                 return T.isIdentity (1e-9) || !isRigid (T, 1e-3);
                               }),
               order.end());
  if (pcl_baseline && static_cast<int> (order.size()) > max_hypotheses && verifier_) {
    // Visibility pre-ranking, as PCL pipelines do before their ICP: GC returns a
    // cluster per consistent subset, most of them clutter, and the largest are not the
    // ones that put the model on the scene surface. One verification without ICP per
    // cluster (~1/25 of an ICP) ranks them by the model points that land on the scan
    // minus those the scan contradicts.
    std::vector<int> score (poses.size(), 0);
    for (int k : order) {
      const VerificationResult v = verifier_->verify (
          model.samples, model.sample_normals, poses[k].cast<double>());
      score[k] = v.inliers - v.conflicts;
    }
    std::stable_sort (
        order.begin(), order.end(), [&] (int a, int b) { return score[a] > score[b]; });
  }
  for (int k : order) {
    make (poses[k].cast<double>(), static_cast<int> (clusters[k].size()));
    if (static_cast<int> (out.size()) >= max_hypotheses)
      break;
  }
}

namespace {

/// Rows of `histograms` as PCL feature points.
template <typename FeatureT, int N>
typename pcl::PointCloud<FeatureT>::Ptr
toFeatures (const Eigen::MatrixXf& histograms,
            const std::vector<int>& rows,
            float* (*data) (FeatureT&))
{
  typename pcl::PointCloud<FeatureT>::Ptr out (new pcl::PointCloud<FeatureT>);
  out->resize (rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    float* d = data ((*out)[i]);
    for (int k = 0; k < N; ++k)
      d[k] = histograms (rows[i], k);
  }
  return out;
}

/// pcl::SampleConsensusPrerejective of model keypoints onto scene keypoints. It draws
/// its samples with std::rand, a process-wide state: the seed and the run are one
/// critical section, so the pose does not depend on the thread count or on the other
/// models' runs.
template <typename FeatureT, int N>
bool
alignPrerejective (const std::vector<Eigen::Vector3d>& model_points,
                   const Eigen::MatrixXf& model_histograms,
                   const std::vector<Eigen::Vector3d>& scene_points,
                   const Eigen::MatrixXf& scene_histograms,
                   const std::vector<int>& scene_rows,
                   float* (*data) (FeatureT&),
                   const BaselineSettings& b,
                   double support_radius,
                   Eigen::Matrix4d& pose,
                   int& inliers)
{
  std::vector<int> model_rows (model_points.size());
  std::iota (model_rows.begin(), model_rows.end(), 0);
  std::vector<Eigen::Vector3d> scene_active;
  for (int j : scene_rows)
    scene_active.push_back (scene_points[j]);
  pcl::SampleConsensusPrerejective<pcl::PointXYZ, pcl::PointXYZ, FeatureT> align;
  align.setInputSource (toCloud (model_points));
  align.setSourceFeatures (
      toFeatures<FeatureT, N> (model_histograms, model_rows, data));
  align.setInputTarget (toCloud (scene_active));
  align.setTargetFeatures (
      toFeatures<FeatureT, N> (scene_histograms, scene_rows, data));
  align.setMaximumIterations (b.prerejective_iterations);
  align.setNumberOfSamples (3);
  align.setCorrespondenceRandomness (b.prerejective_randomness);
  align.setSimilarityThreshold (static_cast<float> (b.prerejective_similarity));
  align.setMaxCorrespondenceDistance (b.prerejective_inlier_ratio * support_radius);
  align.setInlierFraction (static_cast<float> (b.prerejective_inclusion_fraction));
  pcl::PointCloud<pcl::PointXYZ> aligned;
  static std::mutex rand_mutex;
  {
    std::lock_guard<std::mutex> lock (rand_mutex);
    std::srand (0x5eed);
    align.align (aligned);
  }
  if (!align.hasConverged())
    return false;
  pose = align.getFinalTransformation().template cast<double>();
  inliers = static_cast<int> (align.getInliers().size());
  return isRigid (pose, 1e-3);
}

float*
fpfhData (pcl::FPFHSignature33& p)
{
  return p.histogram;
}

float*
shotData (pcl::SHOT352& p)
{
  return p.descriptor;
}

} // namespace

bool
RecognitionByFitting::prerejectivePose (int index,
                                        Eigen::Matrix4d& pose,
                                        int& inliers) const
{
  const LibraryModel& model = models_[index];
  std::vector<int> scene_rows;
  for (int j = 0; j < static_cast<int> (scene_active_.size()); ++j)
    if (scene_active_[j])
      scene_rows.push_back (j);
  if (scene_rows.size() < 3 || model.keypoints.size() < 3)
    return false;
  if (descriptor_ == DescriptorType::FPFH)
    return alignPrerejective<pcl::FPFHSignature33, 33> (model.keypoints,
                                                        model.histograms,
                                                        scene_keypoints_,
                                                        scene_histograms_,
                                                        scene_rows,
                                                        fpfhData,
                                                        settings_.baseline,
                                                        settings_.support_radius,
                                                        pose,
                                                        inliers);
  return alignPrerejective<pcl::SHOT352, 352> (model.keypoints,
                                               model.histograms,
                                               scene_keypoints_,
                                               scene_histograms_,
                                               scene_rows,
                                               shotData,
                                               settings_.baseline,
                                               settings_.support_radius,
                                               pose,
                                               inliers);
}

VerificationResult
RecognitionByFitting::verifyPose (int index,
                                  const Eigen::Matrix4d& pose,
                                  bool refine) const
{
  if (!verifier_ || index < 0 || index >= numModels())
    return VerificationResult();
  const LibraryModel& m = models_[index];
  return verifier_->verify (
      m.samples, m.sample_normals, refine ? refinedPose (m, pose) : pose);
}

bool
RecognitionByFitting::recognize (std::vector<RecognitionHypothesis>& out,
                                 std::string* error)
{
  out.clear();
  if (!scene_ || !verifier_)
    return fail (error, "recognize: no scene set");
  if (models_.empty())
    return fail (error, "recognize: the model library is empty");
  std::vector<char> remaining (models_.size(), 1);
  const double tau_v = verifier_->distance();
  const double seg =
      settings_.segmentation_radius > 0.0 ? settings_.segmentation_radius : 2.0 * tau_v;
  // Hypotheses of earlier rounds stay candidates: removing a found object's keypoints
  // changes a model's assignment and its RANSAC chance level, so a pose that was
  // correct (but explained less than the winner) can be lost when only the new round's
  // hypotheses are kept. Old poses are re-verified against the reduced scene.
  const int nm = static_cast<int> (models_.size());
  std::vector<std::vector<RecognitionHypothesis>> earlier (nm);
  for (int round = 0;; ++round) {
    RecognitionHypothesis best;
    bool found = false;
    // Per model: hypotheses (in parallel over the models), then ICP + verification of
    // every model's new poses and the re-verification of its earlier ones, in parallel
    // over those poses (a loop over 5 models on 2 threads can leave one thread idle).
    // The choice below is made in model order, so the result does not depend on the
    // thread count.
    const int threads = std::max (1, settings_.num_threads);
    std::vector<std::vector<RecognitionHypothesis>> per_model (nm);
    auto start = std::chrono::steady_clock::now();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int m = 0; m < nm; ++m) {
      if (!remaining[m])
        continue;
      std::vector<RecognitionHypothesis> all;
      // PCL's GC / Hough pipelines group once per scene: a model's clusters hardly
      // depend on the other objects' keypoints, and the first round's poses stay
      // candidates (re-verified below). Regrouping every round cost ~5x the grouping
      // and ICP time for the same clusters. Fitting and prerejective give one or a few
      // poses per model, so they search again on the reduced scene.
      const bool group_once =
          descriptor_ != DescriptorType::MCHMM &&
          (grouping_ == GroupingType::GC || grouping_ == GroupingType::Hough);
      if (round == 0 || !group_once)
        hypothesesFor (m, all);
      // A later round mostly finds the poses of the earlier ones again (the scene lost
      // only the recognised objects' keypoints); those are already refined and are
      // re-verified below, so only new starting poses go through ICP.
      for (const auto& h : all) {
        bool known = false;
        for (const auto& e : earlier[m]) {
          double r, t;
          poseError (h.pose, e.initial_pose, r, t);
          known = known || (r < 5.0 && t < 0.25 * settings_.support_radius);
        }
        if (!known)
          per_model[m].push_back (h);
      }
    }
    timings_.hypotheses += secondsSince (start);
    start = std::chrono::steady_clock::now();
    // One job per new pose (ICP + verification) and per earlier pose still accepted
    // (re-verification). Removing a found object's region only turns inliers into
    // "occluded" points (conflicts depend on depth alone), so both fractions can only
    // fall: a pose rejected in an earlier round stays rejected and is not verified
    // again.
    struct Job {
      int model;
      RecognitionHypothesis* pose;
      bool fresh;
    };
    std::vector<Job> jobs;
    for (int m = 0; m < nm; ++m) {
      if (!remaining[m])
        continue;
      for (auto& h : per_model[m])
        jobs.push_back ({m, &h, true});
      for (auto& h : earlier[m])
        if (h.verification.accepted)
          jobs.push_back ({m, &h, false});
    }
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int j = 0; j < static_cast<int> (jobs.size()); ++j) {
      const LibraryModel& model = models_[jobs[j].model];
      RecognitionHypothesis& h = *jobs[j].pose;
      if (jobs[j].fresh) {
        h.initial_pose = h.pose;
        h.pose = refinedPose (model, h.pose);
        h.round = round;
      }
      h.verification = verifier_->verify (model.samples, model.sample_normals, h.pose);
    }
    for (int m = 0; m < nm; ++m) {
      if (!remaining[m])
        continue;
      per_model[m].insert (per_model[m].end(), earlier[m].begin(), earlier[m].end());
      earlier[m] = per_model[m];
    }
    timings_.icp_verify += secondsSince (start);
    for (int m = 0; m < nm; ++m)
      for (const auto& h : per_model[m])
        if (h.verification.accepted &&
            (!found || h.verification.explained > best.verification.explained)) {
          best = h;
          found = true;
        }
    if (!found)
      break;
    best.round = round;
    out.push_back (best);
    remaining[best.model] = 0;
    verifier_->removeRegion (models_[best.model].samples, best.pose, seg);
    for (std::size_t j = 0; j < scene_vertices_.size(); ++j)
      if (!verifier_->isActive (scene_vertices_[j]))
        scene_active_[j] = 0;
    if (std::none_of (
            remaining.begin(), remaining.end(), [] (char c) { return c != 0; }))
      break;
  }
  return true;
}

} // namespace recognition
} // namespace pcl_mchmm
