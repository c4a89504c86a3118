#pragma once

#include <pcl_mchmm/geodesic/observations.h>
#include <pcl_mchmm/geodesic/rings.h>
#include <pcl_mchmm/geometry/curvature.h>
#include <pcl_mchmm/hmm/circular_hmm.h>
#include <pcl_mchmm/keypoints/mesh_saliency.h>
#include <pcl_mchmm/mesh/bounding_box.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace pcl_mchmm {
namespace features {

/** \brief Every setting of the MC-HMM descriptor, one struct per stage (each documents
 * its defaults).
 *
 * The support radius d_K is shared: when `support_radius` > 0 it overrides the rings'
 * and the detector's own values (a metric length common to models and scenes, method.md
 * §0); otherwise each stage uses `support_ratio` x the mesh's bounding-box diagonal
 * (the paper's 5%; the box is `support_box`, see resolveSupportRadius()).
 */
/// Smallest support radius d_K accepted, as a fraction of the mesh's bounding-box
/// diagonal (MCHMMDescriber::setMesh).
constexpr double kMinSupportFraction = 1e-6;

struct MCHMMSettings {
  /// The module's default descriptor ("default" preset, v2): observations [si, slope,
  /// pdir, nd, dsi] with a tangent chord of 2 ring spacings, rings on a copy smoothed
  /// over 8 ring spacings, quadric-fit radius
  /// 0.2 d_K, one EM restart from one k-means++ run, EM tolerance 5e-3 nats per
  /// observation. See paper() for the paper's; the choice is explained at the
  /// definition (mchmm_describer.cpp) and measured in docs/results.md.
  MCHMMSettings();

  /// The paper's descriptor, for reproduction: observations [si, bv, sv, nd], the
  /// quadric fit over 4 mean edge lengths, one EM restart from the best of 10 k-means++
  /// runs, EM tolerance 1e-6, d_K from the axis-aligned bounding box.
  static MCHMMSettings
  paper ();

  /// The first wave's default (v1): the paper's preset without the saliency row
  /// (observations [si, bv, 0, nd]). Registration and recognition keep it, since v2 did
  /// not help there (measured in docs/results.md).
  static MCHMMSettings
  v1 ();

  /// Settings by preset name: "default", "paper" or "v1". \return false on another
  /// name.
  static bool
  fromPreset (const std::string& name, MCHMMSettings& settings);

  /// d_K in mesh units; <= 0 means support_ratio x the diagonal of the mesh's
  /// `support_box`, see resolveSupportRadius() (default 0).
  double support_radius = 0.0;
  /// d_K as a fraction of the bounding-box diagonal when support_radius <= 0 (default
  /// 0.05, the paper's).
  double support_ratio = 0.05;
  /// The box whose diagonal support_ratio refers to, and the detector's size D
  /// (default PrincipalAxes: a rotated mesh gets the same d_K and keypoints;
  /// AxisAligned is the paper's box, which TOSCA's protocol keeps). Applied by
  /// resolveSupportRadius(), which MCHMMEstimation, MeshSaliencyKeypoint and every app
  /// call, and by MCHMMDescriber::setMesh on unresolved settings (support_radius <= 0).
  mesh::BoundingBoxType support_box = mesh::BoundingBoxType::PrincipalAxes;
  geometry::CurvatureSettings curvature;
  /// Quadric-fit radius as a fraction of d_K; when > 0 it overrides
  /// curvature.radius and curvature.radius_factor (default 0.2; 0 = those apply, as in
  /// paper(), whose radius is 4 mean edge lengths). A radius tied to the support
  /// belongs to the shape, one tied to the mesh resolution does not.
  double curvature_radius_ratio = 0.0;
  /// Quadric-fit radius of the second shape index (the si2 observation row), as a
  /// fraction of d_K (default 0.15; > 0). Computed over the whole traced surface, and
  /// only when a row asks for si2: a second scale of the same curvature, so that a
  /// crease and a rounded ridge of one shape index at one scale differ at the other.
  double second_curvature_radius_ratio = 0.15;
  /// Rings and observations are computed on a Taubin-smoothed copy of the mesh (same
  /// vertices and faces; keypoints and saliency stay those of the mesh itself) whose
  /// smoothing length is this many ring spacings d_K / K: Taubin steps until sqrt(n)
  /// times the smoothed copy's mean edge length reaches it, at most 400 (default 8; 0 =
  /// none, as in paper(); mesh::TaubinSettings::target_length). Fast marching on a
  /// rough surface measures zig-zag paths, and normals and curvature from rough facets
  /// are noise.
  double smoothing_scale = 0.0;
  keypoints::SaliencySettings saliency;
  geodesic::RingSettings rings;
  geodesic::ObservationSettings observations;
  hmm::HMMTrainingSettings hmm;
  /// Compute the saliency map and keypoints in setMesh (default true). false skips the
  /// detector for callers that bring their own keypoints and do not use sv (e.g. the
  /// recognition grids); saliency() is then empty and an sv row is an error.
  bool compute_saliency = true;
  /// Seed of the per-keypoint HMM initialisation; keypoint v trains with hash(seed, v)
  /// (default 0).
  std::uint64_t seed = 0;
  /// OpenMP threads for curvature, saliency and the per-keypoint loop (default 1;
  /// results do not depend on it).
  int num_threads = 1;

