#pragma once

#include <pcl_mchmm/geodesic/rings.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl_mchmm {
namespace geodesic {

/** \brief What one row of a ring's observation matrix holds.
 *
 * The paper's four (method.md §5) are invariant under a reflection of the surface, and
 * a reflected neighbourhood only reverses the ring order, which a circular HMM
 * dominated by self-transitions barely sees: so a keypoint and its left/right mirror
 * twin look alike. The `chiral` rows change sign under a reflection. They are first
 * derivatives along the clockwise ring direction tau_t (the unit chord s_{t+w} -
 * s_{t-w}, w chosen per ring so the chord spans `tangent_span` ring spacings), so a
 * reflection, which reverses the clockwise order, flips them.
 */
enum class Observation {
  Zero,               ///< "0": constant 0 (keeps the 4-row layout in ablations)
  ShapeIndex,         ///< "si": interpolated shape index, [-1, 1]
  Height,             ///< "bv": n_i . (s - v_i) / beta_scale
  Saliency,           ///< "sv": interpolated (normalised) saliency
  NormalDisplacement, ///< "nd": ||n_s - n_i||, [0, 2]
  Slope,              ///< "slope": n_i . tau_t, [-1, 1] (chiral): the ring climbing or
                      ///< falling along the clockwise direction
  RadialSlope,        ///< "rslope": u_t . tau_t, [-1, 1] (chiral), u_t the unit
                      ///< tangent-plane direction from v_i to s: the ring moving away
                      ///< from or towards the keypoint
  ShapeIndexSlope,    ///< "dsi": d si / ds x d_K / K (chiral): the shape-index change
                      ///< per ring spacing along the clockwise direction
  RingRadius,         ///< "rho": d_r / d_K, constant along a ring: lets the states tell
                      ///< inner from outer rings (the rings are otherwise i.i.d.)
  PrincipalAngle,     ///< "pdir": sin 2 theta, theta the angle from the k1 principal
                      ///< direction to tau_t about the sample normal (chiral; 0 where
                      ///< the direction is undefined; needs VertexFields::directions)
  EuclideanRatio,     ///< "er": |s - v_i| / d_r, (0, 1]: how much the surface folds
                      ///< between the keypoint and the sample (1 on a plane; a position
                      ///< feature, so it integrates instead of differentiating)
  Elevation,          ///< "el": n_i . (s - v_i) / d_r, [-1, 1]: bv per ring radius, the
                      ///< sine of the sample's elevation over the tangent plane (every
                      ///< ring weighs alike, where bv's outer rings dominate)
  PrincipalAngleCos,  ///< "pcos": cos 2 theta, theta as in pdir: whether the ring runs
                      ///< along (+1) or across (-1) the k1 direction. Not chiral (a
                      ///< reflection leaves it unchanged), but it completes pdir: sin
                      ///< 2 theta alone cannot tell theta from 90 deg - theta (0 where
                      ///< the direction is undefined; needs VertexFields::directions)
  ShapeIndexCoarse,   ///< "si2": the shape index of a second quadric fit
                      ///< (VertexFields::shape_index_2, MCHMMSettings::
                      ///< second_curvature_radius_ratio), [-1, 1]: the same
                      ///< curvature seen at another scale
  RingLengthRatio     ///< "lr": ring length / (2 pi d_r x angular coverage), constant
                      ///< along a ring: 1 on a plane, < 1 where the disc holds positive
                      ///< Gaussian curvature, > 1 on a saddle (intrinsic, so a pose's
                      ///< near-isometric bending leaves it, and it integrates)
};

/** \brief Short name of an observation ("si", "bv", "sv", "nd", "slope", "rslope",
 * "dsi", "rho", "pdir", "er", "el", "pcos", "si2", "lr", "0"). */
std::string
toString (Observation observation);

/** \brief Every short name, comma-separated, for help texts and error messages. */
std::string
observationNames ();

/** \brief Parses one short name (see toString). \return false on an unknown name. */
bool
parseObservation (const std::string& name, Observation& observation);

/** \brief Parses a comma-separated list of short names, e.g. "si,bv,slope,nd".
 * \return false (with `error`) on an empty list or an unknown name. */
bool
parseObservationList (const std::string& text,
                      std::vector<Observation>& rows,
                      std::string* error = nullptr);

/** \brief The comma-separated short names of `rows`. */
std::string
toString (const std::vector<Observation>& rows);

/** \brief One number that identifies a row list (digit k, base 16, = row k + 1), for
 * cache keys. */
double
observationRowsCode (const std::vector<Observation>& rows);

/** \brief Settings of the per-sample observations (method.md §5).
 */
struct ObservationSettings {
  /// One matrix row per entry, in this order (default the paper's [si, bv, sv, nd]).
  std::vector<Observation> rows = {Observation::ShapeIndex,
                                   Observation::Height,
                                   Observation::Saliency,
                                   Observation::NormalDisplacement};
  /// bv = n_i . (s - v_i) / beta_scale; when <= 0 (default 0), beta_scale = d_K of the
  /// rings (scale-free bv).
  double beta_scale = 0.0;
  /// Length of the chord that defines the ring tangent tau_t of the chiral rows, in
  /// ring spacings d_K / K (default 1; unitless, > 0; MCHMMSettings' default
  /// descriptor uses 2, which smooths dsi). Each ring uses the half-width w
  /// >= 1 samples whose chord is closest to it, so inner rings (few units long) do not
  /// differentiate over a few hundredths of a ring spacing, where a noisy surface's
  /// facets dominate.
  double tangent_span = 1.0;

