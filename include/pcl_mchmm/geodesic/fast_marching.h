#pragma once

#include <pcl_mchmm/geodesic/refined_patch.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace pcl_mchmm {
namespace geodesic {

/** \brief Settings of the Kimmel-Sethian fast marching solver. */
struct FastMarchingSettings {
  /// Split obtuse angles by unfolding neighbouring faces (KS98 §"obtuse triangles", as
  /// ITK's UnfoldTriangle) (default true). When false, an obtuse corner is updated
  /// along edges only.
  bool unfold_obtuse = true;
  /// Maximum number of faces unfolded per obtuse update (default 50, ITK's cap); beyond
  /// it, or at a boundary / non-manifold edge, the update falls back to the edge
  /// (Dijkstra) update.
  int max_unfold_steps = 50;
  /// Update a face's third corner C from a virtual point source (default true): S at
  /// distances T(A) and T(B) from A and B, unfolded across AB into the face's plane,
  /// gives T(C) = |SC| when the segment SC crosses AB (pointSourceUpdate). Exact on a
  /// plane for one source, where KS98's plane-wave update (false) errs by O(h) (the
  /// front's curvature over a face): on a unit-radius sphere the mean relative error
  /// falls from 1.3% to 0.07% at the same faces (test_fast_marching). The plane-wave
  /// update stays the fallback where no such S exists, and the only rule when false;
  /// it is exact for plane waves (sources on a line with linear values), this one for
  /// point sources, which is what the rings measure from.
  bool point_source = true;
};

/** \brief Counters of the last run (diagnostics and tests). */
struct FastMarchingStats {
  int accepted = 0;       ///< vertices made final
  int face_updates = 0;   ///< two-point (through the face) update attempts
  int obtuse_updates = 0; ///< of which at an obtuse corner
  int unfold_success = 0; ///< obtuse updates for which an unfolding vertex was found
  int unfold_fallback =
      0; ///< obtuse updates that fell back (boundary, cap, or unknown virtual vertex)
};

/** \brief Kimmel-Sethian (PNAS 1998) first-order fast marching on an indexed triangle
 * set, unit speed.
 *
 * Update rule (method.md §4.1): the point-source update below (the default,
 * FastMarchingSettings::point_source), else and as its fallback KS98's: for a
 * triangle (A, B, C) with T(A) <= T(B) known, a =
 * |BC|, b = |AC|, u = T(B) - T(A), the larger root t of (a^2+b^2-2ab cos C) t^2 + 2bu(a
 * cos C - b) t + b^2(u^2 - a^2 sin^2 C) gives T(C) = T(A) + t when the upwind direction
 * lies inside the face (u < t and a cos C < b(t-u)/t < a / cos C); otherwise T(C) =
 * min(T(A) + b, T(B) + a). At an obtuse corner C the faces across AB are unfolded into
 * the plane of ABC until a vertex D falls in the section between the perpendiculars to
 * CA and CB; C is then updated from the virtual triangles (A, D, C) and (D, B, C), both
 * acute at C.
 *
 * Binary heap with lazy deletion (stale entries are skipped), as geometry-central's
 * implementation. Only existing faces carry the front, so it goes around holes and
 * stops at borders. Stops when the smallest tentative value exceeds `stop_distance`:
 * every vertex with a value <= stop_distance is final and the others get +inf, so
 * values are either exact-for-the-scheme or +inf, never stale upper bounds.
 *
 * Works on a mesh::TriangleMesh (whole meshes, tests) and on a RefinedPatch (local
 * patches; its vertex->face adjacency must be built). One instance per thread: scratch
 * buffers are reused.
 */
class FastMarching {
public:
  explicit FastMarching (const FastMarchingSettings& settings = FastMarchingSettings())
  : settings_ (settings)
  {}

  /** \brief Single source vertex: T(source) = 0 and its 1-ring neighbours get their
   * exact Euclidean distance (a straight segment inside a face), as in KS98. \return
   * false with `error` on bad input (source out of range, NaN stop distance);
   * `distance` is then resized and filled with +inf. */
  bool
  compute (const mesh::TriangleMesh& mesh,
           int source,
           double stop_distance,
           std::vector<double>& distance,
           std::string* error = nullptr);
  bool
  compute (const RefinedPatch& patch,
           int source,
           double stop_distance,
           std::vector<double>& distance,
           std::string* error = nullptr);

