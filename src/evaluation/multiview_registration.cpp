#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/evaluation/multiview_registration.h>
#include <pcl_mchmm/evaluation/stopwatch.h>
#include <pcl_mchmm/io/checked_io.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/bounding_box.h>
#include <pcl_mchmm/mesh/neighborhood.h>
#include <pcl_mchmm/point_types.h>
#include <pcl_mchmm/registration/multiview_icp.h>
#include <pcl_mchmm/registration/pairwise_registration.h>
#include <pcl_mchmm/search/serial_kdtree.h>

#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/features/fpfh_omp.h>
#include <pcl/features/shot_omp.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/io/pcd_io.h>
#include <pcl/registration/sample_consensus_prerejective.h>

#include "open3d_multiway.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>

namespace pcl_mchmm {
namespace evaluation {

namespace {

/// ICP gates in millimetres (converted to data units through unit_mm): the pair stage
/// coarse to fine, then the joint stage.
const std::vector<double> kPairGatesMm = {8.0, 4.0, 2.0, 1.0};
const std::vector<double> kJointGatesMm = {2.0, 1.0};

/// Millimetre gates in data units.
std::vector<double>
gatesInDataUnits (const std::vector<double>& gates_mm, double unit_mm)
{
  std::vector<double> gates;
  for (const double g : gates_mm)
    gates.push_back (g / unit_mm);
  return gates;
}

namespace fs = std::filesystem;
using Cloud = RegistrationView::Cloud;

bool
fail (std::string* error, const std::string& message)
{
  if (error)
    *error = message;
  return false;
}

Cloud::Ptr
voxelize (const Cloud::ConstPtr& in, double leaf)
{
  Cloud::Ptr out (new Cloud);
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud (in);
  grid.setLeafSize (leaf, leaf, leaf);
  grid.filter (*out);
  return out;
}

bool
loadView (const std::string& path,
          int stride,
          const Eigen::Vector3d& viewpoint,
          RegistrationView& view,
          std::string* err,
          std::ostream& log)
{
  view.path = path;
  view.name = fs::path (path).filename().string();
  std::string error;
  pcl::PolygonMesh polygon_mesh;
  io::MeshSource source = io::MeshSource::Surface;
  io::RangeScanSettings range;
  range.viewpoint = viewpoint;
  const std::string ext = fs::path (path).extension().string();
  bool loaded = false;
  if (stride > 1 && (ext == ".ply" || ext == ".pcd")) {
    // Range scans: subsample the scanner grid before meshing (cheaper description, same
    // surface).
    Cloud organized;
    const bool read = ext == ".ply" ? io::loadPLYFileChecked (path, organized)
                                    : io::loadPCDFileChecked (path, organized);
    if (read && organized.height > 1) {
      Cloud sub;
      sub.width = (organized.width + stride - 1) / stride;
      sub.height = (organized.height + stride - 1) / stride;
      for (std::uint32_t r = 0; r < organized.height; r += stride)
        for (std::uint32_t c = 0; c < organized.width; c += stride)
          sub.push_back (organized.at (c, r));
      sub.width = (organized.width + stride - 1) / stride;
      sub.height = (organized.height + stride - 1) / stride;
      sub.is_dense = false;
      if (!io::triangulateOrganizedCloud (sub, polygon_mesh, range, &error)) {
        return fail (err, path + ": " + error);
      }
      source = io::MeshSource::RangeScan;
      loaded = true;
    }
  }
  // A view given as an unorganized cloud is one scan too: faces towards the scanner.
  io::PointCloudSettings cloud;
  cloud.viewpoint = viewpoint;
  cloud.orient_towards_viewpoint = true;
  std::string note;
  if (!loaded &&
      !io::loadPolygonMesh (path, polygon_mesh, &error, &source, range, cloud, &note)) {
    return fail (err, error);
  }
  if (source == io::MeshSource::PointCloud)
    log << path << ": " << note << "\n";
  const mesh::MeshBuildSettings build = io::meshBuildSettings (source, range, cloud);
  view.mesh = std::make_shared<mesh::TriangleMesh>();
  if (!io::toTriangleMesh (polygon_mesh, *view.mesh, build, &error) ||
      view.mesh->numVertices() < 10) {
    return fail (err, path + ": " + (error.empty() ? "too small" : error));
  }
  view.vertices.reset (new Cloud);
  for (const auto& v : view.mesh->vertices())
    view.vertices->push_back (pcl::PointXYZ (v.x(), v.y(), v.z()));
  return true;
}

/// Keypoint positions and their normals, averaged over `normal_radius` (the RANSAC
/// orientation test compares them across views).
void
setKeypointGeometry (RegistrationView& view, double normal_radius)
{
  view.keypoints.clear();
  for (int v : view.keypoint_vertices)
    view.keypoints.push_back (view.mesh->vertex (v));
  view.keypoint_normals =
      mesh::smoothedVertexNormals (*view.mesh, view.keypoint_vertices, normal_radius);
}

// ------------------------------------------------------------------------------------------------
// Signature cache: one PCD + a sidecar with the settings key and the keypoint vertices.
std::string
cacheKey (const RegistrationView& view,
          const std::string& method,
          const features::MCHMMSettings& s,
          int stride)
{
  std::ostringstream key;
  std::error_code ec;
  key << fs::absolute (view.path).string() << '|' << fs::file_size (view.path, ec)
      << '|' << method << '|' << stride << std::setprecision (17);
  for (const auto& [name, value] : features::descriptionFingerprint (s))
    key << '|' << name << '=' << value;
  key << "|v4";
  return key.str();
}

template <typename FeatureT>
bool
loadCached (const std::string& dir,
            const std::string& key,
            RegistrationView& view,
            pcl::PointCloud<FeatureT>& out)
{
  if (dir.empty())
    return false;
  const std::string base = dir + "/" + std::to_string (std::hash<std::string>() (key));
  std::ifstream side (base + ".txt");
  std::string stored;
  if (!side || !std::getline (side, stored) || stored != key)
    return false;
  std::vector<int> ids;
  int id;
  while (side >> id)
    ids.push_back (id);
  if (!io::loadPCDFileWithEveryField (base + ".pcd", out) || out.size() != ids.size())
    return false;
  for (int v : ids)
    if (v < 0 || v >= view.mesh->numVertices())
      return false;
  view.keypoint_vertices = ids;
  return true;
}

template <typename FeatureT>
void
saveCached (const std::string& dir,
            const std::string& key,
            const RegistrationView& view,
            const pcl::PointCloud<FeatureT>& cloud)
{
  if (dir.empty())
    return;
  const std::string base = dir + "/" + std::to_string (std::hash<std::string>() (key));
  std::ostringstream side;
  side << key << "\n";
  for (int v : view.keypoint_vertices)
    side << v << "\n";
  std::string error;
  const bool ok = writeFileAtomically (
      base + ".pcd",
      [&] (const std::string& tmp) {
        return pcl::io::savePCDFileBinary (tmp, cloud) == 0;
      },
      &error);
  if (!ok || !writeTextAtomically (base + ".txt", side.str(), &error))
    PCL_WARN ("[pcl_mchmm::evaluation::registerMultiview] cannot write the signature "
              "cache: %s\n",
              error.c_str());
}

// ------------------------------------------------------------------------------------------------
/// Points with the mesh's (consistently oriented) normals: nearest-vertex transfer.
pcl::PointCloud<pcl::Normal>::Ptr
meshNormalsAt (const RegistrationView& view, const Cloud& points)
{
  search::SerialKdTree<pcl::PointXYZ> tree;
  tree.setInputCloud (view.vertices);
  const auto& normals = view.mesh->vertexNormals();
  pcl::PointCloud<pcl::Normal>::Ptr out (new pcl::PointCloud<pcl::Normal>);
  pcl::Indices nn (1);
  std::vector<float> d2 (1);
  for (const auto& p : points) {
    pcl::Normal n;
    if (tree.nearestKSearch (p, 1, nn, d2) == 1)
      n.getNormalVector3fMap() = normals[nn[0]].cast<float>();
    out->push_back (n);
  }
  return out;
}

Cloud::Ptr
keypointCloud (const RegistrationView& view)
{
  Cloud::Ptr out (new Cloud);
  for (const auto& p : view.keypoints)
    out->push_back (pcl::PointXYZ (p.x(), p.y(), p.z()));
  return out;
}

struct Errors {
  double rot = std::numeric_limits<double>::quiet_NaN();
  double trans = std::numeric_limits<double>::quiet_NaN();
};

Errors
motionError (const Eigen::Matrix4d& est, const Eigen::Matrix4d& truth, double unit_mm)
{
  Errors e;
  e.rot = mesh::rotationErrorDegrees (est.topLeftCorner<3, 3>(),
                                      truth.topLeftCorner<3, 3>());
  e.trans =
      (est.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm() * unit_mm;
  return e;
}

Eigen::Matrix4d
inverseRigid (const Eigen::Matrix4d& t)
{
  return Eigen::Isometry3d (t).inverse().matrix(); // Isometry: R^T, -R^T t
}

nlohmann::json
num (double v)
{
  return std::isfinite (v) ? nlohmann::json (v) : nlohmann::json (nullptr);
}

/// Keypoint normals are averaged over half the RANSAC tolerance: single vertex
/// normals of a range scan are too noisy, and wider balls pick up the curvature
/// around keypoints that sit up to tau_in apart in two views (radius tau_in / 2 gave
/// the bunny pairs 1.08 deg mean rotation error before ICP, tau_in 1.25, 2
/// tau_in 1.43).
double
normalRadius (const MultiviewData& data)
{
  return 0.5 * data.settings.inlier_ratio * data.d_k;
}

/// Detects view v's keypoints unless they are known (shared by mchmm, fpfh and shot).
bool
ensureKeypoints (MultiviewData& data,
                 int v,
                 double& keypoint_seconds,
                 std::string* error,
                 std::ostream& out)
{
  if (data.have_keypoints[v])
    return true;
  Stopwatch w;
  auto& views = data.views;
  const double d_k = data.d_k;
  auto& describer = data.describers[v];
  describer = std::make_shared<features::MCHMMDescriber> (data.settings.descriptor);
  std::string why;
  if (!describer->setMesh (views[v].mesh, &why))
    return fail (error, views[v].name + ": " + why);
  views[v].keypoint_vertices = describer->saliency().keypoints;
  {
    const auto& sal = describer->saliency();
    out << "  " << views[v].name << ": " << sal.keypoints.size() << " keypoints ("
        << sal.num_coverage << " for coverage), surface "
        << sal.eligible_area / (d_k * d_k) << " d_K^2 away from borders\n";
  }
  setKeypointGeometry (views[v], normalRadius (data));
  data.have_keypoints[v] = true;
  keypoint_seconds += w.seconds();
  return true;
}

} // namespace

bool
isMultiviewMethod (const std::string& method)
{
  return method == "mchmm" || method == "fpfh" || method == "shot" ||
         method == "prerejective" || method == "open3d";
}

bool
loadMultiview (const std::vector<std::string>& paths,
               const MultiviewSettings& settings,
               MultiviewData& data,
               std::string* error,
               std::ostream* log)
{
  std::ostringstream discard;
  std::ostream& out = log ? *log : discard;
  data = MultiviewData();
  data.settings = settings;
  // Short names for the settings and the shared data the stages below read and fill
  // (the names mchmm_register's flags have).
  MultiviewSettings& s = data.settings;
  features::MCHMMSettings& dsettings = s.descriptor;
  registration::CycleConsistencySettings& cycles = s.cycles;
  const int stride = s.grid_stride;
  const Eigen::Vector3d viewpoint = s.viewpoint;
  const double voxel_mm = s.voxel_mm, unit_mm = s.unit_mm;
  const double cycle_translation_ratio = s.cycle_translation_ratio;
  const bool use_icp = s.icp, surface_check = s.surface_check;
  const registration::PairVerificationSettings& pair_check = s.pair_check;
  const std::string& conf_path = s.conf_path;
  const std::string& pairs_mode = s.pairs;
  auto& views = data.views;
  auto& view_centers = data.view_centers;
  auto& verifiers = data.verifiers;
  auto& pair_list = data.pair_list;
  auto& gt_overlap = data.gt_overlap;

  // --- load
  // ---------------------------------------------------------------------------------------
  Stopwatch load_watch;
  const int n = static_cast<int> (paths.size());
  views.assign (n, RegistrationView());
  for (int v = 0; v < n; ++v)
    if (!loadView (paths[v], stride, viewpoint, views[v], error, out))
      return false;
  const double leaf = voxel_mm / unit_mm;
  data.diagonal = mesh::boundingBoxDiagonal (*views[0].mesh, dsettings.support_box);
  if (!(dsettings.support_radius > 0.0))
    dsettings.support_radius = dsettings.support_ratio * data.diagonal;
  dsettings.saliency.diagonal =
      data.diagonal; // one detector scale for every view (rigid invariance)
  const double d_k = data.d_k = dsettings.support_radius;
  // The voxel and the ICP gates (kPairGatesMm) are millimetres through unit_mm. A
  // mesh in other units with the default unit_mm gets gates thousands of d_K wide, with
  // which ICP moves a correct pose anywhere and reports success, or gates of a
  // thousandth of d_K that hold no pair (issue #21): refuse what cannot be meant,
  // before voxelizing at that scale.
  const double coarsest_gate = kPairGatesMm.front() / unit_mm;
  if (!(leaf <= d_k && coarsest_gate <= 10.0 * d_k && coarsest_gate >= 1e-3 * d_k)) {
    std::ostringstream why;
    why << "with --unit-mm " << unit_mm << " the ICP gates (" << kPairGatesMm.front()
        << " mm = " << coarsest_gate << " data units) are " << coarsest_gate / d_k
        << " d_K and the voxel " << leaf / d_k << " d_K (d_K = " << d_k
        << "); give --unit-mm as the millimetres per data unit";
    return fail (error, why.str());
  }
  for (auto& view : views) {
    view.dense = voxelize (view.vertices, leaf);
    view.sparse = voxelize (view.vertices, 2.0 * leaf);
    if (use_icp)
      view.icp_target = std::make_shared<const registration::ICPTarget> (
          view.dense, meshNormalsAt (view, *view.dense));
  }
  // Cycle check: a view's centroid is the anchor whose displacement around a cycle is
  // measured (the origin of a scanner frame can lie far from the data, where a small
  // rotation error would look like a large translation).
  cycles.max_translation = cycle_translation_ratio * d_k;
  view_centers.clear();
  for (const auto& view : views) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : *view.dense)
      c += p.getVector3fMap().cast<double>();
    view_centers.push_back (c / std::max<std::size_t> (1, view.dense->size()));
  }
  verifiers.clear();
  if (use_icp && surface_check)
    for (const auto& view : views) {
      verifiers.push_back (std::make_unique<registration::VerificationView>());
      std::string why;
      if (!verifiers.back()->setView (view.mesh, viewpoint, pair_check, &why))
        return fail (error, view.name + ": " + why);
    }
  data.load_seconds = load_watch.seconds();
  out << "loaded " << n << " views in " << data.load_seconds << " s; d_K = " << d_k
      << " (first view diagonal " << data.diagonal << ")\n";

