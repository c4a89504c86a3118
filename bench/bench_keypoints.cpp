// Mesh-saliency keypoints: speed on david0 and the TOSCA calibration report.
//
//   bench_keypoints                 Google Benchmark: detector on david0, 1 and 2
//   threads,
//                                   and the fast filter against brute force.
//   bench_keypoints --calibration   detector on the four TOSCA reference poses; prints
//   count,
//                                   min pairwise keypoint distance / d_K, extremity
//                                   coverage and mirror consistency (the table in
//                                   SaliencySettings comes from here). Environment
//                                   overrides for sweeps: PCL_MCHMM_KP_SCALES="1,2,3",
//                                   PCL_MCHMM_KP_TAU, PCL_MCHMM_KP_NMS,
//                                   PCL_MCHMM_KP_EPS, PCL_MCHMM_KP_RATIO.
//
// "Extremities" are tips of the shape: local maxima, within a connected ball of radius
// 0.15 D, of the edge-path distance from the vertex nearest the centroid (head,
// hands/paws, feet, tail, ears). "tips hit" = fraction of tips with a keypoint within
// d_K; "kp@tip" = fraction of keypoints within d_K of a tip. "mirror" (cat, dog:
// exactly symmetric in x) = fraction of keypoints whose mirror image has a keypoint
// within r_nms.

#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/keypoints/mesh_saliency.h>
#include <pcl_mchmm/mesh/off_io.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <queue>
#include <sstream>
#include <string>
#include <vector>

namespace {

using pcl_mchmm::keypoints::MeshSaliencyDetector;
using pcl_mchmm::keypoints::SaliencyResult;
using pcl_mchmm::keypoints::SaliencySettings;
using pcl_mchmm::mesh::TriangleMesh;

bool
loadTosca (const std::string& name, TriangleMesh& mesh)
{
  static std::map<std::string, TriangleMesh> cache;
  auto it = cache.find (name);
  if (it != cache.end()) {
    mesh = it->second;
    return true;
  }
  pcl_mchmm::mesh::PolygonSoup soup;
  std::string error;
  if (!pcl_mchmm::mesh::readOFF (
          pcl_mchmm::dataPath ("tosca/" + name + ".off"), soup, &error) ||
      !mesh.build (std::move (soup.vertices), soup.polygons, {}, &error)) {
    std::fprintf (stderr, "cannot load %s: %s\n", name.c_str(), error.c_str());
    return false;
  }
  cache[name] = mesh;
  return true;
}

SaliencySettings
settingsFromEnvironment ()
{
  SaliencySettings s;
  if (const char* v = std::getenv ("PCL_MCHMM_KP_SCALES")) {
    s.scales.clear();
    std::stringstream in (v);
    std::string item;
    while (std::getline (in, item, ','))
      s.scales.push_back (std::atof (item.c_str()));
  }
  if (const char* v = std::getenv ("PCL_MCHMM_KP_TAU"))
    s.threshold = std::atof (v);
  if (const char* v = std::getenv ("PCL_MCHMM_KP_NMS"))
    s.nms_radius_ratio = std::atof (v);
  if (const char* v = std::getenv ("PCL_MCHMM_KP_EPS"))
    s.eps_ratio = std::atof (v);
  if (const char* v = std::getenv ("PCL_MCHMM_KP_RATIO"))
    s.cluster_spacing_ratio = std::atof (v);
  return s;
}

/// Edge-path distance from `source` (Dijkstra).
std::vector<double>
dijkstra (const TriangleMesh& mesh, int source)
{
  std::vector<double> dist (mesh.numVertices(),
                            std::numeric_limits<double>::infinity());
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;
  dist[source] = 0.0;
  heap.emplace (0.0, source);
  while (!heap.empty()) {
    const auto [d, v] = heap.top();
    heap.pop();
    if (d > dist[v])
      continue;
    const auto& adj = mesh.vertexNeighbors();
    for (const int* u = adj.begin (v); u != adj.end (v); ++u) {
      const double nd = d + (mesh.vertex (*u) - mesh.vertex (v)).norm();
      if (nd < dist[*u]) {
        dist[*u] = nd;
        heap.emplace (nd, *u);
      }
    }
  }
  return dist;
}

std::vector<int>
extremities (const TriangleMesh& mesh)
{
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : mesh.vertices())
    centroid += p;
  centroid /= mesh.numVertices();
  int centre = 0;
  for (int v = 1; v < mesh.numVertices(); ++v)
    if ((mesh.vertex (v) - centroid).squaredNorm() <
        (mesh.vertex (centre) - centroid).squaredNorm())
      centre = v;
  const std::vector<double> dist = dijkstra (mesh, centre);
  const double r2 = std::pow (0.15 * mesh.boundingBoxDiagonal(), 2);
  std::vector<int> tips;
  std::vector<int> queue;
  std::vector<char> seen (mesh.numVertices(), 0);
  for (int v = 0; v < mesh.numVertices(); ++v) {
    if (!std::isfinite (dist[v]))
      continue;
    bool is_max = true;
    queue.assign (1, v);
    std::vector<int> touched (1, v);
    seen[v] = 1;
    for (std::size_t q = 0; q < queue.size() && is_max; ++q) {
      const auto& adj = mesh.vertexNeighbors();
      for (const int* u = adj.begin (queue[q]); u != adj.end (queue[q]); ++u) {
        if (seen[*u] || (mesh.vertex (*u) - mesh.vertex (v)).squaredNorm() > r2)
          continue;
        seen[*u] = 1;
        touched.push_back (*u);
        if (dist[*u] > dist[v] || (dist[*u] == dist[v] && *u < v)) {
          is_max = false;
          break;
        }
        queue.push_back (*u);
      }
    }
    for (int t : touched)
      seen[t] = 0;
    if (is_max)
      tips.push_back (v);
  }
  return tips;
}