  /// \brief Checks every stage's settings (rings, HMM training) and the lengths here
  /// (finite, non-negative; at most MCHMM_MAX_RINGS rings, which is what a signature
  /// stores). MCHMMDescriber::setMesh calls it; a mesh-relative check of d_K follows
  /// there. \return false with the reason in `error`.
  bool
  validate (std::string* error = nullptr) const;
};

/** \brief One keypoint's MC-HMM: the trained circular HMM and the observation
 * multisequence it was trained on (the probabilistic scores evaluate one keypoint's
 * observations under another keypoint's model). */
struct KeypointDescription {
  int vertex = -1;
  bool valid = false;
  std::string reason; ///< why the keypoint is invalid
  hmm::CircularGaussianHMM model;
  hmm::MultiSequence
      observations; ///< one D x T matrix per valid ring (rows: observations.rows)
  double log_likelihood = 0.0; ///< training log-likelihood (unnormalised, Eq. 3)
  int iterations = 0;          ///< EM iterations of the kept restart
};

/** \brief Wall-clock seconds per stage, summed over calls. */
struct DescriberTimings {
  double curvature = 0.0, saliency = 0.0, rings = 0.0, observations = 0.0, hmm = 0.0;
  double
  total () const
  {
    return curvature + saliency + rings + observations + hmm;
  }
};

/** \brief The MC-HMM pipeline on a triangle mesh, free of PCL types: saliency once
 * per mesh, then per keypoint geodesic rings -> observations -> a circular HMM trained
 * by the modified Baum-Welch. The curvature (quadric fits at 0.2 d_K, the costliest
 * per-vertex stage) is computed on demand, only at the vertices the rings cross
 * (issue #19); the values do not depend on which vertices were asked for.
 *
 * `MCHMMEstimation` (the pcl::Feature) is a thin layer over this class.
 */
class MCHMMDescriber {
public:
  using Ptr = std::shared_ptr<MCHMMDescriber>;
  using ConstPtr = std::shared_ptr<const MCHMMDescriber>;

  explicit MCHMMDescriber (const MCHMMSettings& settings = MCHMMSettings())
  : settings_ (settings)
  {}

  void
  setSettings (const MCHMMSettings& settings)
  {
    settings_ = settings;
    mesh_.reset();
  }
  const MCHMMSettings&
  getSettings () const
  {
    return settings_;
  }

  /** \brief Prepares a mesh: the smoothed copy (if any) and the saliency map and
   * keypoints; the curvature settings are checked here, its values computed on demand.
   * \return false with a message on an empty mesh or a failing stage. */
  bool
  setMesh (std::shared_ptr<const mesh::TriangleMesh> mesh,
           std::string* error = nullptr);

