#pragma once

#include <pcl_mchmm/geodesic/fast_marching.h>
#include <pcl_mchmm/geodesic/refined_patch.h>
#include <pcl_mchmm/mesh/neighborhood.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl_mchmm {
namespace geodesic {

/** \brief How a ring patch is refined before the march (RingSettings::refinement). */
enum class PatchRefinement {
  /// Every edge longer than the graded bound (refinement_grading x its distance from
  /// the keypoint, between that x one ring spacing and refinement_target spacings) is
  /// split, until none is (PatchBuilder::splitLongEdges; the default).
  Graded,
  /// The whole patch 1->4 while its refinement_quantile edge exceeds refinement_target
  /// spacings: the first wave's rule, which the plane-wave march needed (the paper and
  /// v1 presets keep it, with refinement_target 0.5).
  Uniform
};

/** \brief Parses "graded" or "uniform". \return false on another name. */
bool
parsePatchRefinement (const std::string& name, PatchRefinement& refinement);
/** \brief "graded" or "uniform". */
std::string
toString (PatchRefinement refinement);

/** \brief Settings of the geodesic ring extraction (method.md §4.3-4.5). Lengths are in
 * mesh units. */
struct RingSettings {
  /// K: number of rings, ring r at geodesic distance d_r = r d_K / K, r = 1..K (default
  /// 15, paper).
  int num_rings = 15;
  /// T: samples per ring, equally spaced in arc length (default 150, paper).
  int samples_per_ring = 150;
  /// d_K as an absolute length (mesh units). When <= 0 (default 0), d_K = support_ratio
  /// * bbox diagonal of the mesh. For scene-to-model matching pass the same absolute
  /// value for both (method.md §0).
  double support_radius = 0.0;
  /// d_K as a fraction of the bounding-box diagonal D, used when support_radius <= 0
  /// (default 0.05, paper).
  double support_ratio = 0.05;
  /// How the patch is gathered (default true): the faces of the connected Euclidean
  /// ball of d_K + 2 l_max around the keypoint (every geodesic shorter than the radius
  /// stays inside it, so the march finds the same distances within the rings), or,
  /// when false, the geodesic ball of a first fast march on the mesh (1.05 d_K + 2
  /// l_max; the paper and v1 presets, registration and recognition). The Euclidean
  /// ball also takes in the other sheet of a fold joined inside it (david0: 16% more
  /// faces) but skips a march that took a third of the rings' time; with uniform
  /// refinement, whose face budget both sheets then share, it changed v1's results
  /// (docs/results.md, "Sixth session").
  bool euclidean_patch = true;
  /// How the patch is refined (default PatchRefinement::Graded).
  PatchRefinement refinement = PatchRefinement::Graded;
  /// Longest edge of the refined patch, in ring spacings d_K / K (default 1.5;
  /// unitless; method.md §4.3). With the point-source march and circular contours the
  /// rings stay accurate on such faces (plane rings within 0.006% of d_K on average);
  /// the first-order plane-wave march with linear contours needed 0.5 and uniform
  /// refinement (PatchRefinement::Uniform).
  double refinement_target = 1.5;
  /// Graded refinement also keeps edges below refinement_grading x their distance from
  /// the keypoint, and not below that x one ring spacing (default 0.5; 0 = off): ring
  /// r, of radius r spacings, then crosses at least 2 pi / 0.5 ~ 13 faces, each an arc
  /// of two chords (circular_contours), while the patch grows by only O(log K) faces.
  /// 0 leaves the first ring on faces of refinement_target spacings: its chords no
  /// longer have equal arc length within 1%.
  double refinement_grading = 0.5;
  /// Quantile of the patch's edge lengths used as its size for refinement, widening and
  /// the stop distance (default 0.9, unitless). method.md says "max edge"; on scanned /
  /// remeshed data (TOSCA david0 has edges from 0.07 to 4.4) the max is an outlier that
  /// would subdivide a whole dense patch x4 or x16 for a few slivers. 1.0 gives the
  /// max-edge rule. Edges longer than the reference keep a coarser contour locally.
  double refinement_quantile = 0.9;
  /// At most this many subdivision levels (default 4: x256 faces, enough for patches
  /// whose edges are up to 16x the target; coarser meshes keep a larger, reported,
  /// contour error rather than exploding in size).
  int max_refinement_levels = 4;
  /// No subdivision level is applied if it would take the patch above this many faces
  /// (default 200000: about 20 ms of fast marching, bounding the worst case on dense
  /// scans with large supports).
  int max_patch_faces = 200000;
  /// An open ring (arcs cut by a border or hole) whose angular coverage (fraction of
  /// polar angles about the keypoint spanned by the ring) is below this is invalid
  /// (default 0.5, method.md §4.5: heavily truncated rings near scan borders).
  double min_coverage = 0.5;
  /// A keypoint with fewer valid rings is invalid (default 8, method.md §4.5).
  int min_valid_rings = 8;
  /// Level-set components shorter than this fraction of the ring's total length are
  /// dropped as numerical slivers (default 0.02, unitless).
  double min_component_fraction = 0.02;
  /// KS98 obtuse-angle unfolding in the fast marching (default true).
  bool unfold_obtuse = true;
  /// Point-source face updates in the fast marching (default true; false = KS98's
  /// plane-wave update, FastMarchingSettings::point_source).
  bool point_source_update = true;
  /// Trace the level sets with the point-source model of the distance (default true;
  /// false = linear interpolation of d along edges, the paper and v1 presets). Per face
  /// d^2 = |x - S|^2 - c, with S and c fitted to the three corner distances, which is
  /// exact for one source on a plane: crossings solve the model along the edge (where
  /// it depends only on the edge's two distances, so the faces sharing an edge agree),
  /// and each face's piece of a ring gets one more point, on the circle, halfway. With
  /// linear interpolation ring r is a polygon of chords whose sag, h^2 / (8 r d_K /
  /// K) for facets of length h, needed the faces near the keypoint split to a quarter
  /// of a ring spacing; with the model it is a polygon of arcs (exact on a plane).
  bool circular_contours = true;

