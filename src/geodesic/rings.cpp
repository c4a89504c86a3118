#include <pcl_mchmm/geodesic/rings.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl_mchmm {
namespace geodesic {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr int kCoverageBins = 720; // 0.5 degree resolution of the angular coverage

/// Clockwise sort key of a polar angle: the clockwise angle from theta = 0 to theta, in
/// [0, 2 pi). The point "closest to 0 from below" has the smallest key.
inline double
clockwiseKey (double theta)
{
  const double k = -theta;
  return k >= 0.0 ? k : k + kTwoPi;
}

inline double
wrapAngle (double a)
{
  while (a > M_PI)
    a -= kTwoPi;
  while (a <= -M_PI)
    a += kTwoPi;
  return a;
}

} // namespace

bool
RingSettings::validate (std::string* error) const
{
  const auto fraction = [] (double v) { return v >= 0.0 && v <= 1.0; };
  std::string why;
  if (num_rings < 1 || samples_per_ring < 3)
    why = "num_rings must be >= 1 and samples_per_ring >= 3";
  else if (!std::isfinite (support_radius) || support_radius < 0.0 ||
           !std::isfinite (support_ratio) || !(support_ratio > 0.0))
    why = "support_radius must be finite and >= 0, support_ratio finite and > 0";
  else if (!(std::isfinite (refinement_target) && refinement_target > 0.0) ||
           !(std::isfinite (refinement_grading) && refinement_grading >= 0.0) ||
           !(refinement_quantile > 0.0 && refinement_quantile <= 1.0))
    why = "refinement_target must be finite and > 0, refinement_grading finite and >= "
          "0, refinement_quantile in (0, 1]";
  else if (max_refinement_levels < 0 || max_patch_faces < 1)
    why = "max_refinement_levels must be >= 0 and max_patch_faces >= 1";
  else if (!fraction (min_coverage) || !fraction (min_component_fraction))
    why = "min_coverage and min_component_fraction must be in [0, 1]";
  else if (min_valid_rings < 1 || min_valid_rings > num_rings)
    why = "min_valid_rings must be in [1, num_rings]";
  else
    return true;
  if (error != nullptr)
    *error = "RingSettings: " + why;
  return false;
}

bool
parsePatchRefinement (const std::string& name, PatchRefinement& refinement)
{
  if (name == "graded")
    refinement = PatchRefinement::Graded;
  else if (name == "uniform")
    refinement = PatchRefinement::Uniform;
  else
    return false;
  return true;
}

std::string
toString (PatchRefinement refinement)
{
  return refinement == PatchRefinement::Uniform ? "uniform" : "graded";
}

GeodesicRingExtractor::GeodesicRingExtractor (const mesh::TriangleMesh& mesh,
                                              const RingSettings& settings)
: mesh_ (&mesh), settings_ (settings), builder_ (mesh), ball_collector_ (mesh)
{
  FastMarchingSettings fs;
  fs.unfold_obtuse = settings.unfold_obtuse;
  fs.point_source = settings.point_source_update;
  fmm_.setSettings (fs);
}

double
GeodesicRingExtractor::supportRadius() const
{
  if (std::isnan (settings_.support_radius) || std::isinf (settings_.support_radius))
    return std::numeric_limits<double>::quiet_NaN();
  if (settings_.support_radius > 0.0)
    return settings_.support_radius;
  return settings_.support_ratio * mesh_->boundingBoxDiagonal();
}

bool
GeodesicRingExtractor::fail (KeypointRings& out, const std::string& reason)
{
  out.rings.clear();
  out.valid_rings = 0;
  out.valid = false;
  out.reason = reason;
  return false;
}

bool
GeodesicRingExtractor::compute (int vertex, KeypointRings& out)
{
  if (vertex < 0 || vertex >= mesh_->numVertices()) {
    out.vertex = vertex;
    return fail (out,
                 "vertex " + std::to_string (vertex) + " out of range [0, " +
                     std::to_string (mesh_->numVertices()) + ")");
  }
  return compute (vertex, mesh_->vertexNormals()[vertex], out);
}

