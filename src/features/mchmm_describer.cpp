#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/features/mchmm_signature.h>
#include <pcl_mchmm/mesh/smoothing.h>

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

/// Cap of the Taubin iterations of the smoothed copy (MCHMMSettings::smoothing_scale).
constexpr int kMaxSmoothingIterations = 400;

bool
fail (std::string* error, const std::string& message)
{
  if (error != nullptr)
    *error = message;
  return false;
}

} // namespace

// The v2 default, chosen with scripts/run_ablation.sh on TOSCA (4 classes, clean) and
// the david0 noise experiment together, then checked on 7 held-out models
// (scripts/run_heldout.sh); docs/results.md has the tables. Against the paper's set:
//  - [si, slope, pdir, nd]: the two chiral rows (the ring's climb along the clockwise
//    direction, and the angle between the principal direction and the ring) tell a
//    keypoint from its mirror twin; bv (height over the tangent plane) goes, since it
//    follows the pose of the neighbourhood. [si, slope, rslope, nd] was the first
//    choice; pdir in place of rslope was better on clean TOSCA (0.719 vs 0.709), under
//    noise (0.828 vs 0.816) and on all three held-out noise levels;
//  - a fifth row, dsi (d si / ds along the ring, also chiral), with the tangent chord
//    of 2 ring spacings: clean TOSCA mean P@1 over four seeds 0.765 against 0.741
//    (P@15 0.981 / 0.980), noise 0.840 against 0.836, the held-out models 0.990 /
//    0.823 / 0.542 against 0.984 / 0.827 / 0.551. Every other fifth row measured (er,
//    el, bv, pcos, rho, si2, rslope) lost on clean TOSCA, and dsi in place of a row
//    gained less (0.752 at most); a chord of 2 spacings alone lost (0.731);
//  - rings and observations on a Taubin-smoothed copy, smoothing length 8 ring
//    spacings: under noise fast marching measures zig-zag paths and the shape index
//    is noise;
//  - the quadric-fit radius 0.2 d_K, a length of the shape rather than of the sampling.
//    With the fifth session's rings, 0.2 d_K and smoothing 8 against 0.3 d_K and 6:
//    clean TOSCA mean P@1 over four seeds 0.742 against 0.716, noise 0.836 against
//    0.832, the held-out models 0.984 / 0.829 / 0.551 against 0.974 / 0.822 / 0.484
//    (s = 0.1 / 0.5 / 1.0). 0.2 d_K with smoothing 6 lost under noise (0.777), 10
//    smoothing lengths lost on clean TOSCA (0.735);
//  - the RingSettings defaults: the point-source march on patches with graded
//    refinement, 2.6x faster than the first wave's rings (kept by paper() below) for
//    the same ranking (docs/results.md, "Fourth session").
MCHMMSettings::MCHMMSettings()
{
  curvature.radius_factor = 4.0; // used only when curvature_radius_ratio is 0
  curvature_radius_ratio = 0.2;
  smoothing_scale = 8.0;
  hmm.restarts = 1;
  // One k-means++ run and a gain of 5e-3 nats per observation: the TOSCA ranking stays
  // within 0.005 of 10 runs at 1e-6 (clean mean P@1 / P@15 0.718 / 0.977 against 0.719
  // / 0.977; noise 0.824 / 0.996 against 0.828; held-out models in docs/results.md),
  // for a fraction of the training time (#19): 1e-4 took 23 EM iterations per keypoint
  // on david0, 1e-3 12.7. A looser stop does not lose on TOSCA (1e-2: 0.717 clean,
  // 0.844 noise) but loses ~0.01 on the held-out models at the highest noise.
  hmm.kmeans_restarts = 1;
  hmm.tolerance = 5e-3;
  observations.rows = {geodesic::Observation::ShapeIndex,
                       geodesic::Observation::Slope,
                       geodesic::Observation::PrincipalAngle,
                       geodesic::Observation::NormalDisplacement,
                       geodesic::Observation::ShapeIndexSlope};
  observations.tangent_span = 2.0;
}