  /** \brief d_K actually used for the current mesh (mesh units). */
  double
  supportRadius () const
  {
    return support_radius_;
  }
  /// The surface the rings and observations are computed on: the mesh given to
  /// setMesh, or its smoothed copy when smoothing_scale > 0 (same vertex indices).
  const mesh::TriangleMesh&
  mesh () const
  {
    return *mesh_;
  }
  /// Taubin iterations used for the current mesh (0 = none).
  int
  smoothingIterations () const
  {
    return smoothing_iterations_;
  }
  /// Curvature of the surface (shape index, refined normals, principal directions),
  /// sized for every vertex but computed only where `computed` is 1: the vertices
  /// describe() and rings() needed, and those given to computeCurvatureAt().
  const geometry::CurvatureField&
  curvature () const
  {
    return curvature_;
  }
  /// The second quadric fit (second_curvature_radius_ratio), empty unless a row uses
  /// si2; computed where curvature() is.
  const geometry::CurvatureField&
  secondCurvature () const
  {
    return curvature_2_;
  }
  /** \brief Computes curvature() (and secondCurvature()) at these vertices of the
   * surface too, for callers that read them elsewhere than at ring samples (a whole
   * map: pass every vertex). \return false with `error` on an index out of range or
   * when no mesh is set. */
  bool
  computeCurvatureAt (const std::vector<int>& vertices, std::string* error = nullptr);
  /** \brief Saliency map and detected keypoints of the current mesh. */
  const keypoints::SaliencyResult&
  saliency () const
  {
    return saliency_;
  }

  /** \brief Describes the given vertices (OpenMP over keypoints; deterministic).
   * Invalid neighbourhoods give `valid = false` with a reason. \return false only when
   * no mesh is set. */
  bool
  describe (const std::vector<int>& vertices, std::vector<KeypointDescription>& out);

  /** \brief Rings of one vertex (for inspection tools; computes the curvature at the
   * vertex for its normal, so not const). */
  bool
  rings (int vertex, geodesic::KeypointRings& out);

  const DescriberTimings&
  timings () const
  {
    return timings_;
  }

private:
  MCHMMSettings settings_;
  std::shared_ptr<const mesh::TriangleMesh> mesh_;
  geometry::CurvatureSettings curvature_settings_, curvature_settings_2_;
  geometry::CurvatureField curvature_;
  geometry::CurvatureField curvature_2_;
  keypoints::SaliencyResult saliency_;
  std::vector<double> saliency_by_mean_;
  double support_radius_ = 0.0;
  int smoothing_iterations_ = 0;
  DescriberTimings timings_;
};

/** \brief The smoothed copy MCHMMDescriber describes (MCHMMSettings::smoothing_scale):
 * Taubin steps until sqrt(n) x the copy's mean edge reaches smoothing_scale x
 * support_radius / num_rings, at most 400, on `num_threads` OpenMP threads (the copy
 * does not depend on them). Also gives baselines the same surface.
 * \return false with a message on an empty mesh or bad lengths. */
bool
smoothForDescription (const mesh::TriangleMesh& mesh,
                      double smoothing_scale,
                      double support_radius,
                      int num_rings,
                      mesh::TriangleMesh& out,
                      int* iterations = nullptr,
                      std::string* error = nullptr,
                      int num_threads = 1);

/** \brief Every setting of `settings` that can change a description (keypoints,
 * curvature, smoothing, rings, observations, HMM training, seed), as (name, value)
 * pairs, enums and observation rows as numeric codes; thread counts are left out (they
 * change no result). What a descriptor cache must key on: one list, so that a new
 * setting cannot be forgotten by one cache and not another. */
std::vector<std::pair<std::string, double>>
descriptionFingerprint (const MCHMMSettings& settings);

/** \brief Fixes d_K and the detector's size D of `settings` on `mesh`, from
 * settings.support_box: support_radius <= 0 becomes support_ratio x the box's diagonal,
 * saliency.diagonal <= 0 the diagonal itself (lengths given > 0 are kept). With the
 * default principal-axes box both are invariant to rotations of the mesh, so its
 * keypoints are the same vertices; MCHMMDescriber::setMesh then uses them as given.
 * \return d_K, mesh units (0 on an empty mesh).
 */
double
resolveSupportRadius (MCHMMSettings& settings, const mesh::TriangleMesh& mesh);

/** \brief The per-keypoint seed used by MCHMMDescriber (splitmix64 of seed and vertex).
 */
std::uint64_t
keypointSeed (std::uint64_t seed, int vertex);

} // namespace features
} // namespace pcl_mchmm
