// Whole-mesh curvature on TOSCA david0.off (52,565 vertices). Target (issue #2 §5): < 1
// s.
//
//   build-*/bench/bench_geometry [--benchmark_filter=Quadric]

#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/geometry/curvature.h>
#include <pcl_mchmm/mesh/neighborhood.h>
#include <pcl_mchmm/mesh/off_io.h>

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

namespace {

using pcl_mchmm::geometry::CurvatureMethod;

/// The mesh is read and built once for all cases; nullptr (with `error`) when the data
/// is missing.
const pcl_mchmm::mesh::TriangleMesh*
david (std::string& error)
{
  static std::string load_error;
  static const pcl_mchmm::mesh::TriangleMesh* mesh =
      [] () -> pcl_mchmm::mesh::TriangleMesh* {
    const std::string path = pcl_mchmm::dataPath ("tosca/david0.off");
    if (!pcl_mchmm::fileExists (path)) {
      load_error = "data file missing: " + path + " (set PCL_MCHMM_DATA_DIR)";
      return nullptr;
    }
    pcl_mchmm::mesh::PolygonSoup soup;
    auto* m = new pcl_mchmm::mesh::TriangleMesh();
    if (!pcl_mchmm::mesh::readOFF (path, soup, &load_error) ||
        !m->build (std::move (soup.vertices), soup.polygons, {}, &load_error)) {
      delete m;
      return nullptr;
    }
    return m;
  }();
  error = load_error;
  return mesh;
}

/** radius_factor: the quadric fit radius in mean edge lengths (the CurvatureSettings
 * default is 2, the descriptor's 4). The quadric cases count the mean ball size
 * (vertices per fit, untimed): david0's triangles are very uneven, so a radius of a few
 * mean edges holds far more vertices in its dense parts. */
void
curvature (benchmark::State& state, CurvatureMethod method, double radius_factor = 2.0)
{
  std::string error;
  const pcl_mchmm::mesh::TriangleMesh* mesh = david (error);
  if (mesh == nullptr) {
    state.SkipWithError (error.c_str());
    return;
  }
  pcl_mchmm::geometry::CurvatureSettings settings;
  settings.method = method;
  settings.radius_factor = radius_factor;
  settings.num_threads = static_cast<int> (state.range (0));
  pcl_mchmm::geometry::CurvatureField field;
  for (auto _ : state) {
    if (!pcl_mchmm::geometry::computeCurvature (*mesh, settings, field, &error)) {
      state.SkipWithError (error.c_str());
      return;
    }
    benchmark::DoNotOptimize (field.shape_index.data());
  }
  state.counters["vertices"] = mesh->numVertices();
  state.counters["failed"] = field.failed_vertices;
  state.SetItemsProcessed (state.iterations() * mesh->numVertices());
  if (method == CurvatureMethod::Quadric) {
    pcl_mchmm::mesh::EuclideanBallCollector collector (*mesh);
    std::vector<int> ball;
    double total = 0.0;
    for (int v = 0; v < mesh->numVertices(); ++v)
      total += collector.collect (v, field.radius, ball);
    state.counters["mean_ball"] = total / mesh->numVertices();
  }
}

void
BM_CurvatureQuadric (benchmark::State& state)
{
  curvature (state, CurvatureMethod::Quadric);
}
void
BM_CurvatureQuadric4mr (benchmark::State& state)
{
  curvature (state, CurvatureMethod::Quadric, 4.0);
}
void
BM_CurvatureRusinkiewicz (benchmark::State& state)
{
  curvature (state, CurvatureMethod::Rusinkiewicz);
}
void
BM_CurvatureMeyer (benchmark::State& state)
{
  curvature (state, CurvatureMethod::Meyer);
}

// Argument = OpenMP threads.
BENCHMARK (BM_CurvatureQuadric)
    ->Arg (1)
    ->Arg (2)
    ->Unit (benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK (BM_CurvatureQuadric4mr)
    ->Arg (1)
    ->Arg (2)
    ->Unit (benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK (BM_CurvatureRusinkiewicz)
    ->Arg (1)
    ->Arg (2)
    ->Unit (benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK (BM_CurvatureMeyer)->Arg (1)->Unit (benchmark::kMillisecond)->UseRealTime();

} // namespace

BENCHMARK_MAIN();
