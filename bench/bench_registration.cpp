// Benchmarks of the registration area: optimal assignment (75 x 75, 300 x 300) and
// rigid RANSAC on 75 candidates, against PCL's CorrespondenceRejectorSampleConsensus on
// the same input (baseline). Counters: `correct` = the pose is within 0.01 rad / 0.01
// of the truth, `reported_success` = the method claims a registration (ours:
// hasConverged(); PCL: it changed its input, since it has no failure flag).
// BM_PairICP: mchmm_register's pair ICP on the bunny scans, point-to-point (PCL's
// default objective) and point-to-plane in the same run. BM_NearestNeighbour: the
// search under it, search::SerialKdTree against PCL's pcl::search::KdTree.

#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/evaluation/multiview_registration.h>
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/mesh/stanford_conf.h>
#include <pcl_mchmm/registration/assignment.h>
#include <pcl_mchmm/registration/correspondence_rejection_rigid_ransac.h>
#include <pcl_mchmm/search/serial_kdtree.h>

#include <pcl/common/transforms.h>
#include <pcl/registration/correspondence_rejection_sample_consensus.h>
#include <pcl/search/kdtree.h>

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

using namespace pcl_mchmm;
using namespace pcl_mchmm::registration;

namespace {

using CloudXYZ = pcl::PointCloud<pcl::PointXYZ>;

struct Scene {
  CloudXYZ::Ptr source = pcl::make_shared<CloudXYZ>();
  CloudXYZ::Ptr target = pcl::make_shared<CloudXYZ>();
  pcl::Correspondences
      correspondences; // one per source keypoint (PCL's rejector needs that)
  Eigen::Matrix4d motion = Eigen::Matrix4d::Identity();
};

/// `n` keypoints of a bumpy unit sphere, moved (+ noise); a fraction `inliers` of the
/// correspondences are correct, the others point at a random target keypoint >= 0.1
/// away from the right one. With `overlap == false` the target is the keypoint set of a
/// *different* shape (no correct pair at all).
Scene
makeScene (int n, double inliers, double noise, std::uint64_t seed, bool overlap = true)
{
  static const mesh::TriangleMesh shape = mesh::makeBumpySphere (1.0, 3, 8, 0.25, 4);
  static const mesh::TriangleMesh other = mesh::makeBumpySphere (1.0, 3, 8, 0.25, 9);
  Scene s;
  s.motion.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd (0.7, Eigen::Vector3d (1.0, 2.0, 3.0).normalized())
          .toRotationMatrix();
  s.motion.topRightCorner<3, 1>() = Eigen::Vector3d (0.3, -0.2, 0.5);
  mesh::SplitMix64 rng (seed);
  auto pick = [&rng] (const mesh::TriangleMesh& m, int count) {
    std::vector<int> idx (m.numVertices());
    for (std::size_t k = 0; k < idx.size(); ++k)
      idx[k] = static_cast<int> (k);
    for (int k = static_cast<int> (idx.size()) - 1; k > 0; --k)
      std::swap (idx[k], idx[std::min (k, static_cast<int> (rng.uniform() * (k + 1)))]);
    std::vector<Eigen::Vector3d> out;
    for (int k = 0; k < count; ++k)
      out.push_back (m.vertices()[idx[k]]);
    return out;
  };
  const std::vector<Eigen::Vector3d> p = pick (shape, n);
  const std::vector<Eigen::Vector3d> o = overlap ? p : pick (other, n);
  std::vector<Eigen::Vector3d> q (n);
  for (int k = 0; k < n; ++k) {
    q[k] = s.motion.topLeftCorner<3, 3>() * o[k] + s.motion.topRightCorner<3, 1>();
    for (int d = 0; d < 3; ++d)
      q[k][d] += noise * rng.normal();
    s.source->push_back (pcl::PointXYZ (p[k].x(), p[k].y(), p[k].z()));
    s.target->push_back (pcl::PointXYZ (q[k].x(), q[k].y(), q[k].z()));
  }
  const int n_in = overlap ? static_cast<int> (std::lround (inliers * n)) : 0;
  for (int k = 0; k < n; ++k) {
    int j = k;
    if (k >= n_in)
      do
        j = static_cast<int> (rng.uniform() * n);
      while (overlap && (q[j] - q[k]).norm() < 0.1);
    s.correspondences.emplace_back (k, j, static_cast<float> (rng.uniform()));
  }
  return s;
}

bool
poseCorrect (const Eigen::Matrix4d& T, const Eigen::Matrix4d& truth)
{
  const Eigen::Matrix3d dR =
      T.topLeftCorner<3, 3>().transpose() * truth.topLeftCorner<3, 3>();
  const double angle = std::acos (std::clamp ((dR.trace() - 1.0) / 2.0, -1.0, 1.0));
  return angle < 0.01 &&
         (T.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm() < 0.01;
}

constexpr double kTau = 0.02;
constexpr int kTrials = 20; // scenes per benchmark; the counters are averages over them

void
BM_RigidRANSAC (benchmark::State& state, bool overlap)
{
  const int n = static_cast<int> (state.range (0));
  std::vector<Scene> scenes;
  for (int t = 0; t < kTrials; ++t)
    scenes.push_back (makeScene (n, 0.3, 0.004, 100 + t, overlap));
  RigidRANSACSettings settings;
  settings.inlier_threshold = kTau;
  CorrespondenceRejectorRigidRANSAC rejector (settings);
  pcl::console::setVerbosityLevel (pcl::console::L_ALWAYS);
  double correct = 0.0, success = 0.0;
  std::size_t t = 0;
  for (auto _ : state) {
    const Scene& s = scenes[t++ % scenes.size()];
    rejector.setInputSource (s.source);
    rejector.setInputTarget (s.target);
    pcl::Correspondences out;
    rejector.getRemainingCorrespondences (s.correspondences, out);
    benchmark::DoNotOptimize (out.data());
    if (t <= scenes.size()) {
      success += rejector.hasConverged();
      correct += rejector.hasConverged() &&
                 poseCorrect (rejector.getBestTransformationDouble(), s.motion);
    }
  }
  const double runs = static_cast<double> (std::min (t, scenes.size()));
  state.counters["reported_success"] = success / runs;
  state.counters["correct"] = overlap ? correct / runs : 0.0;
}

void
BM_PclSampleConsensus (benchmark::State& state, bool overlap)
{
  const int n = static_cast<int> (state.range (0));
  const int iterations = static_cast<int> (state.range (1));
  std::vector<Scene> scenes;
  for (int t = 0; t < kTrials; ++t)
    scenes.push_back (makeScene (n, 0.3, 0.004, 100 + t, overlap));
  pcl::registration::CorrespondenceRejectorSampleConsensus<pcl::PointXYZ> rejector;
  rejector.setInlierThreshold (kTau);
  rejector.setMaximumIterations (iterations);
  rejector.setRefineModel (true);
  pcl::console::setVerbosityLevel (pcl::console::L_ALWAYS);
  double correct = 0.0, success = 0.0;
  std::size_t t = 0;
  for (auto _ : state) {
    const Scene& s = scenes[t++ % scenes.size()];
    rejector.setInputSource (s.source);
    rejector.setInputTarget (s.target);
    pcl::Correspondences out;
    rejector.getRemainingCorrespondences (s.correspondences, out);
    benchmark::DoNotOptimize (out.data());
    if (t <= scenes.size()) {
      const bool claimed =
          out.size() < s.correspondences.size(); // its only failure signal
      success += claimed;
      correct +=
          claimed &&
          poseCorrect (rejector.getBestTransformation().cast<double>(), s.motion);
    }
  }
  const double runs = static_cast<double> (std::min (t, scenes.size()));
  state.counters["reported_success"] = success / runs;
  state.counters["correct"] = overlap ? correct / runs : 0.0;
}

void
BM_Assignment (benchmark::State& state)
{
  const int n = static_cast<int> (state.range (0));
  mesh::SplitMix64 rng (1);
  Eigen::MatrixXd C (n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      C (i, j) = rng.uniform();
  std::vector<int> r2c;
  for (auto _ : state) {
    solveAssignment (C, r2c);
    benchmark::DoNotOptimize (r2c.data());
  }
  int matched = 0;
  for (const int j : r2c)
    matched += j >= 0;
  state.counters["matched"] = matched;
}

/** The recognition's shape: 732 model x 400 scene keypoints, 20 finite costs per scene
 * keypoint (the KL pre-filter's shortlist), the rest +inf. Arg 0: with dummies, as
 * RecognitionByFitting calls it (the sparse solver); arg 1: without dummies, i.e. the
 * dense K^3 Hungarian on the 732 x 732 padded matrix, what a dense method pays here. */
void
BM_AssignmentRecognitionShape (benchmark::State& state)
{
  const int rows = 732, cols = 400, per_col = 20;
  mesh::SplitMix64 rng (2);
  Eigen::MatrixXd C =
      Eigen::MatrixXd::Constant (rows, cols, std::numeric_limits<double>::infinity());
  for (int j = 0; j < cols; ++j)
    for (int k = 0; k < per_col; ++k)
      C (static_cast<int> (rng.uniform() * rows) % rows, j) = rng.uniform();
  AssignmentSettings settings;
  if (state.range (0) == 1)
    settings.dummy_quantile = -1.0;
  std::vector<int> r2c;
  for (auto _ : state) {
    solveAssignment (C, r2c, nullptr, settings);
    benchmark::DoNotOptimize (r2c.data());
  }
  int matched = 0;
  for (const int j : r2c)
    matched += j >= 0;
  state.counters["matched"] = matched;
}

/// The 10 bunny scans as mchmm_register loads them (every other scanner row and
/// column, 1 mm voxel ICP targets with the mesh normals, 2 mm sources), once;
/// views[0] and [1] are bun000 and bun045.
const evaluation::MultiviewData*
bunnyViews ()
{
  static std::unique_ptr<evaluation::MultiviewData> data;
  static bool tried = false;
  if (!tried) {
    tried = true;
    const std::string dir = dataPath ("stanford/bunny/");
    std::vector<mesh::ScanPose> scans; // the 10 scans, in the .conf's order
    std::vector<std::string> paths;
    if (mesh::readStanfordConf (dir + "bun.conf", scans))
      for (const auto& scan : scans)
        paths.push_back (dir + scan.file);
    evaluation::MultiviewSettings settings;
    settings.conf_path = dir + "bun.conf";
    settings.grid_stride = 2;
    settings.icp = true;
    settings.surface_check = false;
    auto loaded = std::make_unique<evaluation::MultiviewData>();
    std::ostringstream log;
    if (!paths.empty() &&
        evaluation::loadMultiview (paths, settings, *loaded, nullptr, &log) &&
        loaded->have_gt)
      data = std::move (loaded);
  }
  return data.get();
}

/** The pairs with >= 30% true overlap, ICP started from the truth moved by 2 degrees
 * and 2 mm (a good RANSAC pose; `chance` = false) or by 60 degrees about the target's
 * centroid (a chance pose, which the surface check rejects after ICP; `chance` =
 * true), with mchmm_register's gates (8, 4, 2, 1 mm). Arg: 0 = point-to-point, 1 =
 * point-to-plane. Counters: mean rotation error after ICP (degrees) and the pairs. */
void
BM_PairICP (benchmark::State& state, bool chance)
{
  const evaluation::MultiviewData* data = bunnyViews();
  if (!data) {
    state.SkipWithError ("stanford/bunny not found (set PCL_MCHMM_DATA_DIR)");
    return;
  }
  ICPRefinementSettings settings;
  settings.gates = {0.008, 0.004, 0.002, 0.001};
  settings.point_to_plane = state.range (0) == 1;
  const double spin = chance ? 60.0 : 2.0;
  const Eigen::Matrix3d wrong =
      Eigen::AngleAxisd (spin * M_PI / 180.0, Eigen::Vector3d (1, 2, 3).normalized())
          .toRotationMatrix();
  struct Pair {
    int i, j;
    Eigen::Matrix4d truth, start;
  };
  std::vector<Pair> pairs;
  for (std::size_t p = 0; p < data->pair_list.size(); ++p) {
    if (data->gt_overlap[p] < 0.3)
      continue;
    const auto [i, j] = data->pair_list[p];
    Pair pair{i, j, data->views[i].gt.inverse() * data->views[j].gt, {}};
    // Rotate about the target's centroid, then shift by 2 mm.
    const Eigen::Vector3d c = data->view_centers[i];
    Eigen::Matrix4d perturb = Eigen::Matrix4d::Identity();
    perturb.topLeftCorner<3, 3>() = wrong;
    perturb.topRightCorner<3, 1>() = c - wrong * c + Eigen::Vector3d (0.002, 0, 0);
    pair.start = perturb * pair.truth;
    pairs.push_back (pair);
  }
  double error_sum = 0.0;
  int done = 0;
  for (auto _ : state)
    for (const Pair& p : pairs) {
      Eigen::Matrix4d refined;
      double overlap = 0.0;
      refinePairICP (data->views[p.j].sparse,
                     *data->views[p.i].icp_target,
                     p.start,
                     settings,
                     refined,
                     &overlap);
      benchmark::DoNotOptimize (refined.data());
      if (done < static_cast<int> (pairs.size())) {
        error_sum += mesh::rotationErrorDegrees (refined.topLeftCorner<3, 3>(),
                                                 p.truth.topLeftCorner<3, 3>());
        ++done;
      }
    }
  state.counters["pairs"] = static_cast<double> (pairs.size());
  state.counters["mean_rot_err_deg"] = done ? error_sum / done : 0.0;
}

/** One nearest neighbour for every point of bun045's 2 mm source cloud in bun000's
 * 1 mm target cloud (moved by the truth), as ICP asks them. Arg: 0 = PCL's
 * pcl::search::KdTree, 1 = search::SerialKdTree. Counter: the mean squared distance
 * (equal for both). */
void
BM_NearestNeighbour (benchmark::State& state)
{
  const evaluation::MultiviewData* data = bunnyViews();
  if (!data) {
    state.SkipWithError ("stanford/bunny not found (set PCL_MCHMM_DATA_DIR)");
    return;
  }
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree;
  if (state.range (0) == 0)
    tree.reset (new pcl::search::KdTree<pcl::PointXYZ>);
  else
    tree.reset (new search::SerialKdTree<pcl::PointXYZ>);
  tree->setInputCloud (data->views[0].dense);
  const Eigen::Matrix4f truth =
      (data->views[0].gt.inverse() * data->views[1].gt).cast<float>();
  CloudXYZ queries;
  pcl::transformPointCloud (*data->views[1].sparse, queries, truth);
  pcl::Indices nn;
  std::vector<float> d2;
  double sum = 0.0;
  for (auto _ : state) {
    sum = 0.0;
    for (const auto& q : queries)
      if (tree->nearestKSearch (q, 1, nn, d2) == 1)
        sum += d2[0];
    benchmark::DoNotOptimize (sum);
  }
  state.counters["queries"] = static_cast<double> (queries.size());
  state.counters["mean_sq_distance_mm2"] =
      1e6 * sum / std::max<std::size_t> (1, queries.size());
}

} // namespace

BENCHMARK (BM_NearestNeighbour)->Arg (0)->Arg (1)->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_PairICP, good_start, false)
    ->Arg (0)
    ->Arg (1)
    ->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_PairICP, chance_start, true)
    ->Arg (0)
    ->Arg (1)
    ->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_RigidRANSAC, overlap, true)
    ->Arg (75)
    ->Arg (250)
    ->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_PclSampleConsensus, overlap, true)
    ->Args ({75, 1000})
    ->Args ({75, 10000})
    ->Args ({250, 10000})
    ->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_RigidRANSAC, no_overlap, false)
    ->Arg (75)
    ->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_PclSampleConsensus, no_overlap, false)
    ->Args ({75, 10000})
    ->Unit (benchmark::kMillisecond);
BENCHMARK (BM_Assignment)->Arg (75)->Arg (300)->Unit (benchmark::kMillisecond);
BENCHMARK (BM_AssignmentRecognitionShape)
    ->Arg (0)
    ->Arg (1)
    ->Unit (benchmark::kMillisecond);

BENCHMARK_MAIN();