  // --- ground truth
  // -------------------------------------------------------------------------------
  bool& have_gt = data.have_gt;
  have_gt = false;
  if (!conf_path.empty()) {
    std::vector<mesh::ScanPose> poses;
    std::string why;
    if (!mesh::readStanfordConf (conf_path, poses, &why))
      return fail (error, why);
    have_gt = true;
    for (auto& view : views) {
      for (const auto& p : poses)
        if (fs::path (p.file).filename().string() == view.name) {
          view.gt = p.scan_to_world.matrix();
          view.has_gt = true;
        }
      if (!view.has_gt) {
        PCL_WARN ("[pcl_mchmm::evaluation::loadMultiview] %s has no pose in %s\n",
                  view.name.c_str(),
                  conf_path.c_str());
        have_gt = false;
      }
    }
  }

  // --- candidate pairs
  // ----------------------------------------------------------------------------
  pair_list.clear();
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (pairs_mode == "all" || j == i + 1)
        pair_list.emplace_back (i, j);
  gt_overlap.assign (pair_list.size(), -1.0);
  if (have_gt)
    for (std::size_t p = 0; p < pair_list.size(); ++p) {
      const auto [i, j] = pair_list[p];
      const Eigen::Matrix4d j_from_i = inverseRigid (views[j].gt) * views[i].gt;
      const double a = registration::overlapFraction (
          views[i].dense, views[j].vertices, j_from_i, 1.0 / unit_mm);
      const double b = registration::overlapFraction (
          views[j].dense, views[i].vertices, inverseRigid (j_from_i), 1.0 / unit_mm);
      gt_overlap[p] = std::max (a, b);
    }
  data.have_keypoints.assign (n, false);
  data.describers.assign (n, nullptr);
  return true;
}

bool
registerMultiview (const std::string& method,
                   MultiviewData& data,
                   MultiviewRun& run,
                   std::string* error,
                   std::ostream* log)
{
  std::ostringstream discard;
  std::ostream& out = log ? *log : discard;
  run = MultiviewRun();
  run.method = method;
  if (!isMultiviewMethod (method))
    return fail (error, "unknown method " + method);
  if (method == "open3d") {
#ifdef PCL_MCHMM_HAVE_OPEN3D
    Stopwatch watch;
    const bool ok = registerMultiviewOpen3D (data, run, error, log);
    run.seconds = watch.seconds() + data.load_seconds;
    return ok;
#else
    return fail (error,
                 "open3d: this build has no Open3D (install libopen3d-dev and "
                 "reconfigure)");
#endif
  }
  // Short names for the settings and the shared data the stages below read (the names
  // mchmm_register's flags have).
  const MultiviewSettings& s = data.settings;
  const features::MCHMMSettings& dsettings = s.descriptor;
  const int threads = dsettings.num_threads;
  const int stride = s.grid_stride;
  const std::string& cache_dir = s.cache_dir;
  const bool use_icp = s.icp, surface_check = s.surface_check;
  const double leaf = s.voxel_mm / s.unit_mm, unit_mm = s.unit_mm;
  const double d_k = data.d_k;
  const bool have_gt = data.have_gt;
  const int n = static_cast<int> (data.views.size());
  auto& views = data.views;
  const auto& pair_list = data.pair_list;
  const auto& gt_overlap = data.gt_overlap;
  const auto& view_centers = data.view_centers;
  const auto& verifiers = data.verifiers;
  const auto& pair_check = s.pair_check;
  const auto& cycles = s.cycles;
  const std::string& graph_mode = s.graph;
  const hmm::ScoreMatrixSettings& score = s.score;
  const double dummy_quantile = s.dummy_quantile, inlier_ratio = s.inlier_ratio,
               normal_lever_ratio = s.normal_lever_ratio,
               min_verified_overlap = s.min_verified_overlap;
  const int top_k = s.top_k;

  Stopwatch method_watch;
  double keypoint_seconds = 0.0;

  // --- describe every view once
  // -----------------------------------------------------------------
  std::vector<pcl::PointCloud<MCHMMSignature>::Ptr> mchmm (n);
  std::vector<pcl::PointCloud<pcl::FPFHSignature33>::Ptr> fpfh (n);
  std::vector<pcl::PointCloud<pcl::SHOT352>::Ptr> shot (n);
  std::vector<pcl::PointCloud<pcl::PointNormal>::Ptr> dense_pn (n);
  std::vector<double> describe_seconds (n, 0.0);
  int cache_hits = 0;
  for (int v = 0; v < n; ++v) {
    Stopwatch w;
    RegistrationView& view = views[v];
    if (method == "mchmm") {
      mchmm[v].reset (new pcl::PointCloud<MCHMMSignature>);
      const std::string key = cacheKey (view, method, dsettings, stride);
      if (loadCached (cache_dir, key, view, *mchmm[v])) {
        setKeypointGeometry (view, normalRadius (data));
        data.have_keypoints[v] = true;
        ++cache_hits;
      }
      else {
        if (!ensureKeypoints (data, v, keypoint_seconds, error, out))
          return false;
        std::vector<features::KeypointDescription> descriptions;
        data.describers[v]->describe (view.keypoint_vertices, descriptions);
        for (const auto& d : descriptions) {
          MCHMMSignature s;
          if (!d.valid || !toSignature (d.model, d.observations, s))
            setInvalid (s);
          mchmm[v]->push_back (s);
        }
        saveCached (cache_dir, key, view, *mchmm[v]);
      }
    }
    else if (method == "fpfh" || method == "shot") {
      if (!ensureKeypoints (data, v, keypoint_seconds, error, out))
        return false;
      auto normals = meshNormalsAt (view, *view.dense);
      auto keypoints = keypointCloud (view);
      if (method == "fpfh") {
        pcl::FPFHEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> est;
        est.setNumberOfThreads (threads);
        est.setInputCloud (keypoints);
        est.setSearchSurface (view.dense);
        est.setInputNormals (normals);
        est.setRadiusSearch (d_k);
        fpfh[v].reset (new pcl::PointCloud<pcl::FPFHSignature33>);
        if (!keypoints->empty()) // a view without keypoints registers with nothing
          est.compute (*fpfh[v]);
      }
      else {
        pcl::SHOTEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::SHOT352> est;
        est.setNumberOfThreads (threads);
        est.setInputCloud (keypoints);
        est.setSearchSurface (view.dense);
        est.setInputNormals (normals);
        est.setRadiusSearch (d_k);
        shot[v].reset (new pcl::PointCloud<pcl::SHOT352>);
        if (!keypoints->empty())
          est.compute (*shot[v]);
      }
    }
    else { // prerejective: dense FPFH on a 3-voxel grid, every point a feature
      const Cloud::Ptr coarse = voxelize (view.vertices, 3.0 * leaf);
      auto normals = meshNormalsAt (view, *coarse);
      dense_pn[v].reset (new pcl::PointCloud<pcl::PointNormal>);
      pcl::concatenateFields (*coarse, *normals, *dense_pn[v]);
      pcl::FPFHEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> est;
      est.setNumberOfThreads (threads);
      est.setInputCloud (coarse);
      est.setInputNormals (normals);
      est.setRadiusSearch (d_k);
      fpfh[v].reset (new pcl::PointCloud<pcl::FPFHSignature33>);
      est.compute (*fpfh[v]);
    }
    describe_seconds[v] = w.seconds();
    out << "  " << view.name << ": "
        << (method == "prerejective" ? fpfh[v]->size() : view.keypoints.size()) << " "
        << (method == "prerejective" ? "points" : "keypoints") << ", "
        << describe_seconds[v] << " s\n";
  }
  const double describe_total = method_watch.seconds();

  // --- pairwise registration
  // ---------------------------------------------------------------------
  registration::PairwiseRegistrationSettings psettings;
  psettings.score = score;
  psettings.score.num_threads = 1; // parallel over pairs instead
  psettings.assignment.dummy_quantile = dummy_quantile;
  psettings.ransac.inlier_threshold = inlier_ratio * d_k;
  psettings.ransac.normal_lever = normal_lever_ratio * d_k;
  psettings.top_k = top_k;
  std::vector<PairRecord> records (pair_list.size());
  Stopwatch match_watch;
#pragma omp parallel for schedule(dynamic) num_threads(threads)
  for (int p = 0; p < static_cast<int> (pair_list.size()); ++p) {
    Stopwatch w;
    PairRecord& rec = records[p];
    rec.i = pair_list[p].first;
    rec.j = pair_list[p].second;
    rec.overlap = gt_overlap[p];
    const RegistrationView& target = views[rec.i];
    const RegistrationView& source = views[rec.j];
    if (method == "prerejective") {
      pcl::SampleConsensusPrerejective<pcl::PointNormal,
                                       pcl::PointNormal,
                                       pcl::FPFHSignature33>
          align;
      align.setInputSource (dense_pn[rec.j]);
      align.setSourceFeatures (fpfh[rec.j]);
      align.setInputTarget (dense_pn[rec.i]);
      align.setTargetFeatures (fpfh[rec.i]);
      align.setMaximumIterations (20000);
      align.setNumberOfSamples (3);
      align.setCorrespondenceRandomness (5);
      align.setSimilarityThreshold (0.9f);
      align.setMaxCorrespondenceDistance (2.5 * 3.0 * leaf);
      align.setInlierFraction (0.25f);
      pcl::PointCloud<pcl::PointNormal> aligned;
      std::srand (
          static_cast<unsigned> (p + 1)); // PCL samples with rand(): fixed per pair
      align.align (aligned);
      rec.candidates = static_cast<int> (fpfh[rec.j]->size());
      rec.converged = align.hasConverged();
      rec.inliers = rec.converged ? static_cast<int> (align.getInliers().size()) : 0;
      rec.t = Eigen::Matrix4d::Identity();
      if (rec.converged)
        rec.t = align.getFinalTransformation().cast<double>();
      if (!rec.converged)
        rec.message = "SampleConsensusPrerejective did not converge";
      rec.ransac_seconds = w.seconds();
    }
    else {
      registration::PairwiseRegistrationResult result;
      Stopwatch cost_watch;
      Eigen::MatrixXd cost;
      if (method == "mchmm") {
        registration::registerSignaturesMCHMM (mchmm[rec.j],
                                               source.keypoints,
                                               mchmm[rec.i],
                                               target.keypoints,
                                               psettings,
                                               result,
                                               &rec.cost_seconds,
                                               source.keypoint_normals,
                                               target.keypoint_normals);
      }
      else {
        cost = method == "fpfh"
                   ? registration::l2CostMatrix (*fpfh[rec.j], *fpfh[rec.i])
                   : registration::l2CostMatrix (*shot[rec.j], *shot[rec.i]);
        rec.cost_seconds = cost_watch.seconds();
        registration::registerKeypointsByCost (cost,
                                               source.keypoints,
                                               target.keypoints,
                                               psettings,
                                               result,
                                               source.keypoint_normals,
                                               target.keypoint_normals);
      }
      rec.ransac_seconds = cost_watch.seconds() - rec.cost_seconds;
      rec.candidates = static_cast<int> (result.candidates.size());
      rec.converged = result.converged;
      rec.inliers = static_cast<int> (result.inliers.size());
      rec.t = result.transformation;
      rec.message = result.message;
      rec.candidate_list = result.candidates;
    }
    if (have_gt && method != "prerejective") {
      const Eigen::Matrix4d truth = inverseRigid (target.gt) * source.gt;
      const double tau2 = std::pow (psettings.ransac.inlier_threshold, 2);
      auto moved = [&] (int k) {
        return Eigen::Vector3d (truth.topLeftCorner<3, 3>() * source.keypoints[k] +
                                truth.topRightCorner<3, 1>());
      };
      rec.gt_repeatable = 0;
      for (std::size_t k = 0; k < source.keypoints.size(); ++k)
        for (const auto& q : target.keypoints)
          if ((moved (k) - q).squaredNorm() < tau2) {
            ++rec.gt_repeatable;
            break;
          }
      rec.gt_true_candidates = 0;
      for (const auto& c : rec.candidate_list)
        rec.gt_true_candidates +=
            (moved (c.index_query) - target.keypoints[c.index_match]).squaredNorm() <
            tau2;
    }
    rec.seconds = w.seconds();
  }
  const double match_total = match_watch.seconds();

  // --- view graph
  // -------------------------------------------------------------------------------
  // The reference is the first view unless another start reaches more views
  // (chainFromBestReference); the refined graph starts from the raw graph's.
  int reference = 0;
  auto chain = [&] (bool refined, registration::VerifiedViewGraphSolution& solution) {
    std::vector<registration::ViewGraphEdge> edges;
    for (const auto& rec : records) {
      registration::ViewGraphEdge e;
      e.source = rec.j;
      e.target = rec.i;
      e.weight = rec.converged && (!refined || rec.verified) ? rec.inliers : 0.0;
      e.target_from_source = refined && rec.refined ? rec.t_icp : rec.t;
      edges.push_back (e);
    }
    std::string why;
    auto from = [&] (int start, registration::VerifiedViewGraphSolution& out) {
      if (graph_mode != "mst")
        return registration::chainVerifiedSpanningTree (
            n, edges, start, cycles, out, view_centers, &why);
      out.status.assign (edges.size(), registration::EdgeStatus::Unverified);
      return registration::chainMaximumSpanningTree (n, edges, start, out, &why);
    };
    if (!registration::chainFromBestReference (n, reference, from, solution))
      PCL_ERROR ("[pcl_mchmm::evaluation::registerMultiview] %s\n", why.c_str());
    reference = solution.reference;
  };
  registration::VerifiedViewGraphSolution graph;
  chain (false, graph);
  std::vector<Eigen::Matrix4d> poses_before = graph.poses;

  // --- ICP
  // --------------------------------------------------------------------------------------
  double icp_pair_total = 0.0, icp_joint_total = 0.0;
  std::vector<Eigen::Matrix4d> poses = graph.poses;
  if (use_icp) {
    registration::ICPRefinementSettings icp;
    icp.gates = gatesInDataUnits (kPairGatesMm, unit_mm);
    icp.point_to_plane = s.icp_objective == "plane";
    Stopwatch pw;
#pragma omp parallel for schedule(dynamic) num_threads(threads)
    for (int p = 0; p < static_cast<int> (records.size()); ++p) {
      PairRecord& rec = records[p];
      // (No ICP target: the views were loaded without --icp.)
      if (!rec.converged || !views[rec.i].icp_target)
        continue;
      Stopwatch w;
      rec.refined = registration::refinePairICP (views[rec.j].sparse,
                                                 *views[rec.i].icp_target,
                                                 rec.t,
                                                 icp,
                                                 rec.t_icp,
                                                 &rec.icp_overlap);
      if (!rec.refined)
        rec.t_icp = rec.t;
      // Geometric verification: a wrong RANSAC pose leaves (almost) no surface in
      // contact after ICP.
      rec.verified = rec.refined && rec.icp_overlap >= min_verified_overlap;
      // Surface check: the refined pose must explain the overlap from both
      // scanners (no chance consensus of a handful of keypoints survives it).
      if (rec.verified && surface_check) {
        rec.verification = registration::verifyPair (
            *verifiers[rec.i], *verifiers[rec.j], rec.t_icp, pair_check);
        rec.verification_run = true;
        rec.verified = rec.verification.accepted;
      }
      rec.icp_seconds = w.seconds();
    }
    icp_pair_total = pw.seconds();
    Stopwatch jw;
    const int raw_reference = reference;
    const std::vector<bool> raw_reached = graph.reached;
    chain (true, graph);
    poses = graph.poses;
    // Report the raw poses in the final reference's frame when it changed (and the
    // raw graph had placed it).
    if (reference != raw_reference && raw_reached[reference]) {
      const Eigen::Matrix4d to_final = inverseRigid (poses_before[reference]);
      for (auto& p : poses_before)
        p = to_final * p;
    }
    registration::ICPRefinementSettings joint = icp;
    joint.gates = gatesInDataUnits (kJointGatesMm, unit_mm);
    // Point-to-point: each view meets the union of the others in their current,
    // imperfect poses, and point-to-plane lets it slide along a misplaced neighbour's
    // surface (bunny: worst view 0.36 against 0.28 degrees; the strips of
    // MultiviewICP.PairAndJointRefinementRecoverSmallErrors stall at 0.4 degrees).
    joint.point_to_plane = false;
    std::vector<Cloud::ConstPtr> sources;
    std::vector<registration::ICPTarget::ConstPtr> targets;
    for (const auto& view : views) {
      sources.push_back (view.sparse);
      targets.push_back (view.icp_target);
    }
    std::string why;
    registration::refineJointICP (
        sources, targets, graph.reached, graph.reference, joint, poses, &why);
    icp_joint_total = jw.seconds();
  }
  run.seconds = method_watch.seconds() + data.load_seconds;
  run.records = std::move (records);
  run.graph = std::move (graph);
  run.poses_before = std::move (poses_before);
  run.poses = std::move (poses);
  run.describe_seconds = std::move (describe_seconds);
  run.cache_hits = cache_hits;
  run.describe_total = describe_total;
  run.keypoint_seconds = keypoint_seconds;
  run.match_total = match_total;
  run.icp_pair_total = icp_pair_total;
  run.icp_joint_total = icp_joint_total;
  return true;
}

MultiviewReport
evaluateMultiview (const MultiviewData& data, const MultiviewRun& run)
{
  MultiviewReport report;
  // Short names for what the figures below read.
  const MultiviewSettings& s = data.settings;
  const std::string& method = run.method;
  const auto& views = data.views;
  const auto& records = run.records;
  const auto& graph = run.graph;
  const auto& poses = run.poses;
  const auto& poses_before = run.poses_before;
  const auto& view_centers = data.view_centers;
  const bool have_gt = data.have_gt, use_icp = s.icp;
  const double unit_mm = s.unit_mm, d_k = data.d_k;
  const double inlier_ratio = s.inlier_ratio, normal_lever_ratio = s.normal_lever_ratio;
  const int n = static_cast<int> (views.size());
  const double load_seconds = data.load_seconds, describe_total = run.describe_total,
               keypoint_seconds = run.keypoint_seconds, match_total = run.match_total,
               icp_pair_total = run.icp_pair_total,
               icp_joint_total = run.icp_joint_total, method_seconds = run.seconds;
  const int cache_hits = run.cache_hits;
  const auto& describe_seconds = run.describe_seconds;

  // --- evaluation and output
  // --------------------------------------------------------------------
  nlohmann::json jpairs = nlohmann::json::array();
  std::ostringstream csv;
  csv << "pair,target,source,gt_overlap,gt_repeatable_keypoints,gt_true_candidates,"
         "candidates,inliers,converged,in_tree,rot_err_deg,trans_err_mm,"
         "rot_err_icp_deg,trans_err_icp_mm,rot_err_global_deg,trans_err_global_mm,"
         "seconds,icp_seconds,message\n";
  std::vector<bool> in_tree (records.size(), false);
  for (int e : graph.tree_edges)
    in_tree[e] = true;
  // Acceptance figures of issue #18: pairs with >= 30% true overlap registered within
  // 5 degrees before ICP, and wrong poses (> 10 degrees) that the final graph kept
  // (a usable edge not dropped by the surface or cycle checks) or chained (tree).
  int overlapping_pairs = 0, overlapping_ok = 0, wrong_kept = 0, wrong_in_tree = 0,
      edges_kept = 0, edges_contradicted = 0, pairs_rejected_by_surface = 0;
  for (std::size_t p = 0; p < records.size(); ++p) {
    const auto& rec = records[p];
    Errors before, after, global;
    const auto status =
        p < graph.status.size() ? graph.status[p] : registration::EdgeStatus::Unusable;
    const bool kept = status == registration::EdgeStatus::Verified ||
                      status == registration::EdgeStatus::Unverified;
    edges_kept += kept;
    edges_contradicted += status == registration::EdgeStatus::Contradicted;
    pairs_rejected_by_surface += rec.verification_run && !rec.verification.accepted;
    if (have_gt) {
      const Eigen::Matrix4d truth = inverseRigid (views[rec.i].gt) * views[rec.j].gt;
      if (rec.converged)
        before = motionError (rec.t, truth, unit_mm);
      if (rec.refined)
        after = motionError (rec.t_icp, truth, unit_mm);
      if (graph.reached[rec.i] && graph.reached[rec.j])
        global =
            motionError (inverseRigid (poses[rec.i]) * poses[rec.j], truth, unit_mm);
      if (rec.overlap >= 0.3) {
        ++overlapping_pairs;
        overlapping_ok += rec.converged && before.rot < 5.0;
      }
      // The graph takes the refined pose wherever there is one (--icp, open3d).
      const Errors used = rec.refined ? after : before;
      if (kept && used.rot > 10.0) {
        ++wrong_kept;
        wrong_in_tree += in_tree[p];
      }
    }
    const std::string name = views[rec.i].name + "-" + views[rec.j].name;
    csv << name << ',' << views[rec.i].name << ',' << views[rec.j].name << ','
        << rec.overlap << ',' << rec.gt_repeatable << ',' << rec.gt_true_candidates
        << ',' << rec.candidates << ',' << rec.inliers << ',' << rec.converged << ','
        << in_tree[p] << ',' << before.rot << ',' << before.trans << ',' << after.rot
        << ',' << after.trans << ',' << global.rot << ',' << global.trans << ','
        << rec.seconds << ',' << rec.icp_seconds << ",\"" << rec.message << "\"\n";
    jpairs.push_back (
        {{"pair", name},
         {"gt_overlap", num (rec.overlap)},
         {"candidates", rec.candidates},
         {"gt_repeatable_keypoints", rec.gt_repeatable},
         {"gt_true_candidates", rec.gt_true_candidates},
         {"inliers", rec.inliers},
         {"converged", rec.converged},
         {"in_tree", static_cast<bool> (in_tree[p])},
         {"rot_err_deg", num (before.rot)},
         {"trans_err_mm", num (before.trans)},
         {"rot_err_icp_deg", num (after.rot)},
         {"trans_err_icp_mm", num (after.trans)},
         {"rot_err_global_deg", num (global.rot)},
         {"trans_err_global_mm", num (global.trans)},
         {"seconds", rec.seconds},
         {"cost_seconds", rec.cost_seconds},
         {"icp_seconds", rec.icp_seconds},
         {"icp_overlap", num (rec.icp_overlap)},
         {"verified", rec.verified},
         {"edge_status",
          status == registration::EdgeStatus::Verified       ? "verified"
          : status == registration::EdgeStatus::Unverified   ? "unverified"
          : status == registration::EdgeStatus::Contradicted ? "contradicted"
                                                             : "unusable"},
         {"consistent_cycles",
          p < graph.consistent_cycles.size() ? graph.consistent_cycles[p] : 0},
         {"inconsistent_cycles",
          p < graph.inconsistent_cycles.size() ? graph.inconsistent_cycles[p] : 0},
         {"surface_consistent_fraction",
          rec.verification_run ? num (rec.verification.consistent_fraction)
                               : nlohmann::json (nullptr)},
         {"surface_overlap_fraction",
          rec.verification_run ? num (rec.verification.overlap_fraction)
                               : nlohmann::json (nullptr)},
         {"message", rec.message}});
  }
  // Per view, in the ground truth's frame anchored at the reference view.
  const Eigen::Matrix4d anchor =
      have_gt ? views[graph.reference].gt : Eigen::Matrix4d::Identity();
  nlohmann::json jviews = nlohmann::json::array();
  std::vector<double> rot_errs;
  double max_rot = 0.0, max_trans = 0.0, max_centroid = 0.0;
  int reached = 0;
  std::vector<mesh::ScanPose> conf_out;
  for (int v = 0; v < n; ++v) {
    const Eigen::Matrix4d world = anchor * poses[v];
    const Eigen::Matrix4d world_before = anchor * poses_before[v];
    nlohmann::json jv = {
        {"view", views[v].name},
        {"reached", static_cast<bool> (graph.reached[v])},
        {"parent", graph.parent[v] >= 0 ? views[graph.parent[v]].name : ""},
        {"keypoints", views[v].keypoints.size()}};
    if (graph.reached[v]) {
      ++reached;
      mesh::ScanPose sp;
      sp.file = views[v].name;
      sp.scan_to_world = Eigen::Isometry3d (world);
      conf_out.push_back (sp);
      if (have_gt) {
        const Errors e = motionError (world, views[v].gt, unit_mm);
        const Errors eb = motionError (world_before, views[v].gt, unit_mm);
        jv["rot_err_deg"] = num (e.rot);
        jv["trans_err_mm"] = num (e.trans);
        // The translation error depends on where the scanner frame's origin is (the
        // bunny's scans sit 0.13 m from it, a synthetic camera 1 m): the error of the
        // view's centroid is what the data sees.
        const Eigen::Vector4d c = view_centers[v].homogeneous();
        const double centroid =
            (world * c - views[v].gt * c).head<3>().norm() * unit_mm;
        jv["centroid_err_mm"] = num (centroid);
        max_centroid = std::max (max_centroid, centroid);
        jv["rot_err_before_icp_deg"] = num (eb.rot);
        jv["trans_err_before_icp_mm"] = num (eb.trans);
        rot_errs.push_back (e.rot);
        max_rot = std::max (max_rot, e.rot);
        max_trans = std::max (max_trans, e.trans);
      }
    }
    jviews.push_back (jv);
  }
  nlohmann::json global = {
      {"reference_view", views[graph.reference].name},
      {"reached_views", reached},
      {"edges_kept", edges_kept},
      {"edges_contradicted", edges_contradicted},
      {"pairs_rejected_by_surface_check", pairs_rejected_by_surface},
      {"agreeing_loop_closures", graph.agreeing_loop_closures},
      {"disagreeing_loop_closures", graph.disagreeing_loop_closures}};
  if (have_gt) {
    global["overlapping_pairs"] = overlapping_pairs;
    global["overlapping_pairs_within_5deg"] = overlapping_ok;
    global["wrong_edges_kept"] = wrong_kept;
    global["wrong_edges_in_tree"] = wrong_in_tree;
  }
  if (have_gt && !rot_errs.empty()) {
    std::sort (rot_errs.begin(), rot_errs.end());
    const std::size_t m = rot_errs.size();
    const double median =
        m % 2 ? rot_errs[m / 2] : 0.5 * (rot_errs[m / 2 - 1] + rot_errs[m / 2]);
    global["max_rot_err_deg"] = reached == n ? num (max_rot) : nlohmann::json (nullptr);
    global["median_rot_err_deg"] = num (median);
    global["max_trans_err_mm"] =
        reached == n ? num (max_trans) : nlohmann::json (nullptr);
    global["max_rot_err_reached_deg"] = num (max_rot);
    global["max_trans_err_reached_mm"] = num (max_trans);
    global["max_centroid_err_mm"] =
        reached == n ? num (max_centroid) : nlohmann::json (nullptr);
    global["max_centroid_err_reached_mm"] = num (max_centroid);
  }
  double describe_cpu_like = 0.0;
  for (double s : describe_seconds)
    describe_cpu_like += s;
  nlohmann::json breakdown = {{"load", load_seconds},
                              {"describe", describe_total},
                              {"keypoint_detection_in_describe", keypoint_seconds},
                              {"signature_cache_hits", cache_hits},
                              {"match_and_ransac", match_total},
                              {"icp_pairs", icp_pair_total},
                              {"icp_joint", icp_joint_total}};
  double cost_sum = 0.0, ransac_sum = 0.0;
  for (const auto& rec : records) {
    cost_sum += rec.cost_seconds;
    ransac_sum += rec.ransac_seconds;
  }
  breakdown["cost_matrix_thread_seconds"] = cost_sum;
  breakdown["assignment_ransac_thread_seconds"] = ransac_sum;
  nlohmann::json summary = {{"views", n},
                            {"method", method},
                            {"d_K", d_k},
                            {"inlier_threshold", inlier_ratio * d_k},
                            {"normal_lever", normal_lever_ratio * d_k},
                            {"icp", use_icp},
                            {"icp_objective", s.icp_objective},
                            {"pairs", jpairs},
                            {"per_view", jviews},
                            {"global", global},
                            {"breakdown", breakdown},
                            {"seconds", method_seconds}};
  if (method == "open3d") {
    const Open3DMultiwaySettings& o = s.open3d;
    summary["open3d"] = {{"voxel", o.voxel_ratio * d_k},
                         {"ransac_iterations", o.ransac_iterations},
                         {"ransac_confidence", o.ransac_confidence},
                         {"min_fitness", o.min_fitness},
                         {"edge_prune_threshold", o.edge_prune_threshold},
                         {"all_edges_uncertain", o.all_edges_uncertain},
                         {"seed", o.seed}};
  }
  report.summary = std::move (summary);
  report.global = report.summary["global"];
  report.breakdown = report.summary["breakdown"];
  report.pairs_csv = csv.str();
  report.conf = std::move (conf_out);
  for (int v = 0; v < n; ++v)
    report.world_poses.push_back (anchor * poses[v]);
  report.reached = reached;
  report.overlapping_pairs = overlapping_pairs;
  report.overlapping_ok = overlapping_ok;
  report.wrong_kept = wrong_kept;
  report.wrong_in_tree = wrong_in_tree;
  report.edges_kept = edges_kept;
  report.edges_contradicted = edges_contradicted;
  report.pairs_rejected_by_surface = pairs_rejected_by_surface;
  report.has_view_errors = have_gt && !rot_errs.empty();
  report.max_rot = max_rot;
  report.max_trans = max_trans;
  report.max_centroid = max_centroid;
  return report;
}

} // namespace evaluation
} // namespace pcl_mchmm