MCHMMSettings
MCHMMSettings::paper()
{
  MCHMMSettings s;
  s.observations.rows = {geodesic::Observation::ShapeIndex,
                         geodesic::Observation::Height,
                         geodesic::Observation::Saliency,
                         geodesic::Observation::NormalDisplacement};
  // The first wave's chord (used only when --observations adds a chiral row to this
  // preset, as the ablation rows of docs/results.md do).
  s.observations.tangent_span = 1.0;
  s.curvature.radius_factor = 4.0;
  s.curvature_radius_ratio = 0.0;
  s.smoothing_scale = 0.0;
  s.hmm.restarts = 1;
  s.hmm.kmeans_restarts = 10;
  s.hmm.tolerance = 1e-6;
  // The first wave's rings: the plane-wave march on patches refined 1->4 to half a
  // ring spacing, level sets by linear interpolation.
  s.rings.refinement = geodesic::PatchRefinement::Uniform;
  s.rings.refinement_target = 0.5;
  s.rings.point_source_update = false;
  s.rings.circular_contours = false;
  s.rings.euclidean_patch = false;
  // The paper's d_K: 5% of the axis-aligned bounding-box diagonal.
  s.support_box = mesh::BoundingBoxType::AxisAligned;
  s.saliency.diagonal_box = mesh::BoundingBoxType::AxisAligned;
  return s;
}

MCHMMSettings
MCHMMSettings::v1()
{
  MCHMMSettings s = paper();
  s.observations.rows[2] = geodesic::Observation::Zero;
  return s;
}

bool
MCHMMSettings::fromPreset (const std::string& name, MCHMMSettings& settings)
{
  if (name == "default")
    settings = MCHMMSettings();
  else if (name == "paper")
    settings = paper();
  else if (name == "v1")
    settings = v1();
  else
    return false;
  return true;
}

bool
smoothForDescription (const mesh::TriangleMesh& mesh,
                      double smoothing_scale,
                      double support_radius,
                      int num_rings,
                      mesh::TriangleMesh& out,
                      int* iterations,
                      std::string* error,
                      int num_threads)
{
  mesh::TaubinSettings taubin;
  taubin.iterations = kMaxSmoothingIterations;
  taubin.target_length = smoothing_scale * support_radius / std::max (1, num_rings);
  taubin.num_threads = num_threads;
  return mesh::smoothTaubin (mesh, taubin, out, error, iterations);
}

