#pragma once

#include <pcl_mchmm/mesh/bounding_box.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace keypoints {

/** \brief Settings of the multi-scale mesh-saliency detector (method.md §2.3).
 *
 * Lengths derive from two mesh quantities: the bounding-box diagonal D (of
 * `diagonal_box`) and the mean edge length mr. The defaults are the TOSCA calibration
 * (bench_keypoints --calibration, full resolution reference poses, 2 threads, measured
 * on the axis-aligned box):
 *
 *   model     verts  paper  count  cand  min dist/d_K  tips hit  kp near tip  mirror
 *   cat0      27894     60     43    43         0.535      6/6         0.19    1.00
 *   centaur0  15768     75     75   120         0.524      8/8         0.25    0.95
 *   david0    52565     57     64    64         0.373      5/5         0.20    1.00
 *   dog0      25290     75     75    80         0.309      7/7         0.20    0.99
 *
 * ("cand" = local maxima above tau before the cap; "tips" = extremities, see the bench;
 * "mirror" = fraction of keypoints whose x-mirror image has a keypoint within r_nms.)
 * Below tau ~ 0.15 the counts are limited by r_nms, not by tau: cat0 never exceeds ~45
 * at r_nms = 0.5 d_K, so its 60 is not reached. Min distances below 0.5 d_K are pairs
 * on parts that nearly touch (david0: fingers; dog0: the mouth), each outside the
 * other's connected NMS ball.
 */