bool
GeodesicRingExtractor::compute (int vertex,
                                const Eigen::Vector3d& normal,
                                KeypointRings& out)
{
  const mesh::TriangleMesh& m = *mesh_;
  const RingSettings& s = settings_;
  out.vertex = vertex;
  out.valid = false;
  out.valid_rings = 0;
  out.reason.clear();
  out.patch_vertices = out.patch_faces = out.original_patch_faces =
      out.refinement_levels = 0;

  // --- input checks
  // ---------------------------------------------------------------------------------
  if (m.empty())
    return fail (out, "the mesh is empty");
  if (vertex < 0 || vertex >= m.numVertices())
    return fail (out,
                 "vertex " + std::to_string (vertex) + " out of range [0, " +
                     std::to_string (m.numVertices()) + ")");
  if (m.vertexFaces().degree (vertex) == 0)
    return fail (
        out, "vertex " + std::to_string (vertex) + " is isolated (no incident face)");
  if (s.num_rings < 1 || s.samples_per_ring < 1)
    return fail (out, "num_rings and samples_per_ring must be >= 1");
  if (!(s.refinement_target > 0.0) || !std::isfinite (s.refinement_target))
    return fail (out, "refinement_target must be a positive number");
  if (!(s.refinement_quantile >= 0.0 && s.refinement_quantile <= 1.0))
    return fail (out, "refinement_quantile must lie in [0, 1]");
  const double d_k = supportRadius();
  if (!(d_k > 0.0) || !std::isfinite (d_k))
    return fail (
        out,
        "the support radius d_K is not a positive finite length (support_radius = " +
            std::to_string (s.support_radius) +
            ", support_ratio = " + std::to_string (s.support_ratio) + ")");
  if (!normal.allFinite() || !(normal.norm() > 0.0))
    return fail (out, "the keypoint normal is zero or not finite");
  out.support_radius = d_k;
  out.normal = normal.normalized();
  const Eigen::Vector3d& n = out.normal;
  // e1: the global axis least aligned with n, projected on the tangent plane
  // (deterministic).
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs (n[k]) < std::abs (n[axis]))
      axis = k;
  Eigen::Vector3d e1 = Eigen::Vector3d::Unit (axis);
  e1 = (e1 - e1.dot (n) * n).normalized();
  out.e1 = e1;
  out.e2 = n.cross (e1);

  // --- local patch: the connected Euclidean ball of d_K + 2 l_max around the keypoint
  // (walked along the mesh edges from it), or the geodesic ball of a first fast march
  // on the mesh. Every geodesic shorter than the radius stays inside the Euclidean
  // ball (|x - v| <= d(x, v)), and so do the faces it crosses, so the march below finds
  // the same distances within the rings; being connected within the ball, it leaves
  // out what is near in space but joined only further away (a hand on a hip). The
  // geodesic ball also leaves out what is joined inside it (the other sheet of a fold),
  // at the price of that first march (a third of the rings' time).
  // -------------------------------------
  double l_star = 0.0;
  const Eigen::Vector3d& pv = m.vertex (vertex);
  for (const int* w = m.vertexNeighbors().begin (vertex);
       w != m.vertexNeighbors().end (vertex);
       ++w)
    l_star = std::max (l_star, (m.vertex (*w) - pv).norm());
  const double q = s.refinement_quantile;
  // l_max: the longer of the keypoint's own edges and the mesh's mean edge (one pass
  // in the usual case).
  const double l_max = std::max (l_star, m.meanEdgeLength());
  std::string fmm_error;
  if (!s.euclidean_patch) {
    // Sources: the keypoint's star with exact distances (a straight segment inside a
    // face).
    sources_.clear();
    source_values_.clear();
    for (const int* fp = m.vertexFaces().begin (vertex);
         fp != m.vertexFaces().end (vertex);
         ++fp)
      for (int k = 0; k < 3; ++k) {
        const int x = m.face (*fp)[k];
        if (std::find (sources_.begin(), sources_.end(), x) != sources_.end())
          continue;
        sources_.push_back (x);
        source_values_.push_back ((m.vertex (x) - pv).norm());
      }
  }
  auto grow = [&] (double margin) {
    if (s.euclidean_patch) {
      const double radius = d_k + 2.0 * margin;
      ball_collector_.collect (vertex, radius, ball_);
      builder_.gatherVertices (vertex, ball_, radius, patch_, q);
      return true;
    }
    // The march on the unrefined mesh measures longer paths than on the refined patch
    // (first-order scheme, coarser faces); kGrowthSlack keeps every face the refined
    // front reaches before the stop below inside the patch.
    constexpr double kGrowthSlack = 1.05;
    const double radius = kGrowthSlack * d_k + 2.0 * margin;
    if (!fmm_.compute (m, sources_, source_values_, radius, mesh_distance_, &fmm_error))
      return false;
    builder_.gatherVertices (vertex, fmm_.acceptedVertices(), radius, patch_, q);
    return true;
  };
  if (!grow (l_max))
    return fail (out, fmm_error);
  // Longer edges inside: widen once so that their faces are complete (robust size, not
  // the max: one sliver must not double the patch).
  if (patch_.reference_edge_length > l_max && !grow (patch_.reference_edge_length))
    return fail (out, fmm_error);
  if (patch_.numFaces() == 0)
    return fail (out, "no complete face around vertex " + std::to_string (vertex));

  // --- refinement: split the edges longer than the graded bound (refinement_grading x
  // the distance from the keypoint, between that x one ring spacing and
  // refinement_target ring spacings) until none is left, within the level and face
  // caps. The point-source march is accurate on faces of several ring spacings, so
  // what limits the faces is the contour: ring r is a polygon of the faces it
  // crosses, and its facets must be short against its radius r d_K / K.
  // -----------------------
  const double spacing = d_k / s.num_rings;
  const auto room = [&] {
    return patch_.refinement_levels < s.max_refinement_levels &&
           4.0 * patch_.numFaces() <= static_cast<double> (s.max_patch_faces);
  };
  if (s.refinement == PatchRefinement::Uniform) {
    const EdgeLengthBound every; // max_length 0: split every edge (1->4)
    while (patch_.reference_edge_length > s.refinement_target * spacing && room())
      builder_.splitLongEdges (patch_, every, q);
  }
  else {
    EdgeLengthBound bound;
    bound.center = pv;
    bound.max_length = s.refinement_target * spacing;
    bound.grading = s.refinement_grading;
    bound.min_distance = spacing;
    while (room() && builder_.splitLongEdges (patch_, bound, q) > 0) {
    }
  }
  patch_.buildVertexFaces();
  out.patch_vertices = patch_.numVertices();
  out.patch_faces = patch_.numFaces();
  out.original_patch_faces = patch_.original_faces;
  out.refinement_levels = patch_.refinement_levels;

  if (patch_.refinement_levels == 0 && !s.euclidean_patch) {
    // The patch is a piece of the mesh: the field that grew it is the field (same
    // sources and scheme, and the march saw every face the patch holds).
    patch_.distance.resize (patch_.numVertices());
    for (int i = 0; i < patch_.numVertices(); ++i)
      patch_.distance[i] = mesh_distance_[patch_.vertex_origin[i]];
  }
  else {
    // --- fast marching on the (refined) patch: exact |x - v| in the star of the
    // keypoint, stopped at d_K + l'_max -----------------------------------------------
    sources_.clear();
    source_values_.clear();
    source_mark_.assign (patch_.numVertices(), 0);
    for (int f = 0; f < patch_.numFaces(); ++f) {
      const Eigen::Vector3i& of = m.face (patch_.face_origin[f]);
      if (of[0] != vertex && of[1] != vertex && of[2] != vertex)
        continue;
      for (int k = 0; k < 3; ++k) {
        const int x = patch_.faces[f][k];
        if (source_mark_[x])
          continue;
        source_mark_[x] = 1;
        sources_.push_back (x);
        source_values_.push_back ((patch_.vertices[x] - pv).norm());
      }
    }
    // Stop beyond d_K + l' so that the vertices of the faces crossing d_K are final (l'
    // = the robust refined edge length, x2 for margin; crossings towards a vertex left
    // unreached behind a longer edge fall on the reached end, a local error on such
    // slivers only).
    const double stop =
        d_k + std::min (patch_.max_edge_length, 2.0 * patch_.reference_edge_length) *
                  (1.0 + 1e-9);
    if (!fmm_.compute (
            patch_, sources_, source_values_, stop, patch_.distance, &fmm_error))
      return fail (out, fmm_error);
  }

  // --- level sets: bucket the crossing faces by level in one pass
  // ---------------------------------------
  const int K = s.num_rings;
  if (static_cast<int> (level_faces_.size()) < K)
    level_faces_.resize (K);
  for (int r = 0; r < K; ++r)
    level_faces_[r].clear();
  auto level = [&] (int r) { return (r + 1) * d_k / K; }; // ring r + 1
  const std::vector<double>& d = patch_.distance;
  for (int f = 0; f < patch_.numFaces(); ++f) {
    const Eigen::Vector3i& fv = patch_.faces[f];
    const double d0 = d[fv[0]], d1 = d[fv[1]], d2 = d[fv[2]];
    const double lo = std::min (d0, std::min (d1, d2)),
                 hi = std::max (d0, std::max (d1, d2));
    if (!(lo < d_k))
      continue;
    int r0 = static_cast<int> (std::floor (lo * K / d_k)) - 1;
    int r1 = std::isfinite (hi) ? static_cast<int> (std::floor (hi * K / d_k)) : K;
    r0 = std::max (r0, 0);
    r1 = std::min (r1, K - 1);
    for (int r = r0; r <= r1; ++r) {
      const double L = level (r);
      if (lo < L && L <= hi) // "above" iff d >= L: no vertex lies on the level
                             // (symbolic perturbation)
        level_faces_[r].push_back (f);
    }
  }

  const int ne = patch_.numEdges();
  if (static_cast<int> (cross_stamp_.size()) < ne) {
    cross_stamp_.resize (ne, 0u);
    succ_stamp_.resize (ne, 0u);
    pred_stamp_.resize (ne, 0u);
    visit_stamp_.resize (ne, 0u);
    succ_.resize (ne);
    seg_face_.resize (ne);
    crossing_.resize (ne);
  }
  out.rings.resize (K);
  for (int r = 0; r < K; ++r) {
    extractRing (level (r), level_faces_[r], out.rings[r], out);
    if (out.rings[r].valid)
      ++out.valid_rings;
  }
  out.valid = out.valid_rings >= s.min_valid_rings;
  if (!out.valid)
    out.reason = "only " + std::to_string (out.valid_rings) + " of " +
                 std::to_string (K) + " rings are valid (at least " +
                 std::to_string (s.min_valid_rings) + " needed)";
  return out.valid;
}