std::vector<std::pair<std::string, double>>
descriptionFingerprint (const MCHMMSettings& s)
{
  const auto flag = [] (bool b) { return b ? 1.0 : 0.0; };
  std::vector<std::pair<std::string, double>> out = {
      {"support_radius", s.support_radius},
      {"support_ratio", s.support_ratio},
      {"support_box", static_cast<double> (s.support_box)},
      {"curvature_method", static_cast<double> (s.curvature.method)},
      {"curvature_radius_factor", s.curvature.radius_factor},
      {"curvature_radius", s.curvature.radius},
      {"curvature_min_neighbors", static_cast<double> (s.curvature.min_neighbors)},
      {"curvature_refine_normals", flag (s.curvature.refine_normals)},
      {"curvature_smooth_initial_normal", flag (s.curvature.smooth_initial_normal)},
      {"curvature_fit_offset", flag (s.curvature.fit_offset)},
      {"curvature_planar_guard", s.curvature.planar_guard},
      {"curvature_radius_ratio", s.curvature_radius_ratio},
      {"second_curvature_radius_ratio", s.second_curvature_radius_ratio},
      {"smoothing_scale", s.smoothing_scale},
      {"compute_saliency", flag (s.compute_saliency)},
      {"saliency_diagonal", s.saliency.diagonal},
      {"saliency_diagonal_box", static_cast<double> (s.saliency.diagonal_box)},
      {"saliency_break_rounding_ties", flag (s.saliency.break_rounding_ties)},
      {"saliency_eps_ratio", s.saliency.eps_ratio},
      {"saliency_eps_resolution", s.saliency.eps_resolution},
      {"saliency_support_radius", s.saliency.support_radius},
      {"saliency_support_ratio", s.saliency.support_ratio},
      {"saliency_nms_radius_ratio", s.saliency.nms_radius_ratio},
      {"saliency_threshold", s.saliency.threshold},
      {"saliency_max_keypoints", static_cast<double> (s.saliency.max_keypoints)},
      {"saliency_coverage_density", s.saliency.coverage_density},
      {"saliency_border_margin_ratio", s.saliency.border_margin_ratio},
      {"saliency_area_weighted", flag (s.saliency.area_weighted)},
      {"saliency_cluster_spacing_ratio", s.saliency.cluster_spacing_ratio},
      {"saliency_min_peak_strength", s.saliency.min_peak_strength},
      {"rings", static_cast<double> (s.rings.num_rings)},
      {"ring_samples", static_cast<double> (s.rings.samples_per_ring)},
      {"ring_support_radius", s.rings.support_radius},
      {"ring_support_ratio", s.rings.support_ratio},
      {"ring_euclidean_patch", flag (s.rings.euclidean_patch)},
      {"ring_refinement", static_cast<double> (s.rings.refinement)},
      {"ring_refinement_target", s.rings.refinement_target},
      {"ring_refinement_grading", s.rings.refinement_grading},
      {"ring_refinement_quantile", s.rings.refinement_quantile},
      {"ring_max_refinement_levels",
       static_cast<double> (s.rings.max_refinement_levels)},
      {"ring_max_patch_faces", static_cast<double> (s.rings.max_patch_faces)},
      {"ring_min_coverage", s.rings.min_coverage},
      {"ring_min_valid_rings", static_cast<double> (s.rings.min_valid_rings)},
      {"ring_min_component_fraction", s.rings.min_component_fraction},
      {"ring_unfold_obtuse", flag (s.rings.unfold_obtuse)},
      {"ring_point_source", flag (s.rings.point_source_update)},
      {"ring_circular_contours", flag (s.rings.circular_contours)},
      {"observation_rows", geodesic::observationRowsCode (s.observations.rows)},
      {"beta_scale", s.observations.beta_scale},
      {"tangent_span", s.observations.tangent_span},
      {"hmm_states", static_cast<double> (s.hmm.num_states)},
      {"hmm_max_iterations", static_cast<double> (s.hmm.max_iterations)},
      {"hmm_min_iterations", static_cast<double> (s.hmm.min_iterations)},
      {"hmm_tolerance", s.hmm.tolerance},
      {"hmm_restarts", static_cast<double> (s.hmm.restarts)},
      {"hmm_kmeans_restarts", static_cast<double> (s.hmm.kmeans_restarts)},
      {"hmm_kmeans_max_iterations", static_cast<double> (s.hmm.kmeans_max_iterations)},
      {"hmm_transition_pseudo_count", s.hmm.transition_pseudo_count},
      {"hmm_transition_floor", s.hmm.transition_floor},
      {"hmm_variance_floor", s.hmm.variance_floor_ratio},
      {"hmm_variance_floor_absolute", s.hmm.variance_floor_absolute},
      {"hmm_empty_state_fraction", s.hmm.empty_state_fraction},
      // Split in two exact halves: a double holds 53 bits, a seed 64.
      {"seed_high", static_cast<double> (s.seed >> 32)},
      {"seed_low", static_cast<double> (s.seed & 0xffffffffULL)}};
  for (std::size_t k = 0; k < s.saliency.scales.size(); ++k)
    out.emplace_back ("saliency_scale_" + std::to_string (k), s.saliency.scales[k]);
  return out;
}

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
MCHMMSettings::validate (std::string* error) const
{
  std::string why;
  const auto finite_nonneg = [] (double v) { return std::isfinite (v) && v >= 0.0; };
  if (!finite_nonneg (support_radius) ||
      !(std::isfinite (support_ratio) && support_ratio > 0.0))
    why = "support_radius must be finite and >= 0, support_ratio finite and > 0";
  else if (!finite_nonneg (smoothing_scale) || !finite_nonneg (curvature_radius_ratio))
    why = "smoothing_scale and curvature_radius_ratio must be finite and >= 0";
  else if (!(std::isfinite (second_curvature_radius_ratio) &&
             second_curvature_radius_ratio > 0.0))
    why = "second_curvature_radius_ratio must be finite and > 0";
  else if (rings.num_rings > MCHMM_MAX_RINGS)
    why = "at most " + std::to_string (MCHMM_MAX_RINGS) + " rings fit in a signature";
  else if (rings.validate (&why) && hmm.validate (&why))
    return true;
  return fail (error, "MCHMMSettings: " + why);
}

