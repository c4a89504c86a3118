// Geodesic rings + observations per keypoint on TOSCA david0.off (52,565 vertices), d_K
// = 5 % of the bounding-box diagonal, K = 15, T = 150, single-threaded. Target (issue
// #2 §5): rings + observations for one keypoint in under 2 ms. Each iteration processes
// one of 50 fixed vertices spread over the mesh.
//
//   build-*/bench/bench_geodesic [--benchmark_filter=RingsAndObservations]
//
// Counters: patch_faces / levels / patch_vertices = refined patch size and subdivision
// levels (averages over the keypoints visited), valid = fraction of valid keypoints.

#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/geodesic/observations.h>
#include <pcl_mchmm/geodesic/rings.h>
#include <pcl_mchmm/geometry/curvature.h>
#include <pcl_mchmm/mesh/off_io.h>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace {

using namespace pcl_mchmm;

struct Fixture {
  mesh::TriangleMesh mesh;
  std::vector<double> shape_index, saliency;
  std::vector<Eigen::Vector3d> normals;
  std::vector<int> keypoints;
  std::string error;
  bool synthetic_curvature = false;
};

const Fixture&
fixture ()
{
  static const Fixture* f = [] {
    auto* fx = new Fixture();
    const std::string path = dataPath ("tosca/david0.off");
    mesh::PolygonSoup soup;
    if (!fileExists (path)) {
      fx->error = "data file missing: " + path + " (set PCL_MCHMM_DATA_DIR)";
      return fx;
    }
    if (!mesh::readOFF (path, soup, &fx->error) ||
        !fx->mesh.build (std::move (soup.vertices), soup.polygons, {}, &fx->error))
      return fx;
    const int nv = fx->mesh.numVertices();
    geometry::CurvatureField curv;
    if (geometry::computeCurvature (fx->mesh, geometry::CurvatureSettings(), curv) &&
        static_cast<int> (curv.shape_index.size()) == nv) {
      fx->shape_index = curv.shape_index;
      fx->normals = curv.normals;
    }
    else { // same cost for the observations: a synthetic smooth field and the mesh
           // normals
      fx->synthetic_curvature = true;
      fx->shape_index.resize (nv);
      for (int v = 0; v < nv; ++v)
        fx->shape_index[v] = std::tanh (fx->mesh.vertex (v).x());
      fx->normals = fx->mesh.vertexNormals();
    }
    // Saliency is the detector's output (a later issue): a synthetic positive field,
    // mean-normalised.
    std::vector<double> s (nv);
    for (int v = 0; v < nv; ++v)
      s[v] = 1.0 + 0.5 * std::sin (0.1 * fx->mesh.vertex (v).y());
    geodesic::normalizeByMean (s, fx->saliency);
    for (int i = 0; i < 50; ++i) {
      int v = static_cast<int> (static_cast<long long> (i) * nv / 50);
      while (v < nv && fx->mesh.vertexFaces().degree (v) == 0)
        ++v;
      if (v < nv)
        fx->keypoints.push_back (v);
    }
    return fx;
  }();
  return *f;
}

struct PatchCounters {
  double faces = 0, vertices = 0, levels = 0, valid = 0;
  long long n = 0;
  void
  add (const geodesic::KeypointRings& kp)
  {
    faces += kp.patch_faces;
    vertices += kp.patch_vertices;
    levels += kp.refinement_levels;
    valid += kp.valid ? 1 : 0;
    ++n;
  }
  void
  report (benchmark::State& state) const
  {
    if (n == 0)
      return;
    state.counters["patch_faces"] = faces / n;
    state.counters["patch_vertices"] = vertices / n;
    state.counters["levels"] = levels / n;
    state.counters["valid"] = valid / n;
  }
};

