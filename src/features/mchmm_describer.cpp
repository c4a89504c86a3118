#include <pcl_mchmm/features/mchmm_describer.h>

#include <chrono>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_mchmm {
namespace features {

namespace {

double
seconds (std::chrono::steady_clock::time_point since)
{
  return std::chrono::duration<double> (std::chrono::steady_clock::now() - since)
      .count();
}

bool
fail (std::string* error, const std::string& message)
{
  if (error != nullptr)
    *error = message;
  return false;
}

} // namespace

std::uint64_t
keypointSeed (std::uint64_t seed, int vertex)
{
  std::uint64_t z =
      seed + 0x9e3779b97f4a7c15ULL * (static_cast<std::uint64_t> (vertex) + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

bool
MCHMMDescriber::setMesh (std::shared_ptr<const mesh::TriangleMesh> mesh,
                         std::string* error)
{
  mesh_.reset();
  timings_ = DescriberTimings();
  if (!mesh || mesh->empty())
    return fail (error, "MCHMMDescriber::setMesh: the mesh is empty");
  support_radius_ = settings_.support_radius > 0.0
                        ? settings_.support_radius
                        : settings_.support_ratio * mesh->boundingBoxDiagonal();
  if (!(support_radius_ > 0.0) || !std::isfinite (support_radius_))
    return fail (error,
                 "MCHMMDescriber::setMesh: the support radius is not positive "
                 "(degenerate mesh?)");

  auto start = std::chrono::steady_clock::now();
  geometry::CurvatureSettings curvature_settings = settings_.curvature;
  curvature_settings.num_threads = settings_.num_threads;
  std::string why;
  if (!geometry::computeCurvature (*mesh, curvature_settings, curvature_, &why))
    return fail (error, "MCHMMDescriber::setMesh: curvature: " + why);
  timings_.curvature += seconds (start);

  saliency_ = keypoints::SaliencyResult();
  saliency_by_mean_.assign (mesh->numVertices(), 0.0);
  if (!settings_.compute_saliency) {
    if (settings_.observations.use_saliency)
      return fail (error,
                   "MCHMMDescriber::setMesh: observations.use_saliency needs "
                   "compute_saliency");
    mesh_ = std::move (mesh);
    return true;
  }
  start = std::chrono::steady_clock::now();
  keypoints::SaliencySettings saliency_settings = settings_.saliency;
  saliency_settings.support_radius = support_radius_;
  saliency_settings.num_threads = settings_.num_threads;
  keypoints::MeshSaliencyDetector detector;
  detector.setSettings (saliency_settings);
  if (!detector.compute (*mesh, saliency_, &why))
    return fail (error, "MCHMMDescriber::setMesh: saliency: " + why);
  // sv = S / mean(S): the per-mesh maximum differs between a full model and a cluttered
  // scene, the mean is steadier (method.md §5).
  if (!geodesic::normalizeByMean (saliency_.saliency, saliency_by_mean_))
    saliency_by_mean_.assign (mesh->numVertices(), 0.0);
  timings_.saliency += seconds (start);
  mesh_ = std::move (mesh);
  return true;
}

bool
MCHMMDescriber::rings (int vertex, geodesic::KeypointRings& out) const
{
  if (!mesh_)
    return false;
  geodesic::RingSettings ring_settings = settings_.rings;
  ring_settings.support_radius = support_radius_;
  geodesic::GeodesicRingExtractor extractor (*mesh_, ring_settings);
  if (vertex < 0 || vertex >= mesh_->numVertices()) {
    out = geodesic::KeypointRings();
    out.reason = "vertex out of range";
    return false;
  }
  return extractor.compute (vertex, curvature_.normals[vertex], out);
}

bool
MCHMMDescriber::describe (const std::vector<int>& vertices,
                          std::vector<KeypointDescription>& out)
{
  out.assign (vertices.size(), KeypointDescription());
  if (!mesh_)
    return false;
  geodesic::RingSettings ring_settings = settings_.rings;
  ring_settings.support_radius = support_radius_;
  geodesic::VertexFields fields;
  fields.shape_index = &curvature_.shape_index;
  fields.normals = &curvature_.normals;
  fields.saliency = settings_.observations.use_saliency ? &saliency_by_mean_ : nullptr;

  const int n = static_cast<int> (vertices.size());
  const int threads = std::max (1, settings_.num_threads);
  std::vector<DescriberTimings> per_thread (threads);
#pragma omp parallel num_threads(threads)
  {
    int tid = 0;
#ifdef _OPENMP
    tid = omp_get_thread_num();
#endif
    geodesic::GeodesicRingExtractor extractor (*mesh_, ring_settings);
    geodesic::KeypointRings rings;
    DescriberTimings& t = per_thread[tid];
    // Dynamic scheduling balances uneven patches; every keypoint's result depends only
    // on its own seed and data, so the schedule does not change the output.
#pragma omp for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i) {
      KeypointDescription& d = out[i];
      d.vertex = vertices[i];
      if (d.vertex < 0 || d.vertex >= mesh_->numVertices()) {
        d.reason = "vertex index out of range";
        continue;
      }
      auto start = std::chrono::steady_clock::now();
      if (!extractor.compute (d.vertex, curvature_.normals[d.vertex], rings) ||
          !rings.valid) {
        d.reason = rings.reason.empty() ? "too few valid rings" : rings.reason;
        t.rings += seconds (start);
        continue;
      }
      t.rings += seconds (start);
      start = std::chrono::steady_clock::now();
      std::string why;
      if (!geodesic::computeObservations (
              *mesh_, rings, fields, settings_.observations, d.observations, &why)) {
        d.reason = "observations: " + why;
        t.observations += seconds (start);
        continue;
      }
      t.observations += seconds (start);
      start = std::chrono::steady_clock::now();
      hmm::HMMTrainingSettings hmm_settings = settings_.hmm;
      hmm_settings.seed = keypointSeed (settings_.seed, d.vertex);
      hmm::FitReport report;
      if (!hmm::fitCircularHMM (d.observations, hmm_settings, d.model, &report)) {
        d.reason = "HMM training: " + report.message;
        d.observations.clear();
      }
      else {
        d.valid = true;
        d.log_likelihood = report.log_likelihood;
        d.iterations = report.iterations;
      }
      t.hmm += seconds (start);
    }
  }
  // Stage times are summed over threads (CPU seconds per stage).
  for (const auto& t : per_thread) {
    timings_.rings += t.rings;
    timings_.observations += t.observations;
    timings_.hmm += t.hmm;
  }
  return true;
}

} // namespace features
} // namespace pcl_mchmm