bool
MCHMMDescriber::setMesh (std::shared_ptr<const mesh::TriangleMesh> mesh,
                         std::string* error)
{
  mesh_.reset();
  timings_ = DescriberTimings();
  if (!mesh || mesh->empty())
    return fail (error, "MCHMMDescriber::setMesh: the mesh is empty");
  std::string bad;
  if (!settings_.validate (&bad))
    return fail (error, "MCHMMDescriber::setMesh: " + bad);
  // The same box as resolveSupportRadius (principal axes by default), so that an
  // unresolved d_K does not depend on how the mesh is turned either.
  const double diagonal = mesh::boundingBoxDiagonal (*mesh, settings_.support_box);
  support_radius_ = settings_.support_radius > 0.0 ? settings_.support_radius
                                                   : settings_.support_ratio * diagonal;
  // Below a millionth of the mesh no ring holds a sample: every keypoint would come
  // out invalid (all-NaN signatures) instead of one clear error.
  if (!(support_radius_ >= kMinSupportFraction * diagonal) ||
      !std::isfinite (support_radius_))
    return fail (error,
                 "MCHMMDescriber::setMesh: the support radius " +
                     std::to_string (support_radius_) +
                     " is not finite or below 1e-6 of the mesh's box diagonal "
                     "(degenerate mesh or a wrong unit?)");

  auto start = std::chrono::steady_clock::now();
  std::string why;
  // The surface the rings are traced on: the mesh itself or its smoothed copy.
  std::shared_ptr<const mesh::TriangleMesh> surface = mesh;
  smoothing_iterations_ = 0;
  if (!(settings_.smoothing_scale >= 0.0) || !std::isfinite (settings_.smoothing_scale))
    return fail (error, "MCHMMDescriber::setMesh: smoothing_scale must be >= 0");
  if (settings_.smoothing_scale > 0.0) {
    auto smoothed = std::make_shared<mesh::TriangleMesh>();
    if (!smoothForDescription (*mesh,
                               settings_.smoothing_scale,
                               support_radius_,
                               settings_.rings.num_rings,
                               *smoothed,
                               &smoothing_iterations_,
                               &why,
                               settings_.num_threads))
      return fail (error, "MCHMMDescriber::setMesh: " + why);
    surface = std::move (smoothed);
  }
  curvature_settings_ = settings_.curvature;
  curvature_settings_.num_threads = settings_.num_threads;
  if (settings_.curvature_radius_ratio > 0.0)
    curvature_settings_.radius = settings_.curvature_radius_ratio * support_radius_;
  else if (!(settings_.curvature_radius_ratio >= 0.0))
    return fail (error, "MCHMMDescriber::setMesh: curvature_radius_ratio must be >= 0");
  curvature_settings_2_ = curvature_settings_;
  curvature_settings_2_.radius =
      settings_.second_curvature_radius_ratio * support_radius_;
  // No vertex yet: this checks the settings and sizes the fields, which describe()
  // fills where its rings need them.
  curvature_ = geometry::CurvatureField();
  curvature_2_ = geometry::CurvatureField();
  if (!geometry::computeCurvatureAt (
          *surface, curvature_settings_, {}, curvature_, &why))
    return fail (error, "MCHMMDescriber::setMesh: curvature: " + why);
  if (settings_.observations.usesCoarseShapeIndex() &&
      !geometry::computeCurvatureAt (
          *surface, curvature_settings_2_, {}, curvature_2_, &why))
    return fail (error, "MCHMMDescriber::setMesh: second curvature: " + why);
  timings_.curvature += seconds (start);

  saliency_ = keypoints::SaliencyResult();
  saliency_by_mean_.assign (mesh->numVertices(), 0.0);
  if (!settings_.compute_saliency) {
    if (settings_.observations.usesSaliency())
      return fail (error,
                   "MCHMMDescriber::setMesh: an sv observation row needs "
                   "compute_saliency");
    mesh_ = std::move (surface);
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
  mesh_ = std::move (surface);
  return true;
}

bool
MCHMMDescriber::computeCurvatureAt (const std::vector<int>& vertices,
                                    std::string* error)
{
  if (!mesh_)
    return fail (error, "MCHMMDescriber::computeCurvatureAt: no mesh is set");
  const auto start = std::chrono::steady_clock::now();
  std::string why;
  const bool ok = geometry::computeCurvatureAt (
                      *mesh_, curvature_settings_, vertices, curvature_, &why) &&
                  (!settings_.observations.usesCoarseShapeIndex() ||
                   geometry::computeCurvatureAt (
                       *mesh_, curvature_settings_2_, vertices, curvature_2_, &why));
  timings_.curvature += seconds (start);
  return ok || fail (error, "MCHMMDescriber::computeCurvatureAt: " + why);
}

bool
MCHMMDescriber::rings (int vertex, geodesic::KeypointRings& out)
{
  out = geodesic::KeypointRings();
  if (!mesh_)
    return false;
  if (vertex < 0 || vertex >= mesh_->numVertices()) {
    out.reason = "vertex out of range";
    return false;
  }
  if (!computeCurvatureAt ({vertex}, &out.reason))
    return false;
  geodesic::RingSettings ring_settings = settings_.rings;
  ring_settings.support_radius = support_radius_;
  geodesic::GeodesicRingExtractor extractor (*mesh_, ring_settings);
  return extractor.compute (vertex, curvature_.normals[vertex], out);
}

bool
MCHMMDescriber::describe (const std::vector<int>& vertices,
                          std::vector<KeypointDescription>& out)
{
  out.assign (vertices.size(), KeypointDescription());
  if (!mesh_)
    return false;
  const int nv = mesh_->numVertices();
  const int n = static_cast<int> (vertices.size());
  std::vector<int> in_range;
  for (int i = 0; i < n; ++i) {
    out[i].vertex = vertices[i];
    if (vertices[i] < 0 || vertices[i] >= nv)
      out[i].reason = "vertex index out of range";
    else
      in_range.push_back (vertices[i]);
  }
  // The keypoint normals orient the rings: the curvature at the keypoints first.
  if (!computeCurvatureAt (in_range))
    return false;
  geodesic::RingSettings ring_settings = settings_.rings;
  ring_settings.support_radius = support_radius_;
  geodesic::VertexFields fields;
  fields.shape_index = &curvature_.shape_index;
  fields.normals = &curvature_.normals;
  fields.directions = &curvature_.directions;
  if (settings_.observations.usesCoarseShapeIndex())
    fields.shape_index_2 = &curvature_2_.shape_index;
  fields.saliency =
      settings_.observations.usesSaliency() ? &saliency_by_mean_ : nullptr;

  const int threads = std::max (1, settings_.num_threads);
  std::vector<DescriberTimings> per_thread (threads);
  // Keypoints go in chunks: the rings of a chunk, then the curvature at the corners of
  // the faces they cross (all the observations read), then observations and HMMs. A
  // chunk bounds the rings held at once (~150 kB per keypoint at K = 15, T = 150).
  constexpr int kChunk = 256;
  std::vector<geodesic::KeypointRings> chunk_rings;
  std::vector<std::uint8_t> needed (nv, 0);
  for (int begin = 0; begin < n; begin += kChunk) {
    const int end = std::min (n, begin + kChunk);
    chunk_rings.assign (end - begin, geodesic::KeypointRings());
#pragma omp parallel num_threads(threads)
    {
      int tid = 0;
#ifdef _OPENMP
      tid = omp_get_thread_num();
#endif
      geodesic::GeodesicRingExtractor extractor (*mesh_, ring_settings);
      // Dynamic scheduling balances uneven patches; every keypoint's result depends
      // only on its own seed and data, so the schedule does not change the output.
#pragma omp for schedule(dynamic, 1)
      for (int i = begin; i < end; ++i) {
        KeypointDescription& d = out[i];
        if (!d.reason.empty())
          continue;
        geodesic::KeypointRings& rings = chunk_rings[i - begin];
        const auto start = std::chrono::steady_clock::now();
        if (!extractor.compute (d.vertex, curvature_.normals[d.vertex], rings) ||
            !rings.valid)
          d.reason = rings.reason.empty() ? "too few valid rings" : rings.reason;
        per_thread[tid].rings += seconds (start);
      }
    }
    std::vector<int> corners;
    for (int i = begin; i < end; ++i)
      if (out[i].reason.empty())
        for (const auto& ring : chunk_rings[i - begin].rings)
          for (const auto& sample : ring.samples)
            if (sample.face >= 0 && sample.face < mesh_->numFaces())
              for (int k = 0; k < 3; ++k) {
                const int v = mesh_->face (sample.face)[k];
                if (!needed[v]) {
                  needed[v] = 1;
                  corners.push_back (v);
                }
              }
    if (!computeCurvatureAt (corners))
      return false;
#pragma omp parallel num_threads(threads)
    {
      int tid = 0;
#ifdef _OPENMP
      tid = omp_get_thread_num();
#endif
      DescriberTimings& t = per_thread[tid];
#pragma omp for schedule(dynamic, 1)
      for (int i = begin; i < end; ++i) {
        KeypointDescription& d = out[i];
        if (!d.reason.empty())
          continue;
        auto start = std::chrono::steady_clock::now();
        std::string why;
        if (!geodesic::computeObservations (*mesh_,
                                            chunk_rings[i - begin],
                                            fields,
                                            settings_.observations,
                                            d.observations,
                                            &why)) {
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
