// End-to-end description of TOSCA david0 (52,565 vertices, all detected keypoints),
// MC-HMM against PCL's SHOT at the same keypoints and support radius, in the same
// process (the machine is noisy, so only the ratio means much). FPFH is left out: at
// d_K on this dense mesh it takes ~0.8 s per keypoint.
#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/io/mesh_io.h>

#include <pcl/features/shot_omp.h>
#include <pcl/search/kdtree.h>

#include <benchmark/benchmark.h>

using namespace pcl_mchmm;

namespace {

struct Fixture {
  std::shared_ptr<mesh::TriangleMesh> mesh;
  std::vector<int> keypoints;
  double support_radius = 0.0;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::PointCloud<pcl::Normal>::Ptr normals{new pcl::PointCloud<pcl::Normal>};
  bool ok = false;

  Fixture()
  {
    mesh = std::make_shared<mesh::TriangleMesh>();
    if (!io::loadTriangleMesh (dataPath ("tosca/david0.off"), *mesh))
      return;
    features::MCHMMDescriber describer;
    if (!describer.setMesh (mesh))
      return;
    keypoints = describer.saliency().keypoints;
    support_radius = describer.supportRadius();
    for (int v = 0; v < mesh->numVertices(); ++v) {
      cloud->push_back (pcl::PointXYZ (
          mesh->vertex (v).x(), mesh->vertex (v).y(), mesh->vertex (v).z()));
      const Eigen::Vector3d& n = mesh->vertexNormals()[v];
      normals->push_back (pcl::Normal (n.x(), n.y(), n.z()));
    }
    ok = !keypoints.empty();
  }
};

Fixture&
fixture ()
{
  static Fixture f;
  return f;
}

void
describeAll (benchmark::State& state, const features::MCHMMSettings& settings_in)
{
  Fixture& f = fixture();
  if (!f.ok) {
    state.SkipWithError ("tosca/david0.off not found (set PCL_MCHMM_DATA_DIR)");
    return;
  }
  features::MCHMMSettings settings = settings_in;
  settings.num_threads = static_cast<int> (state.range (0));
  features::DescriberTimings t;
  double iterations = 0.0;
  for (auto _ : state) {
    features::MCHMMDescriber describer (settings);
    describer.setMesh (f.mesh);
    std::vector<features::KeypointDescription> out;
    describer.describe (f.keypoints, out);
    benchmark::DoNotOptimize (out.data());
    t = describer.timings();
    iterations = 0.0;
    for (const auto& d : out)
      iterations += d.iterations;
    iterations /= std::max<std::size_t> (1, out.size());
  }
  state.counters["em_iterations"] = iterations;
  state.counters["keypoints"] = f.keypoints.size();
  state.counters["curvature_s"] = t.curvature;
  state.counters["saliency_s"] = t.saliency;
  state.counters["rings_cpu_s"] = t.rings;
  state.counters["hmm_cpu_s"] = t.hmm;
}

/// The default descriptor (v2).
void
BM_MCHMM_Describe (benchmark::State& state)
{
  describeAll (state, features::MCHMMSettings());
}
BENCHMARK (BM_MCHMM_Describe)
    ->Arg (1)
    ->Arg (2)
    ->Unit (benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations (2);

/// The default descriptor with the training it had before issue #19 (10 k-means++
/// runs, EM tolerance 1e-6), for the A/B of the training time in one process.
void
BM_MCHMM_Describe_SlowTraining (benchmark::State& state)
{
  features::MCHMMSettings settings;
  settings.hmm.kmeans_restarts = 10;
  settings.hmm.tolerance = 1e-6;
  describeAll (state, settings);
}
BENCHMARK (BM_MCHMM_Describe_SlowTraining)
    ->Arg (1)
    ->Unit (benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations (2);

template <typename EstimatorT, typename OutT>
void
runPCL (benchmark::State& state)
{
  Fixture& f = fixture();
  if (!f.ok) {
    state.SkipWithError ("tosca/david0.off not found (set PCL_MCHMM_DATA_DIR)");
    return;
  }
  pcl::IndicesPtr indices (new pcl::Indices (f.keypoints.begin(), f.keypoints.end()));
  for (auto _ : state) {
    EstimatorT estimator;
    estimator.setNumberOfThreads (static_cast<unsigned> (state.range (0)));
    estimator.setInputCloud (f.cloud);
    estimator.setInputNormals (f.normals);
    estimator.setIndices (indices);
    estimator.setSearchMethod (pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
    estimator.setRadiusSearch (f.support_radius);
    pcl::PointCloud<OutT> out;
    estimator.compute (out);
    benchmark::DoNotOptimize (out.data());
  }
  state.counters["keypoints"] = f.keypoints.size();
}

void
BM_PCL_SHOT (benchmark::State& state)
{
  runPCL<pcl::SHOTEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::SHOT352>,
         pcl::SHOT352> (state);
}
BENCHMARK (BM_PCL_SHOT)
    ->Arg (1)
    ->Arg (2)
    ->Unit (benchmark::kMillisecond)
    ->UseRealTime();

} // namespace

BENCHMARK_MAIN();