struct SaliencySettings {
  /// Scale multipliers s_i: the fine filter of scale i has sigma_i = s_i * eps and
  /// support 2 sigma_i, the coarse one 2 sigma_i and support 4 sigma_i (default {1, 2,
  /// 3, 4}, unitless, each > 0). Calibrated: method.md's {1..6} at eps = 0.003 D gives
  /// about the same counts but needs 9 filters instead of 6.
  std::vector<double> scales = {1, 2, 3, 4};
  /// Size reference D in mesh units; <= 0 means the diagonal of the mesh's
  /// `diagonal_box` (default 0). eps and, unless support_radius is set, d_K follow it.
  double diagonal = 0.0;
  /// The box whose diagonal is D when `diagonal` <= 0 (default PrincipalAxes: moves
  /// with the mesh, so the keypoints of a rotated mesh are the same vertices).
  /// AxisAligned is the paper's bounding box, which changes when the mesh is rotated;
  /// the TOSCA protocol keeps it (method.md §0).
  mesh::BoundingBoxType diagonal_box = mesh::BoundingBoxType::PrincipalAxes;
  /// Break rounding-level ties by vertex index (default true): squared distances
  /// within 1e-12 relative (fast-filter clusters) and saliency values within 1e-9
  /// (candidate order, non-maximum suppression) count as equal. Symmetric meshes are
  /// full of such ties (TOSCA's mirror twins), and resolving them by rounding gave a
  /// rotated cat0 other keypoints (1-2 of 49) even with a rotation-invariant D. false
  /// resolves them by rounding, as the benchmark protocols whose figures the docs
  /// report were measured (it changes the saliency of 3 of TOSCA's 16 poses, none a
  /// reference pose).
  bool break_rounding_ties = true;
  /// eps = max(eps_ratio * D, eps_resolution * mr) (default 0.006, unitless;
  /// calibrated, method.md's 0.003 with {1..6} puts 70 points on david0 and 31 on cat0
  /// at tau 0.3).
  double eps_ratio = 0.006;
  /// Resolution guard of eps, in multiples of mr (default 0.5, unitless): keeps the
  /// finest filter from degenerating to the vertex itself on coarse meshes.
  double eps_resolution = 0.5;
  /// Support radius d_K in mesh units; <= 0 means support_ratio * D (default 0). The
  /// NMS radius and the border margin derive from it.
  double support_radius = 0.0;
  /// d_K = support_ratio * D when support_radius <= 0 (default 0.05, unitless).
  double support_ratio = 0.05;
  /// r_nms = nms_radius_ratio * d_K (default 0.5, unitless, > 0).
  double nms_radius_ratio = 0.5;
  /// tau: keypoints need S >= threshold * max S (default 0.15, in [0, 1]; calibrated:
  /// at 0.30 cat0 gets 31 points; below 0.15 the counts are limited by the NMS radius).
  double threshold = 0.15;
  /// M_max: at most this many keypoints, the most salient first (default 75, >= 1).
  int max_keypoints = 75;
  /// Coverage: when the local maxima give fewer than coverage_density keypoints per
  /// d_K^2 of eligible surface (outside the border margin; mixed Voronoi areas), the
  /// most salient eligible vertices farther than sqrt(0.5 / coverage_density) d_K from
  /// every keypoint are added, in saliency order, until that count (or max_keypoints)
  /// is reached (default 0 = off, keypoints per d_K^2, finite, >= 0). Why: on smooth
  /// partial views the saliency map has few local maxima (7-77 keypoints on the views
  /// of issue #18, too few for a pair to share four), while the number a pair can share
  /// grows with the visible surface. The added points follow the saliency map, so they
  /// still land on the same surface features in overlapping views where there are any.
  double coverage_density = 0.0;
  /// b = border_margin_ratio * d_K (default 0.5, unitless, >= 0). On meshes with
  /// boundary, vertices closer than b to it (edge-path distance, Dijkstra) are never
  /// keypoints and are left out of the map statistics (the maxima that normalise M_i
  /// and S, Itti's local maxima), since one-sided filters there give spurious
  /// displacement; they still compete in the NMS, so a part cut by the margin leaves no
  /// maximum on its flank.
  double border_margin_ratio = 0.5;
  /// Weight each vertex by its mixed Voronoi area in the Gaussian sums (default true);
  /// false gives the unweighted, paper-style filter.
  bool area_weighted = true;
  /// Fast-filter accuracy knob: the Gaussian sums of the filter with standard deviation
  /// sigma run over clusters of spacing cluster_spacing_ratio * sigma (area, centroid
  /// and second moments accumulated onto them) instead of over every vertex (default
  /// 0.5, unitless, in [0, 1]; 0 = exact brute force). Where edges are longer than the
  /// spacing the clusters are single vertices and the sums exact. Error against brute
  /// force: see test_mesh_saliency.cpp.
  double cluster_spacing_ratio = 0.5;
  /// When the strongest point of the unnormalised map sum_i W_i Mh_i is below
  /// min_peak_strength * (number of scales), every scale map is nearly uniform (a
  /// sphere): no keypoints are returned (default 0.05, unitless, >= 0; an icosphere
  /// gives ~0.009, the TOSCA poses 0.2-0.3).
  double min_peak_strength = 0.05;
  /// OpenMP threads (default 1; values < 1 mean 1). Results are bit-identical for any
  /// thread count.
  int num_threads = 1;
};

/** \brief Output of MeshSaliencyDetector::compute. */
struct SaliencyResult {
  /// Per vertex, S / max S in [0, 1] (max over the vertices outside the border margin,
  /// values above clamped to 1). The "sv" observation of the descriptor.
  std::vector<double> saliency;
  /// Keypoint vertex indices: the local maxima sorted by saliency descending (ties:
  /// lower index first), then the coverage points (SaliencySettings::coverage_density)
  /// in the same order.
  std::vector<int> keypoints;
  /// Itti weights W_i = (1 - mbar_i)^2, one per scale.
  std::vector<double> scale_weights;
  /// Base scale eps and support radius d_K actually used (mesh units).
  double eps = 0.0, support_radius = 0.0;
  /// max_v sum_i W_i Mh_i(v) / number of scales, in [0, 1] (map contrast).
  double peak_strength = 0.0;
  /// Local maxima above the threshold before the cap.
  int num_candidates = 0;
  /// Keypoints added for coverage (the last ones of `keypoints`).
  int num_coverage = 0;
  /// Surface area outside the border margin (mesh units^2; computed when
  /// coverage_density > 0, else 0).
  double eligible_area = 0.0;
};

