#pragma once

#include <pcl_mchmm/features/baseline_signatures.h>
#include <pcl_mchmm/features/geodesic_patch_field.h>
#include <pcl_mchmm/geodesic/rings.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace features {

/** \brief Settings of the Exponential Map Descriptor (method.md §8.2; Novatnack &
 * Nishino 2008 as reconstructed there, numeric choices ours). */
struct ExponentialMapSettings {
  /// d_K in mesh units; <= 0 means support_ratio x bounding-box diagonal (default 0).
  double support_radius = 0.0;
  /// d_K as a fraction of the bounding-box diagonal when support_radius <= 0 (default
  /// 0.05, the paper's).
  double support_ratio = 0.05;
  /// true (default): geodesic polar coordinates by the discrete exponential map
  /// (Schmidt, Grimm, Wyvill 2006); false: the cheap fallback, (x - p) projected on the
  /// tangent plane.
  bool use_exponential_map = true;
  /// Rescale each embedded point u(x) to length d_geo(x) (default true: the radius
  /// comes from the fast marching field, the exponential map only supplies the angle).
  bool rescale_to_geodesic = true;
  /// Bins of the dominant-orientation histogram over [0, 2 pi) (default 36).
  int orientation_bins = 36;
  /// A second descriptor is kept for the second-highest histogram peak when it exceeds
  /// this fraction of the highest (default 0.8; > 1 keeps one orientation only).
  double second_peak_ratio = 0.8;
  /// Two descriptors are compared only when the cells valid in both are at least this
  /// fraction of the grid cells inside the disc |u| <= d_K (default 0.5).
  double min_overlap = 0.5;
  /// Rings settings that fix the refined patch and its fast-marching field (the MC-HMM
  /// ones by default; support_radius / support_ratio above override theirs).
  geodesic::RingSettings rings;
  /// OpenMP threads over keypoints (default 1; the output does not depend on it).
  int num_threads = 1;
};

/** \brief One keypoint's EMD: `orientations` (1 or 2) grids of EMD_GRID x EMD_GRID
 * cells x 3 floats (rotated normal), row-major, NaN in invalid cells; laid out like
 * ExponentialMapSignature::descriptor. */
struct ExponentialMapDescription {
  int vertex = -1;
  bool valid = false;
  std::string reason;
  int orientations = 0;
  std::vector<double>
      angles; ///< dominant orientation(s) in the keypoint's ring frame (radians)
  std::vector<float> grid; ///< orientations * EMD_CELLS * 3 floats
};

/** \brief Exponential map descriptors on a triangle mesh (Eigen only).
 *
 * Per keypoint p (frame e1, e2, n_p of the rings; n_p the mesh vertex normal), on the
 * refined geodesic patch (the MC-HMM fast-marching field): (1) the discrete exponential
 * map u(x) in R^2, vertices processed in increasing geodesic distance, u(x) = sum_w
 * omega_w [u(w) + R_{w->p} t_w(x)] over already-processed neighbours w, omega_w
 * proportional to 1 / |x - w|^2, t_w(x) = (x - w) projected on w's tangent plane
 * (rescaled to |x - w|), R_{w->p} the minimal rotation taking n_w to n_p, read in (e1,
 * e2); (2) rotated normals n~(x) = (e1.n_x, e2.n_x, n_p.n_x); (3) the dominant
 * orientation phi: peak (parabola-refined) of a histogram of atan2(n~_y, n~_x) weighted
 * by |n~_xy| exp(-r^2 / (2 (d_K/2)^2)) x vertex area; (4) both u and n~_xy are rotated
 * by -phi (so the descriptor does not depend on e1) and the mapped refined triangles
 * are rasterised onto a G x G grid over [-d_K, d_K]^2 (cell centres; barycentric
 * interpolation of n~; the nearest surface wins where the map folds); cells outside |c|
 * <= d_K or uncovered are invalid.
 */
class ExponentialMapDescriber : public PatchFieldDescriber<ExponentialMapSettings> {
public:
  explicit ExponentialMapDescriber (
      const ExponentialMapSettings& settings = ExponentialMapSettings())
  : PatchFieldDescriber (settings)
  {}

  /** \brief \return false with `error` on an empty mesh, a non-positive d_K or fewer
   * than 4 orientation bins. */
  bool
  setMesh (std::shared_ptr<const mesh::TriangleMesh> mesh,
           std::string* error = nullptr);

  /** \brief One description per vertex (OpenMP over keypoints, deterministic). \return
   * false when no mesh is set. */
  bool
  describe (const std::vector<int>& vertices,
            std::vector<ExponentialMapDescription>& out) const;

  /** \brief The 2-D embedding of the patch (exposed for tests): per patch vertex u(x)
   * in the ring frame (NaN where the field is +inf). */
  static void
  embed (const GeodesicPatchField& field,
         const ExponentialMapSettings& settings,
         std::vector<Eigen::Vector2d>& u);

  /** \brief The descriptor of one keypoint from its patch field. */
  static void
  describeField (const GeodesicPatchField& field,
                 const ExponentialMapSettings& settings,
                 ExponentialMapDescription& out);
};

/** \brief Normalised cross-correlation of two EMD grids (method.md §8.2 step 5), best
 * over the pairs of their orientations: sum_c (a_c - mean a).(b_c - mean b) / sqrt(sum
 * |a_c - mean a|^2 sum |b_c - mean b|^2) over the cells valid in both (3-vectors). A
 * pair with fewer common cells than `min_overlap` x the cells of the disc is skipped.
 * \return in [-1, 1], or -infinity when no pair qualifies. */
double
exponentialMapSimilarity (const float* a,
                          int orientations_a,
                          const float* b,
                          int orientations_b,
                          double min_overlap);

/** \brief Number of grid cells whose centre lies in the disc |c| <= d_K. */
int
exponentialMapDiscCells ();

} // namespace features
} // namespace pcl_mchmm