int
runCalibration ()
{
  const SaliencySettings settings = settingsFromEnvironment();
  std::printf ("scales {");
  for (double s : settings.scales)
    std::printf (" %g", s);
  std::printf (" } tau %.3f nms %.3f eps_ratio %.4f cluster ratio %.2f\n",
               settings.threshold,
               settings.nms_radius_ratio,
               settings.eps_ratio,
               settings.cluster_spacing_ratio);
  std::printf ("%-9s %7s %6s %5s %5s %8s %6s %5s %6s %7s %6s %6s  %s\n",
               "model",
               "verts",
               "target",
               "count",
               "cand",
               "min/dK",
               "tips",
               "hit",
               "kp@tip",
               "mirror",
               "peak",
               "time",
               "W_i");
  const char* names[] = {"cat0", "centaur0", "david0", "dog0"};
  const int targets[] = {60, 75, 57, 75};
  for (int k = 0; k < 4; ++k) {
    TriangleMesh mesh;
    if (!loadTosca (names[k], mesh))
      return 1;
    MeshSaliencyDetector detector (settings);
    detector.setNumberOfThreads (2);
    SaliencyResult result;
    std::string error;
    const auto t0 = std::chrono::steady_clock::now();
    if (!detector.compute (mesh, result, &error)) {
      std::fprintf (stderr, "%s: %s\n", names[k], error.c_str());
      return 1;
    }
    const double seconds =
        std::chrono::duration<double> (std::chrono::steady_clock::now() - t0).count();
    const auto& kp = result.keypoints;
    double min_dist = std::numeric_limits<double>::infinity();
    for (std::size_t a = 0; a < kp.size(); ++a)
      for (std::size_t b = a + 1; b < kp.size(); ++b)
        min_dist =
            std::min (min_dist, (mesh.vertex (kp[a]) - mesh.vertex (kp[b])).norm());
    const std::vector<int> tips = extremities (mesh);
    const double dk = result.support_radius;
    int hit = 0, near = 0;
    for (int t : tips)
      for (int q : kp)
        if ((mesh.vertex (t) - mesh.vertex (q)).norm() < dk) {
          ++hit;
          break;
        }
    for (int q : kp)
      for (int t : tips)
        if ((mesh.vertex (t) - mesh.vertex (q)).norm() < dk) {
          ++near;
          break;
        }
    const double cx = mesh.boundingBox().center().x();
    const double r_nms = settings.nms_radius_ratio * dk;
    int mirrored = 0;
    for (int q : kp) {
      Eigen::Vector3d m = mesh.vertex (q);
      m.x() = 2.0 * cx - m.x();
      for (int o : kp)
        if ((mesh.vertex (o) - m).norm() < r_nms) {
          ++mirrored;
          break;
        }
    }
    std::printf ("%-9s %7d %6d %5zu %5d %8.3f %6zu %5.2f %6.2f %7.2f %6.3f %5.2fs ",
                 names[k],
                 mesh.numVertices(),
                 targets[k],
                 kp.size(),
                 result.num_candidates,
                 kp.size() > 1 ? min_dist / dk : 0.0,
                 tips.size(),
                 tips.empty() ? 0.0 : double (hit) / tips.size(),
                 kp.empty() ? 0.0 : double (near) / kp.size(),
                 kp.empty() ? 0.0 : double (mirrored) / kp.size(),
                 result.peak_strength,
                 seconds);
    for (double wi : result.scale_weights)
      std::printf (" %.2f", wi);
    std::printf ("\n");
    if (std::getenv ("PCL_MCHMM_KP_DUMP")) { // keypoint positions for plotting
      const std::string path =
          std::string (std::getenv ("PCL_MCHMM_KP_DUMP")) + names[k] + ".txt";
      if (FILE* f = std::fopen (path.c_str(), "w")) {
        for (int q : kp)
          std::fprintf (f,
                        "%d %.4f %.4f %.4f %.4f\n",
                        q,
                        mesh.vertex (q).x(),
                        mesh.vertex (q).y(),
                        mesh.vertex (q).z(),
                        result.saliency[q]);
        std::fclose (f);
      }
    }
  }
  return 0;
}

