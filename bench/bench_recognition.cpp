// Benchmarks of RecognitionByFitting's scene side, on scenes generated like the
// recognition benchmark's (SceneGenerator, seed 1, the 5-model library at 275 mm,
// 640 x 480 scans; generateScene below).
//
// The neighbour search behind SceneVerifier's ICP and verification (scene 0): the
// ~3,000 voxel-sampled vertices of the scene's first model, at its true pose (/0) and
// at a wrong one (/1: 30 deg and 40 mm off), are matched to the 166k-point range scan
// within a gate (/20 mm: d_K, the ICP start gate; /2 mm: about the verification
// distance).
//  - BM_NearestThenGate: PCL's KdTreeFLANN::nearestKSearch, then the gate test (the
//    baseline, what SceneVerifier did first);
//  - BM_BoundedNearest: KdTreeFLANN::radiusSearch with max_nn = 1 (what it did next);
//  - BM_SerialBoundedNearest: the same bounded search through search::SerialKdTree,
//    which skips FLANN's per-query OpenMP region (what it does now).
// The counter `matched` (samples with a scene point within the gate) must be the same
// for all three.
//
// BM_SceneHmmTraining: the HMM training of ~150 scene keypoints (every n-th vertex of
// the triangulated scene 2, d_K = 20 mm, the recognition's metric curvature radius)
// with the descriptor's EM settings (/0: tolerance 1e-6, 10 k-means runs) and with
// RecognitionSettings::defaultDescriptor (/1: 1e-4, 3 runs). Counters: EM iterations
// (mean, 90th percentile, runs capped at max_iterations) and the HMM stage's CPU
// seconds per describe call.

#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/recognition/recognition_by_fitting.h>
#include <pcl_mchmm/recognition/scene_generator.h>
#include <pcl_mchmm/search/serial_kdtree.h>

#include <pcl/kdtree/kdtree_flann.h>

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <tuple>

using namespace pcl_mchmm;

namespace {

/// Scene `index` of the recognition benchmark and, optionally, the library meshes.
bool
generateScene (int index,
               recognition::GeneratedScene& scene,
               std::map<std::string, mesh::TriangleMesh>* library = nullptr)
{
  recognition::SceneSettings settings;
  settings.seed = 1;
  settings.min_diagonal = settings.max_diagonal = 275.0;
  recognition::SceneGenerator generator (settings);
  std::string error;
  for (const char* name : {"models/armadillo.off",
                           "models/bull.off",
                           "models/dino.off",
                           "models/homer.off",
                           "uwa/parasaurolophus_6700.ply"}) {
    mesh::TriangleMesh m;
    if (!io::loadTriangleMesh (dataPath (name), m, &error) ||
        !generator.addModel (name, m, &error)) {
      std::fprintf (stderr, "bench_recognition: %s\n", error.c_str());
      return false;
    }
    if (library != nullptr)
      library->emplace (name, std::move (m));
  }
  if (!generator.generate (index, scene, &error)) {
    std::fprintf (stderr, "bench_recognition: %s\n", error.c_str());
    return false;
  }
  return true;
}

struct Fixture {
  bool ok = false;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  search::SerialKdTree<pcl::PointXYZ> serial_tree; // the same points
  std::vector<pcl::PointXYZ> queries[2];           // true pose, wrong pose
};

const Fixture&
fixture ()
{
  static const std::unique_ptr<Fixture> f = [] {
    auto f = std::make_unique<Fixture>();
    std::map<std::string, mesh::TriangleMesh> library;
    recognition::GeneratedScene scene;
    if (!generateScene (0, scene, &library))
      return f;
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& p : scene.points)
      if (p.allFinite())
        cloud->push_back (pcl::PointXYZ (static_cast<float> (p.x()),
                                         static_cast<float> (p.y()),
                                         static_cast<float> (p.z())));
    f->tree.setInputCloud (cloud);
    f->serial_tree.setInputCloud (cloud);
    // The first placed model's vertices on a voxel grid of sqrt(area / 3000), as
    // RecognitionByFitting samples its models.
    const recognition::PlacedModel& placed = scene.models.front();
    const mesh::TriangleMesh& model = library.at (placed.name);
    const double voxel =
        std::sqrt (model.totalArea() * placed.scale * placed.scale / 3000.0);
    std::map<std::tuple<long, long, long>, Eigen::Vector3d> grid;
    for (const auto& v : model.vertices()) {
      const Eigen::Vector3d p = placed.scale * v;
      grid.emplace (std::make_tuple (static_cast<long> (std::floor (p.x() / voxel)),
                                     static_cast<long> (std::floor (p.y() / voxel)),
                                     static_cast<long> (std::floor (p.z() / voxel))),
                    p);
    }
    Eigen::Matrix4d wrong = Eigen::Matrix4d::Identity();
    wrong.topLeftCorner<3, 3>() =
        Eigen::AngleAxisd (30.0 * M_PI / 180.0,
                           Eigen::Vector3d (1, 2, 0.5).normalized())
            .toRotationMatrix();
    wrong.topRightCorner<3, 1>() = Eigen::Vector3d (40.0, 0.0, 0.0);
    const Eigen::Matrix4d poses[2] = {placed.model_to_scene,
                                      placed.model_to_scene * wrong};
    for (int k = 0; k < 2; ++k)
      for (const auto& [key, p] : grid) {
        const Eigen::Vector3d q = (poses[k] * p.homogeneous()).head<3>();
        f->queries[k].push_back (pcl::PointXYZ (static_cast<float> (q.x()),
                                                static_cast<float> (q.y()),
                                                static_cast<float> (q.z())));
      }
    f->ok = true;
    return f;
  }();
  return *f;
}

