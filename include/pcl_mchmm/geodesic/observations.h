#pragma once

#include <pcl_mchmm/geodesic/rings.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl_mchmm {
namespace geodesic {

/** \brief Settings of the per-sample observations o = [si, bv, sv, nd] (method.md §5).
 */
struct ObservationSettings {
  /// Fill the sv row from VertexFields::saliency (default true). When false, or when no
  /// saliency field is given, the sv row is 0 (the ablation "without sv" keeps the
  /// 4-row layout).
  bool use_saliency = true;
  /// bv = n_i . (s - v_i) / beta_scale; when <= 0 (default 0), beta_scale = d_K of the
  /// rings (scale-free bv).
  double beta_scale = 0.0;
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
};

/** \brief out[v] = in[v] / mean(in). \return false (out = in) when the mean is not
 * finite and positive. */
bool
normalizeByMean (const std::vector<double>& in, std::vector<double>& out);

/** \brief One 4 x T matrix per VALID ring of `rings`, in ring order (same layout as
 * pcl_mchmm::hmm::Ring: column t = sample t), rows: 0. si = interpolated shape index;
 *  1. bv = n_i . (s - v_i) / beta_scale (signed height above the keypoint's tangent
 * plane; n_i = rings.normal);
 *  2. sv = interpolated (normalised) saliency;
 *  3. nd = ||n_s - n_i|| in [0, 2].
 * \return false with `error` (and `observations` empty) when the rings are invalid /
 * from another mesh, a field has the wrong size, or a value comes out NaN / infinite.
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