void
BM_SaliencyDavid0 (benchmark::State& state)
{
  TriangleMesh mesh;
  if (!loadTosca ("david0", mesh)) {
    state.SkipWithError ("david0.off not found");
    return;
  }
  MeshSaliencyDetector detector;
  detector.setNumberOfThreads (static_cast<int> (state.range (0)));
  SaliencyResult result;
  for (auto _ : state) {
    detector.compute (mesh, result);
    benchmark::DoNotOptimize (result.keypoints.data());
  }
  state.counters["keypoints"] = static_cast<double> (result.keypoints.size());
}
BENCHMARK (BM_SaliencyDavid0)
    ->Arg (1)
    ->Arg (2)
    ->Unit (benchmark::kMillisecond)
    ->UseRealTime();

/// The widest default Gaussian filter on david0 (sigma = 2 * 4 * eps = 11.3,
/// support 22.5) with the cluster spacing ratio as argument / 100. The exact filter
/// (ratio 0) is left out: it took 11.3 s of CPU (one thread) for sigma = 8.45 while
/// writing this.
void
BM_FilterDavid0 (benchmark::State& state)
{
  TriangleMesh mesh;
  if (!loadTosca ("david0", mesh)) {
    state.SkipWithError ("david0.off not found");
    return;
  }
  const SaliencySettings defaults;
  const double eps = std::max (defaults.eps_ratio * mesh.boundingBoxDiagonal(),
                               defaults.eps_resolution * mesh.meanEdgeLength());
  const double sigma = 2.0 * defaults.scales.back() * eps;
  const double ratio = static_cast<double> (state.range (0)) / 100.0;
  std::vector<Eigen::Vector3d> out;
  for (auto _ : state) {
    pcl_mchmm::keypoints::gaussianFilterPositions (mesh, sigma, out, ratio, true, 1);
    benchmark::DoNotOptimize (out.data());
  }
}
BENCHMARK (BM_FilterDavid0)
    ->Arg (25)
    ->Arg (50)
    ->Unit (benchmark::kMillisecond)
    ->UseRealTime();

} // namespace

int
main (int argc, char** argv)
{
  for (int i = 1; i < argc; ++i)
    if (std::strcmp (argv[i], "--calibration") == 0)
      return runCalibration();
  benchmark::Initialize (&argc, argv);
  if (benchmark::ReportUnrecognizedArguments (argc, argv))
    return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