/// Times `matches (tree, query, gate)` over the queries of pose state.range (0) at the
/// gate state.range (1) (mm), with PCL's tree or (`serial`) search::SerialKdTree;
/// counts the matched samples.
template <typename Matches>
void
runSearch (benchmark::State& state, Matches matches, bool serial = false)
{
  const Fixture& f = fixture();
  if (!f.ok) {
    state.SkipWithError ("no benchmark scene (PCL_MCHMM_DATA_DIR?)");
    return;
  }
  const auto& queries = f.queries[state.range (0)];
  const double gate = static_cast<double> (state.range (1));
  int matched = 0;
  for (auto _ : state) {
    matched = 0;
    for (const auto& q : queries)
      matched += serial ? matches (f.serial_tree, q, gate) : matches (f.tree, q, gate);
    benchmark::DoNotOptimize (matched);
  }
  state.counters["matched"] = matched;
  state.counters["queries"] = static_cast<double> (queries.size());
}

void
BM_NearestThenGate (benchmark::State& state)
{
  pcl::Indices idx (1);
  std::vector<float> d2 (1);
  runSearch (state, [&] (const auto& tree, const pcl::PointXYZ& q, double gate) {
    return tree.nearestKSearch (q, 1, idx, d2) == 1 && d2[0] < gate * gate;
  });
}

void
BM_BoundedNearest (benchmark::State& state)
{
  pcl::Indices idx;
  std::vector<float> d2;
  runSearch (state, [&] (const auto& tree, const pcl::PointXYZ& q, double gate) {
    return tree.radiusSearch (q, gate, idx, d2, 1) == 1;
  });
}

void
BM_SerialBoundedNearest (benchmark::State& state)
{
  pcl::Indices idx;
  std::vector<float> d2;
  runSearch (
      state,
      [&] (const auto& tree, const pcl::PointXYZ& q, double gate) {
        return tree.radiusSearch (q, gate, idx, d2, 1) == 1;
      },
      true);
}

/// The triangulated scene 2 (as mchmm_make_scenes writes it and the recognition apps
/// load it) and ~150 of its vertices.
struct TrainingFixture {
  bool ok = false;
  std::shared_ptr<mesh::TriangleMesh> scene = std::make_shared<mesh::TriangleMesh>();
  std::vector<int> vertices;
};