  /** \brief Several sources with given exact initial values (e.g. the distances of
   * every vertex inside the star of the keypoint). Sources are frozen: their values are
   * never lowered. Duplicate sources keep the smallest value. */
  bool
  compute (const mesh::TriangleMesh& mesh,
           const std::vector<int>& sources,
           const std::vector<double>& initial_values,
           double stop_distance,
           std::vector<double>& distance,
           std::string* error = nullptr);
  bool
  compute (const RefinedPatch& patch,
           const std::vector<int>& sources,
           const std::vector<double>& initial_values,
           double stop_distance,
           std::vector<double>& distance,
           std::string* error = nullptr);

  const FastMarchingSettings&
  settings () const
  {
    return settings_;
  }
  void
  setSettings (const FastMarchingSettings& settings)
  {
    settings_ = settings;
  }
  const FastMarchingStats&
  stats () const
  {
    return stats_;
  }

  /** \brief The vertices made final by the last run, in the order they were accepted
   * (the source first; nearly, not strictly, by distance, since an obtuse unfolding
   * can finalise a vertex below one accepted before it): the geodesic ball of the stop
   * distance, without a scan of the whole mesh. */
  const std::vector<int>&
  acceptedVertices () const
  {
    return accepted_;
  }

  /** \brief The KS98 two-point update of C from A and B (exposed for tests). `a` =
   * |BC|, `b` = |AC|, `cos_c` = cosine of the angle at C. Order-free: swaps A and B
   * when T(A) > T(B). */
  static double
  triangleUpdate (double t_a, double t_b, double a, double b, double cos_c);

  /** \brief The point-source update of C from A and B (same arguments): with C at the
   * origin, A = (b, 0) and B = a (cos C, sin C), the virtual source S lies across AB
   * from C at |SA| = T(A), |SB| = T(B); T(C) = min(|SC|, T(A) + b, T(B) + a) when the
   * segment SC crosses AB, else triangleUpdate's value (no such S: the circles about A
   * and B do not meet, or the path from S would leave the face). */
  static double
  pointSourceUpdate (double t_a, double t_b, double a, double b, double cos_c);

private:
  double
  faceUpdate (double t_a, double t_b, double a, double b, double cos_c) const
  {
    return settings_.point_source ? pointSourceUpdate (t_a, t_b, a, b, cos_c)
                                  : triangleUpdate (t_a, t_b, a, b, cos_c);
  }

  template <typename MeshAdapter>
  bool
  run (const MeshAdapter& m,
       const int* sources,
       const double* values,
       int num_sources,
       double stop_distance,
       std::vector<double>& distance,
       std::string* error);

  /// Virtual edge of an obtuse corner: vertex D found by unfolding, |CD|, cos(ACD),
  /// cos(DCB).
  struct VirtualEdge {
    int d = -1;
    double cd = 0.0, cos_ad = 0.0, cos_db = 0.0;
  };
  template <typename MeshAdapter>
  const VirtualEdge&
  virtualEdge (const MeshAdapter& m, int face, int corner);
  template <typename MeshAdapter>
  double
  obtuseUpdate (const MeshAdapter& m,
                int face,
                int corner,
                double t_a,
                double t_b,
                double a,
                double b);

  FastMarchingSettings settings_;
  FastMarchingStats stats_;
  std::vector<std::uint8_t> state_; ///< 0 far, 1 trial, 2 final; bit 4 = frozen source
  std::vector<int> accepted_;       ///< see acceptedVertices()
  std::vector<std::pair<double, int>> heap_;
  const double* distance_ = nullptr; ///< the output of the current run
  /// Per face corner (3 f + k): virtual edge, computed once per run (geometry only),
  /// valid when stamped.
  std::vector<VirtualEdge> cache_;
  std::vector<unsigned> cache_stamp_;
  unsigned epoch_ = 0;
  std::vector<int> src_scratch_;
  std::vector<double> val_scratch_;
};

} // namespace geodesic
} // namespace pcl_mchmm