  /// \brief Checks the ranges (counts >= 1, fractions in [0, 1], finite lengths);
  /// false with the reason in `error`.
  bool
  validate (std::string* error = nullptr) const;
};

/** \brief One ring sample: a point on the original mesh. */
struct RingSample {
  int face = -1; ///< face of the ORIGINAL mesh
  Eigen::Vector3d barycentric =
      Eigen::Vector3d::Zero(); ///< in that face's corner order, sums to 1
  Eigen::Vector3d position =
      Eigen::Vector3d::Zero(); ///< = sum_k barycentric[k] * corner k
};

/** \brief One level set d = radius, resampled to T points clockwise about the keypoint
 * normal. */
struct GeodesicRing {
  double radius = 0.0;             ///< d_r (mesh units)
  std::vector<RingSample> samples; ///< T samples (empty when no level set was found)
  bool valid = false;  ///< (closed or coverage >= min_coverage) and length > 1e-6 d_K
  int components = 0;  ///< level-set components kept (closed loops and open arcs)
  bool closed = false; ///< true when every kept component is a closed loop
  double coverage =
      0.0; ///< fraction of [0, 2pi) of polar angle spanned by the ring (0..1)
  double length =
      0.0; ///< total length of the kept components, gaps excluded (mesh units)
  /// Signed area 1/2 sum ((p_k - v) x (p_k+1 - v)) . n of the closed components (sanity
  /// check of the orientation, method.md §4.4: negative for a clockwise loop around the
  /// keypoint; 0 if none closed).
  double signed_area = 0.0;
};

/** \brief The rings of one keypoint. */
struct KeypointRings {
  int vertex = -1;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero(); ///< n_i (unit)
  Eigen::Vector3d e1 =
      Eigen::Vector3d::Zero(); ///< tangent axis: the global axis least aligned with n
  Eigen::Vector3d e2 =
      Eigen::Vector3d::Zero();     ///< n x e1; theta = atan2((p-v).e2, (p-v).e1)
  double support_radius = 0.0;     ///< d_K (mesh units)
  std::vector<GeodesicRing> rings; ///< K rings, r = 1..K (invalid ones included)
  int valid_rings = 0;
  bool valid = false; ///< valid_rings >= min_valid_rings
  std::string reason; ///< why the keypoint is invalid / the input is bad
  // Diagnostics of the patch.
  int patch_vertices = 0;
  int patch_faces = 0;
  int original_patch_faces = 0;
  int refinement_levels = 0;
};

/** \brief Geodesic rings of keypoints (method.md §4.3-4.5): local patch (the connected
 * Euclidean ball of radius d_K + 2 l_max, or the geodesic ball of 1.05 d_K + 2 l_max
 * grown by fast marching on the mesh, RingSettings::euclidean_patch; l_max the longer
 * of the keypoint's edges and the mean edge), graded or uniform refinement
 * (RingSettings::refinement, at most max_refinement_levels and max_patch_faces), KS98
 * fast marching on the refined patch from the keypoint (exact values in its star)
 * stopped at d_K + min(l'_max, 2 l'_ref) (an unrefined geodesic ball keeps the field
 * that grew it), iso-contours at d_r = r d_K / K
 * oriented by rule (*) (clockwise about the outward normal), components chained
 * clockwise starting at the crossing whose polar angle is closest to 0 from below, and
 * equal-arc-length resampling to T samples.
 *
 * One instance per thread (it holds scratch buffers); the mesh must outlive it.
 * Deterministic.
 */
class GeodesicRingExtractor {
public:
  GeodesicRingExtractor (const mesh::TriangleMesh& mesh,
                         const RingSettings& settings = RingSettings());