const TrainingFixture&
trainingFixture ()
{
  static const std::unique_ptr<TrainingFixture> f = [] {
    auto f = std::make_unique<TrainingFixture>();
    recognition::GeneratedScene generated;
    if (!generateScene (2, generated))
      return f;
    pcl::PointCloud<pcl::PointXYZ> cloud (generated.camera.width,
                                          generated.camera.height);
    cloud.is_dense = false;
    for (std::size_t p = 0; p < cloud.size(); ++p)
      cloud[p].getVector3fMap() = generated.points[p].cast<float>();
    io::RangeScanSettings range;
    range.viewpoint = Eigen::Vector3d::Zero();
    pcl::PolygonMesh polygons;
    mesh::MeshBuildSettings build;
    build.orient_outward = false;
    build.viewpoint = Eigen::Vector3d::Zero();
    std::string error;
    if (!io::triangulateOrganizedCloud (cloud, polygons, range, &error) ||
        !io::toTriangleMesh (polygons, *f->scene, build, &error)) {
      std::fprintf (stderr, "bench_recognition: %s\n", error.c_str());
      return f;
    }
    const int stride = std::max (1, f->scene->numVertices() / 150);
    for (int v = 0; v < f->scene->numVertices(); v += stride)
      f->vertices.push_back (v);
    f->ok = true;
    return f;
  }();
  return *f;
}

void
BM_SceneHmmTraining (benchmark::State& state)
{
  const TrainingFixture& f = trainingFixture();
  if (!f.ok) {
    state.SkipWithError ("no benchmark scene (PCL_MCHMM_DATA_DIR?)");
    return;
  }
  // Recognition's descriptor, with its own (range 1) or the descriptor's (range 0) HMM
  // training settings.
  const recognition::RecognitionSettings defaults;
  features::MCHMMSettings settings = defaults.descriptor;
  if (state.range (0) == 0)
    settings.hmm = features::MCHMMSettings().hmm;
  settings.support_radius = defaults.support_radius;
  settings.compute_saliency = false;
  settings.num_threads = 2;
  features::MCHMMDescriber describer (settings);
  if (!describer.setMesh (f.scene)) {
    state.SkipWithError ("setMesh failed");
    return;
  }
  std::vector<features::KeypointDescription> out;
  double hmm_seconds = 0.0;
  for (auto _ : state) {
    const double before = describer.timings().hmm;
    describer.describe (f.vertices, out);
    hmm_seconds = describer.timings().hmm - before;
    benchmark::DoNotOptimize (out.data());
  }
  std::vector<int> iterations;
  for (const auto& d : out)
    if (d.valid)
      iterations.push_back (d.iterations);
  if (iterations.empty()) {
    state.SkipWithError ("no valid keypoint");
    return;
  }
  std::sort (iterations.begin(), iterations.end());
  double sum = 0.0;
  for (int i : iterations)
    sum += i;
  state.counters["keypoints"] = static_cast<double> (iterations.size());
  state.counters["em_iterations"] = sum / iterations.size();
  state.counters["em_iterations_p90"] = iterations[iterations.size() * 9 / 10];
  state.counters["em_capped"] = static_cast<double> (
      std::count (iterations.begin(), iterations.end(), settings.hmm.max_iterations));
  state.counters["hmm_cpu_s"] = hmm_seconds;
}

} // namespace

BENCHMARK (BM_SceneHmmTraining)->Arg (0)->Arg (1)->Unit (benchmark::kMillisecond);
BENCHMARK (BM_NearestThenGate)
    ->ArgsProduct ({{0, 1}, {20, 2}})
    ->Unit (benchmark::kMicrosecond);
BENCHMARK (BM_BoundedNearest)
    ->ArgsProduct ({{0, 1}, {20, 2}})
    ->Unit (benchmark::kMicrosecond);
BENCHMARK (BM_SerialBoundedNearest)
    ->ArgsProduct ({{0, 1}, {20, 2}})
    ->Unit (benchmark::kMicrosecond);

BENCHMARK_MAIN();