const Eigen::Vector3d&
GeodesicRingExtractor::crossing (int e, double L)
{
  if (cross_stamp_[e] != stamp_) {
    cross_stamp_[e] = stamp_;
    int a = patch_.edges[e][0], b = patch_.edges[e][1];
    double da = patch_.distance[a], db = patch_.distance[b];
    if (da > db) {
      std::swap (a, b);
      std::swap (da, db);
    }
    // da < L <= db; an unreached far end (never for L <= d_K, see the stop rule) puts
    // it at the near end.
    const Eigen::Vector3d ab = patch_.vertices[b] - patch_.vertices[a];
    double t = 0.0;
    if (std::isfinite (db) && db > da) {
      t = (L - da) / (db - da);
      const double c2 = ab.squaredNorm();
      if (settings_.circular_contours && c2 > 0.0) {
        // d^2(u) = u^2 + beta u + da^2 along the edge (u = t |AB|), the point-source
        // model through both ends: d^2(0) < L^2 <= d^2(|AB|) gives exactly one root
        // in (0, |AB|]; written without cancellation for beta > 0.
        const double c = std::sqrt (c2);
        const double beta = (db * db - da * da - c2) / c;
        const double rest = L * L - da * da; // > 0
        const double root = std::sqrt (beta * beta + 4.0 * rest);
        const double u = beta > 0.0 ? 2.0 * rest / (beta + root) : 0.5 * (root - beta);
        t = u / c;
      }
    }
    crossing_[e] = patch_.vertices[a] + std::min (1.0, std::max (0.0, t)) * ab;
  }
  return crossing_[e];
}