  /// True when a row holds the saliency (the describer must then compute it).
  bool
  usesSaliency () const;
  /// True when a row holds the second-scale shape index (si2).
  bool
  usesCoarseShapeIndex () const;
};

/** \brief Per-vertex fields of the ORIGINAL mesh, interpolated barycentrically at the
 * ring samples. Each non-null field must have mesh.numVertices() entries.
 *
 * - shape_index: Koenderink shape index in [-1, 1]; null => the si row is 0.
 * - normals: unit vertex normals used for n_s = normalize(sum_k lambda_k n_k); null =>
 * mesh.vertexNormals().
 * - saliency: the detector saliency ALREADY NORMALISED by the caller (method.md §5
 * default: S / mean_V(S), see normalizeByMean()); null => the sv row is 0.
 * Normalisation is left to the caller because the mean is a per-mesh quantity
 * (computing it per keypoint would cost O(V)) and scenes may want another choice.
 */
struct VertexFields {
  const std::vector<double>* shape_index = nullptr;
  const std::vector<Eigen::Vector3d>* normals = nullptr;
  const std::vector<double>* saliency = nullptr;
  /// Unit k1 principal directions (zero = undefined); null => the pdir and pcos rows
  /// are 0.
  const std::vector<Eigen::Vector3d>* directions = nullptr;
  /// Shape index of a second quadric fit, at another radius; null => the si2 row is
  /// 0.
  const std::vector<double>* shape_index_2 = nullptr;
};

/** \brief out[v] = in[v] / mean(in). \return false (out = in) when the mean is not
 * finite and positive. */
bool
normalizeByMean (const std::vector<double>& in, std::vector<double>& out);

/** \brief One D x T matrix per VALID ring of `rings` (D = settings.rows.size()), in
 * ring order (same layout as pcl_mchmm::hmm::Ring: column t = sample t); row k holds
 * settings.rows[k] (see Observation; n_i = rings.normal). A field the rows need but
 * `fields` lacks gives zeros (shape index, saliency) or the mesh normals.
 * \return false with `error` (and `observations` empty) when the rings are invalid /
 * from another mesh, a field has the wrong size, the row list is empty, or a value
 * comes out NaN / infinite.
 */
bool
computeObservations (const mesh::TriangleMesh& mesh,
                     const KeypointRings& rings,
                     const VertexFields& fields,
                     const ObservationSettings& settings,
                     std::vector<Eigen::MatrixXd>& observations,
                     std::string* error = nullptr);

} // namespace geodesic
} // namespace pcl_mchmm