/** \brief Multi-scale mesh saliency keypoints (Castellani et al. 2008 as reconstructed
 * in method.md §2.3).
 *
 * Per scale i, vertex positions are Gaussian-filtered over BFS-connected Euclidean
 * balls (sigma_i, support 2 sigma_i, and 2 sigma_i, support 4 sigma_i); the normal
 * component of the difference, M_i(v) = |n(v) . (g(v, sigma_i) - g(v, 2 sigma_i))|, is
 * normalised to [0, 1], weighted by Itti's (1 - mean of the other local maxima)^2 and
 * summed. Keypoints are local maxima of the sum within r_nms above tau, greedily kept
 * at least r_nms apart, at most M_max.
 *
 * A map with nothing salient (uniform: sphere; flat: plane) gives `true` and no
 * keypoints.
 */
class MeshSaliencyDetector {
public:
  using Ptr = std::shared_ptr<MeshSaliencyDetector>;
  using ConstPtr = std::shared_ptr<const MeshSaliencyDetector>;

  MeshSaliencyDetector() = default;
  explicit MeshSaliencyDetector (const SaliencySettings& settings)
  : settings_ (settings)
  {}

  void
  setSettings (const SaliencySettings& settings)
  {
    settings_ = settings;
  }
  const SaliencySettings&
  getSettings () const
  {
    return settings_;
  }
  void
  setMaxKeypoints (int max_keypoints)
  {
    settings_.max_keypoints = max_keypoints;
  }
  int
  getMaxKeypoints () const
  {
    return settings_.max_keypoints;
  }
  void
  setThreshold (double threshold)
  {
    settings_.threshold = threshold;
  }
  double
  getThreshold () const
  {
    return settings_.threshold;
  }
  /// Absolute d_K in mesh units (<= 0: support_ratio * D).
  void
  setSupportRadius (double radius)
  {
    settings_.support_radius = radius;
  }
  double
  getSupportRadius () const
  {
    return settings_.support_radius;
  }
  void
  setNumberOfThreads (int num_threads)
  {
    settings_.num_threads = num_threads;
  }
  int
  getNumberOfThreads () const
  {
    return settings_.num_threads;
  }

  /** \brief Saliency map and keypoints of `mesh`.
   * \return false with a message in `error` (result cleared) on an empty mesh, a zero
   * diagonal or mean edge length, or an invalid setting (empty/non-positive/NaN scales,
   * non-positive ratios, threshold outside [0, 1], max_keypoints < 1, ...).
   */
  bool
  compute (const mesh::TriangleMesh& mesh,
           SaliencyResult& result,
           std::string* error = nullptr) const;

private:
  SaliencySettings settings_;
};

/** \brief The Gaussian position filter of the detector, exposed for tests and reuse:
 * out[v] = sum_x w_x x e^{-|x-v|^2 / 2 sigma^2} / sum_x w_x e^{...} over the
 * BFS-connected ball |x - v| <= 2 sigma, w_x = Voronoi area (or 1).
 *
 * cluster_spacing_ratio > 0 evaluates the sums over clusters of spacing ratio * sigma
 * (greedy Poisson-disk samples in vertex order, each vertex to its nearest sample),
 * with a second-order moment expansion of the Gaussian over each cluster and a linear
 * ramp for clusters straddling the support border; 0 is exact. Vertices with zero total
 * weight (isolated, zero area) keep their position. \return false with a message on an
 * empty mesh or a non-positive / non-finite sigma.
 */
bool
gaussianFilterPositions (const mesh::TriangleMesh& mesh,
                         double sigma,
                         std::vector<Eigen::Vector3d>& out,
                         double cluster_spacing_ratio = 0.5,
                         bool area_weighted = true,
                         int num_threads = 1,
                         std::string* error = nullptr);

} // namespace keypoints
} // namespace pcl_mchmm