  /** \brief Rings of `vertex` about the keypoint normal `normal` (e.g. quadric-refined;
   * it is normalised; a zero or non-finite normal is an error). \return true when the
   * keypoint is valid. On bad input (vertex out of range or isolated, bad normal, d_K
   * <= 0 / NaN, bad K or T) it returns false with `out.reason` set and no rings. When
   * the input is fine but too few rings are valid, it returns false with the rings
   * filled and `out.valid` = false. */
  bool
  compute (int vertex, const Eigen::Vector3d& normal, KeypointRings& out);

  /** \brief Same with the mesh's vertex normal. */
  bool
  compute (int vertex, KeypointRings& out);

  /** \brief The refined patch of the last successful compute() with its distance field
   * (the same FMM field the rings come from), vertex provenance and adjacency: geodesic
   * spin images and the exponential map use it. Valid until the next compute(). */
  const RefinedPatch&
  lastPatch () const
  {
    return patch_;
  }

  /** \brief d_K that compute() uses with these settings on this mesh (<= 0 or NaN =
   * invalid settings). */
  double
  supportRadius () const;

  const RingSettings&
  settings () const
  {
    return settings_;
  }
  const mesh::TriangleMesh&
  mesh () const
  {
    return *mesh_;
  }
  const FastMarchingStats&
  fastMarchingStats () const
  {
    return fmm_.stats();
  }

private:
  struct Component {
    int begin = 0, end = 0; ///< range in points_/seg_face_
    bool closed = false;
    double length = 0.0;
    double key = 0.0; ///< clockwise sort key of the start point
  };

  bool
  fail (KeypointRings& out, const std::string& reason);
  void
  extractRing (double level,
               const std::vector<int>& faces,
               GeodesicRing& ring,
               const KeypointRings& kp);
  const Eigen::Vector3d&
  crossing (int e, double level);
  /// The point of face f's level-set piece halfway between the crossings p and q, on
  /// the circle of the face's point-source model (the chord midpoint where the model
  /// degenerates or would bulge by more than half the chord).
  Eigen::Vector3d
  arcMidpoint (int f,
               const Eigen::Vector3d& p,
               const Eigen::Vector3d& q,
               double level) const;

  const mesh::TriangleMesh* mesh_;
  RingSettings settings_;
  PatchBuilder builder_;
  mesh::EuclideanBallCollector ball_collector_; ///< gathers a Euclidean-ball patch
  FastMarching fmm_;
  RefinedPatch patch_;
  // Scratch buffers (capacity kept between keypoints).
  std::vector<int> ball_;
  std::vector<int> sources_;
  std::vector<double> source_values_;
  std::vector<double>
      mesh_distance_; ///< the march that grows a geodesic-ball patch, per mesh vertex
  std::vector<std::vector<int>> level_faces_; ///< crossing faces per level
  // Per patch edge, valid when the matching stamp equals stamp_ (one stamp per level,
  // no clearing):
  std::vector<unsigned> cross_stamp_, succ_stamp_, pred_stamp_, visit_stamp_;
  std::vector<int> succ_;     ///< next crossing edge along the contour
  std::vector<int> seg_face_; ///< face of the segment leaving the edge's crossing
  std::vector<Eigen::Vector3d> crossing_; ///< crossing point
  unsigned stamp_ = 0;
  std::vector<unsigned char> source_mark_;
  std::vector<int> starts_;
  std::vector<Eigen::Vector3d> points_; ///< chained components, concatenated
  std::vector<int>
      point_face_; ///< patch face of the segment leaving each point (-1 at an open end)
  std::vector<double> point_theta_;
  std::vector<Component> components_, kept_;
  std::vector<unsigned char> coverage_bins_;
};

} // namespace geodesic
} // namespace pcl_mchmm