void
BM_RingsAndObservations (benchmark::State& state)
{
  const Fixture& fx = fixture();
  if (!fx.error.empty()) {
    state.SkipWithError (fx.error.c_str());
    return;
  }
  geodesic::GeodesicRingExtractor extractor (fx.mesh, geodesic::RingSettings());
  const geodesic::VertexFields fields{&fx.shape_index, &fx.normals, &fx.saliency};
  geodesic::KeypointRings kp;
  std::vector<Eigen::MatrixXd> obs;
  PatchCounters counters;
  std::size_t i = 0;
  for (auto _ : state) {
    const int v = fx.keypoints[i++ % fx.keypoints.size()];
    extractor.compute (v, fx.normals[v], kp);
    geodesic::computeObservations (
        fx.mesh, kp, fields, geodesic::ObservationSettings(), obs);
    benchmark::DoNotOptimize (obs.data());
    counters.add (kp);
  }
  counters.report (state);
  state.SetLabel (fx.synthetic_curvature ? "synthetic si field"
                                         : "si from computeCurvature");
}
BENCHMARK (BM_RingsAndObservations)->Unit (benchmark::kMillisecond);

void
BM_RingsOnly (benchmark::State& state)
{
  const Fixture& fx = fixture();
  if (!fx.error.empty()) {
    state.SkipWithError (fx.error.c_str());
    return;
  }
  geodesic::GeodesicRingExtractor extractor (fx.mesh, geodesic::RingSettings());
  geodesic::KeypointRings kp;
  std::size_t i = 0;
  for (auto _ : state) {
    const int v = fx.keypoints[i++ % fx.keypoints.size()];
    extractor.compute (v, fx.normals[v], kp);
    benchmark::DoNotOptimize (kp.rings.data());
  }
}
BENCHMARK (BM_RingsOnly)->Unit (benchmark::kMillisecond);

/// Patch growth alone: fast marching on the mesh from the keypoint's star to 1.05 d_K +
/// 2 mean edges, then the faces of the accepted vertices (GeodesicRingExtractor's first
/// step, before any refinement).
void
BM_PatchGrowth (benchmark::State& state)
{
  const Fixture& fx = fixture();
  if (!fx.error.empty()) {
    state.SkipWithError (fx.error.c_str());
    return;
  }
  const geodesic::RingSettings s;
  const double radius = 1.05 * s.support_ratio * fx.mesh.boundingBoxDiagonal() +
                        2.0 * fx.mesh.meanEdgeLength();
  geodesic::PatchBuilder builder (fx.mesh);
  geodesic::FastMarching fmm;
  geodesic::RefinedPatch patch;
  std::vector<double> distance;
  std::size_t i = 0;
  double faces = 0;
  long long n = 0;
  for (auto _ : state) {
    const int v = fx.keypoints[i++ % fx.keypoints.size()];
    fmm.compute (fx.mesh, v, radius, distance);
    faces += builder.gatherVertices (
        v, fmm.acceptedVertices(), radius, patch, s.refinement_quantile);
    benchmark::DoNotOptimize (patch.faces.data());
    ++n;
  }
  if (n > 0)
    state.counters["patch_faces"] = faces / n;
}
BENCHMARK (BM_PatchGrowth)->Unit (benchmark::kMillisecond);

/// Fast marching alone on the refined patches (built outside the timed region).
void
BM_FastMarching (benchmark::State& state)
{
  const Fixture& fx = fixture();
  if (!fx.error.empty()) {
    state.SkipWithError (fx.error.c_str());
    return;
  }
  geodesic::GeodesicRingExtractor extractor (fx.mesh, geodesic::RingSettings());
  geodesic::KeypointRings kp;
  geodesic::FastMarching fmm;
  std::vector<double> distance;
  std::size_t i = 0;
  double accepted = 0;
  long long n = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const int v = fx.keypoints[i++ % fx.keypoints.size()];
    extractor.compute (v, fx.normals[v], kp);
    const geodesic::RefinedPatch& patch = extractor.lastPatch();
    const double stop =
        kp.support_radius +
        std::min (patch.max_edge_length, 2.0 * patch.reference_edge_length);
    state.ResumeTiming();
    fmm.compute (patch, patch.keypoint, stop, distance);
    benchmark::DoNotOptimize (distance.data());
    accepted += fmm.stats().accepted;
    ++n;
  }
  if (n > 0)
    state.counters["accepted"] = accepted / n;
}
BENCHMARK (BM_FastMarching)->Unit (benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();