Eigen::Vector3d
GeodesicRingExtractor::arcMidpoint (int f,
                                    const Eigen::Vector3d& p,
                                    const Eigen::Vector3d& q,
                                    double L) const
{
  const Eigen::Vector3d mid = 0.5 * (p + q);
  // S = P0 + w in the face's plane with |P_i - S|^2 - d_i^2 the same for the three
  // corners: (P_i - P0) . w = (|P_i - P0|^2 - d_i^2 + d_0^2) / 2, i = 1, 2.
  const Eigen::Vector3i& fv = patch_.faces[f];
  const std::vector<double>& d = patch_.distance;
  const Eigen::Vector3d& p0 = patch_.vertices[fv[0]];
  const Eigen::Vector3d e1 = patch_.vertices[fv[1]] - p0;
  const Eigen::Vector3d e2 = patch_.vertices[fv[2]] - p0;
  const double d0 = d[fv[0]], d1 = d[fv[1]], d2 = d[fv[2]];
  if (!std::isfinite (d0 + d1 + d2))
    return mid;
  const double g11 = e1.squaredNorm(), g12 = e1.dot (e2), g22 = e2.squaredNorm();
  const double det = g11 * g22 - g12 * g12;
  if (!(det > 1e-12 * g11 * g22))
    return mid;
  const double r1 = 0.5 * (g11 - d1 * d1 + d0 * d0);
  const double r2 = 0.5 * (g22 - d2 * d2 + d0 * d0);
  const double x = (g22 * r1 - g12 * r2) / det, y = (g11 * r2 - g12 * r1) / det;
  const Eigen::Vector3d w = x * e1 + y * e2;
  const double radius2 = L * L + w.squaredNorm() - d0 * d0; // the level's circle
  const Eigen::Vector3d from_center = mid - (p0 + w);
  const double len = from_center.norm();
  if (!(radius2 > 0.0) || !(len > 0.0))
    return mid;
  const Eigen::Vector3d arc = p0 + w + (std::sqrt (radius2) / len) * from_center;
  // An arc of at most a half circle bulges by no more than half its chord; more means
  // the model does not describe this face (distances not from one source).
  if (!((arc - mid).squaredNorm() <= 0.25 * (q - p).squaredNorm()))
    return mid;
  return arc;
}

void
GeodesicRingExtractor::extractRing (double L,
                                    const std::vector<int>& faces,
                                    GeodesicRing& ring,
                                    const KeypointRings& kp)
{
  const mesh::TriangleMesh& m = *mesh_;
  const RingSettings& s = settings_;
  ring.radius = L;
  ring.samples.clear();
  ring.valid = false;
  ring.components = 0;
  ring.closed = false;
  ring.coverage = 0.0;
  ring.length = 0.0;
  ring.signed_area = 0.0;
  if (++stamp_ == 0) { // wrapped: clear the stamps once every 2^32 levels
    std::fill (cross_stamp_.begin(), cross_stamp_.end(), 0u);
    std::fill (succ_stamp_.begin(), succ_stamp_.end(), 0u);
    std::fill (pred_stamp_.begin(), pred_stamp_.end(), 0u);
    std::fill (visit_stamp_.begin(), visit_stamp_.end(), 0u);
    stamp_ = 1;
  }
  const std::vector<double>& d = patch_.distance;

  // Oriented segments, rule (*): in a counter-clockwise face the lower values stay on
  // the right, i.e. for a lone vertex k below L the segment runs from edge (k-1 -> k)
  // to edge (k -> k+1), and the other way round for a lone vertex above L. This is (n_f
  // x (p_b - p_a)) . grad_f d > 0 without computing grad.
  starts_.clear();
  for (int f : faces) {
    const Eigen::Vector3i& fv = patch_.faces[f];
    const bool b0 = d[fv[0]] < L, b1 = d[fv[1]] < L, b2 = d[fv[2]] < L;
    const int below = b0 + b1 + b2;
    int k;
    if (below == 1)
      k = b0 ? 0 : (b1 ? 1 : 2);
    else
      k = !b0 ? 0 : (!b1 ? 1 : 2);
    const Eigen::Vector3i& fe = patch_.face_edges[f];
    const int e_in = fe[(k + 2) % 3], e_out = fe[k];
    const int from = below == 1 ? e_in : e_out, to = below == 1 ? e_out : e_in;
    succ_[from] = to;
    seg_face_[from] = f;
    succ_stamp_[from] = stamp_;
    pred_stamp_[to] = stamp_;
    starts_.push_back (from);
  }

  // Chain: open chains first (their first edge has no predecessor: a border), then
  // closed loops.
  points_.clear();
  point_face_.clear();
  components_.clear();
  auto walk = [&] (int e0) {
    Component c;
    c.begin = static_cast<int> (points_.size());
    int e = e0;
    for (;;) {
      visit_stamp_[e] = stamp_;
      const Eigen::Vector3d p = crossing (e, L);
      points_.push_back (p);
      if (succ_stamp_[e] != stamp_) { // open end
        point_face_.push_back (-1);
        break;
      }
      const int next = succ_[e];
      if (next != e0 && visit_stamp_[next] == stamp_) {
        // inconsistent orientation (non-manifold input): cut here
        point_face_.push_back (-1);
        break;
      }
      const int f = seg_face_[e];
      point_face_.push_back (f);
      if (s.circular_contours) {
        points_.push_back (arcMidpoint (f, p, crossing (next, L), L));
        point_face_.push_back (f);
      }
      if (next == e0) {
        c.closed = true;
        break;
      }
      e = next;
    }
    c.end = static_cast<int> (points_.size());
    components_.push_back (c);
  };
  for (int e : starts_)
    if (pred_stamp_[e] != stamp_ && visit_stamp_[e] != stamp_)
      walk (e);
  for (int e : starts_)
    if (visit_stamp_[e] != stamp_)
      walk (e);
  if (components_.empty())
    return;

  // Lengths, then drop slivers.
  double total = 0.0;
  for (Component& c : components_) {
    c.length = 0.0;
    for (int i = c.begin; i < c.end; ++i) {
      if (point_face_[i] < 0)
        continue;
      const int j = i + 1 < c.end ? i + 1 : c.begin;
      c.length += (points_[j] - points_[i]).norm();
    }
    total += c.length;
  }
  const Eigen::Vector3d& v = m.vertex (kp.vertex);
  point_theta_.resize (points_.size());
  kept_.clear();
  for (const Component& c : components_) {
    if (!(c.length >= s.min_component_fraction * total) || !(c.length > 0.0))
      continue;
    Component k = c;
    for (int i = c.begin; i < c.end; ++i) {
      const Eigen::Vector3d q = points_[i] - v;
      point_theta_[i] = std::atan2 (q.dot (kp.e2), q.dot (kp.e1));
    }
    int start = c.begin;
    if (c.closed) // start at the crossing whose polar angle is closest to 0 from below
      for (int i = c.begin + 1; i < c.end; ++i)
        if (clockwiseKey (point_theta_[i]) < clockwiseKey (point_theta_[start]))
          start = i;
    k.key = clockwiseKey (point_theta_[start]);
    // Rotate the closed loop in place so that it starts at `start`.
    if (start != c.begin) {
      std::rotate (
          points_.begin() + c.begin, points_.begin() + start, points_.begin() + c.end);
      std::rotate (point_face_.begin() + c.begin,
                   point_face_.begin() + start,
                   point_face_.begin() + c.end);
      std::rotate (point_theta_.begin() + c.begin,
                   point_theta_.begin() + start,
                   point_theta_.begin() + c.end);
    }
    kept_.push_back (k);
  }
  if (kept_.empty())
    return;
  std::stable_sort (
      kept_.begin(), kept_.end(), [] (const Component& a, const Component& b) {
        return a.key < b.key;
      });

  // Diagnostics: angular coverage (union of the polar-angle intervals of the segments),
  // signed area.
  coverage_bins_.assign (kCoverageBins, 0);
  double length = 0.0, area = 0.0;
  bool all_closed = true;
  for (const Component& c : kept_) {
    length += c.length;
    all_closed = all_closed && c.closed;
    for (int i = c.begin; i < c.end; ++i) {
      if (point_face_[i] < 0)
        continue;
      const int j = i + 1 < c.end ? i + 1 : c.begin;
      const double ta = point_theta_[i], delta = wrapAngle (point_theta_[j] - ta);
      const double xa = (ta + M_PI) / kTwoPi * kCoverageBins;
      const double xb = xa + delta / kTwoPi * kCoverageBins;
      const int lo = static_cast<int> (std::floor (std::min (xa, xb)));
      const int hi = static_cast<int> (std::floor (std::max (xa, xb)));
      for (int bin = lo; bin <= hi; ++bin)
        coverage_bins_[((bin % kCoverageBins) + kCoverageBins) % kCoverageBins] = 1;
      if (c.closed)
        area += 0.5 * (points_[i] - v).cross (points_[j] - v).dot (kp.normal);
    }
  }
  int covered = 0;
  for (unsigned char b : coverage_bins_)
    covered += b;
  ring.coverage = static_cast<double> (covered) / kCoverageBins;
  ring.length = length;
  ring.signed_area = area;
  ring.components = static_cast<int> (kept_.size());
  ring.closed = all_closed;
  if (!(length > 1e-6 * kp.support_radius))
    return;

  // Equal-arc-length resampling of the concatenated components (gaps excluded): s_k = k
  // L_tot / T.
  const int T = s.samples_per_ring;
  ring.samples.resize (T);
  const double step = length / T;
  int k = 0;
  double acc = 0.0; // arc length at the start of the current segment
  int last_face = -1;
  Eigen::Vector3d last_point = points_[kept_.front().begin];
  for (const Component& c : kept_) {
    for (int i = c.begin; i < c.end && k < T; ++i) {
      const int f = point_face_[i];
      if (f < 0)
        continue;
      const int j = i + 1 < c.end ? i + 1 : c.begin;
      const Eigen::Vector3d& p0 = points_[i];
      const Eigen::Vector3d& p1 = points_[j];
      const double len = (p1 - p0).norm();
      while (k < T && k * step <= acc + len) {
        const double tau =
            len > 0.0 ? std::min (1.0, std::max (0.0, (k * step - acc) / len)) : 0.0;
        RingSample& smp = ring.samples[k];
        smp.face = f; // patch face for now
        smp.position = p0 + tau * (p1 - p0);
        ++k;
      }
      acc += len;
      last_face = f;
      last_point = p1;
    }
  }
  for (; k < T; ++k) { // round-off at the very end of the polyline
    ring.samples[k].face = last_face;
    ring.samples[k].position = last_point;
  }
  // Map to the original mesh: face, barycentric coordinates (clamped, renormalised),
  // position from them.
  for (RingSample& smp : ring.samples) {
    const int of = patch_.face_origin[smp.face];
    const Eigen::Vector3i& fv = m.face (of);
    const Eigen::Vector3d& a = m.vertex (fv[0]);
    const Eigen::Vector3d& b = m.vertex (fv[1]);
    const Eigen::Vector3d& c = m.vertex (fv[2]);
    Eigen::Vector3d bary =
        barycentricCoordinates (smp.position, a, b, c).cwiseMax (0.0);
    const double sum = bary.sum();
    bary = sum > 0.0 ? Eigen::Vector3d (bary / sum)
                     : Eigen::Vector3d (1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0);
    smp.face = of;
    smp.barycentric = bary;
    smp.position = bary[0] * a + bary[1] * b + bary[2] * c;
  }
  // A closed level set is a complete ring even when it does not wind around the
  // keypoint in its tangent plane (a fingertip: the rings are loops around the finger);
  // only open arcs cut by a border or hole are truncated, and those need the angular
  // coverage.
  ring.valid = ring.closed || ring.coverage >= s.min_coverage;
}

} // namespace geodesic
} // namespace pcl_mchmm
