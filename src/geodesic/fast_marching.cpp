#include <pcl_mchmm/geodesic/fast_marching.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

namespace pcl_mchmm {
namespace geodesic {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::uint8_t kFar = 0, kTrial = 1, kFinal = 2, kFrozen = 4;

void
setError (std::string* error, const std::string& message)
{
  if (error != nullptr)
    *error = message;
}

/// Uniform view of a TriangleMesh for the solver.
struct TriangleMeshAdapter {
  const mesh::TriangleMesh& m;
  int
  numVertices () const
  {
    return m.numVertices();
  }
  int
  numFaces () const
  {
    return m.numFaces();
  }
  const Eigen::Vector3d&
  vertex (int v) const
  {
    return m.vertex (v);
  }
  const Eigen::Vector3i&
  face (int f) const
  {
    return m.face (f);
  }
  const Eigen::Vector3i&
  faceEdges (int f) const
  {
    return m.faceEdges (f);
  }
  const int*
  vfBegin (int v) const
  {
    return m.vertexFaces().begin (v);
  }
  const int*
  vfEnd (int v) const
  {
    return m.vertexFaces().end (v);
  }
  int
  oppositeFace (int e, int f) const
  {
    return m.oppositeFace (e, f);
  }
};

/// Uniform view of a RefinedPatch for the solver.
struct PatchAdapter {
  const RefinedPatch& p;
  int
  numVertices () const
  {
    return p.numVertices();
  }
  int
  numFaces () const
  {
    return p.numFaces();
  }
  const Eigen::Vector3d&
  vertex (int v) const
  {
    return p.vertices[v];
  }
  const Eigen::Vector3i&
  face (int f) const
  {
    return p.faces[f];
  }
  const Eigen::Vector3i&
  faceEdges (int f) const
  {
    return p.face_edges[f];
  }
  const int*
  vfBegin (int v) const
  {
    return p.vf_data.data() + p.vf_offsets[v];
  }
  const int*
  vfEnd (int v) const
  {
    return p.vf_data.data() + p.vf_offsets[v + 1];
  }
  int
  oppositeFace (int e, int f) const
  {
    return p.oppositeFace (e, f);
  }
};

/// Local index k of the edge (corner k -> corner k+1) of face fv joining p and q, or
/// -1.
inline int
localEdge (const Eigen::Vector3i& fv, int p, int q)
{
  for (int k = 0; k < 3; ++k) {
    const int x = fv[k], y = fv[(k + 1) % 3];
    if ((x == p && y == q) || (x == q && y == p))
      return k;
  }
  return -1;
}

template <typename Adapter>
bool
collectOneRing (const Adapter& m,
                int source,
                std::vector<std::uint8_t>& mark,
                std::vector<int>& src,
                std::vector<double>& val)
{
  src.clear();
  val.clear();
  mark.assign (m.numVertices(), 0);
  src.push_back (source);
  val.push_back (0.0);
  mark[source] = 1;
  const Eigen::Vector3d& c = m.vertex (source);
  for (const int* f = m.vfBegin (source); f != m.vfEnd (source); ++f)
    for (int k = 0; k < 3; ++k) {
      const int x = m.face (*f)[k];
      if (mark[x])
        continue;
      mark[x] = 1;
      src.push_back (x);
      val.push_back ((m.vertex (x) - c).norm());
    }
  return true;
}

} // namespace

double
FastMarching::triangleUpdate (double t_a, double t_b, double a, double b, double cos_c)
{
  if (t_a > t_b) {
    std::swap (t_a, t_b);
    std::swap (a, b);
  }
  const double edge = std::min (t_a + b, t_b + a);
  if (!std::isfinite (t_b) || !(cos_c >= 0.0))
    return edge;
  const double u = t_b - t_a;
  const double sin2 = std::max (0.0, 1.0 - cos_c * cos_c);
  const double qa = a * a + b * b - 2.0 * a * b * cos_c;
  const double qb = 2.0 * b * u * (a * cos_c - b);
  const double qc = b * b * (u * u - a * a * sin2);
  const double disc = qb * qb - 4.0 * qa * qc;
  if (!(qa > 0.0) || !(disc >= 0.0))
    return edge;
  const double t = (-qb + std::sqrt (disc)) / (2.0 * qa);
  if (u < t) {
    // Causality: the upwind direction lies inside the face, i.e. a cos C < b (t - u) /
    // t < a / cos C.
    const double q = b * (t - u) / t;
    if (a * cos_c < q && q * cos_c < a)
      return std::min (edge, t_a + t);
  }
  return edge;
}

double
FastMarching::pointSourceUpdate (
    double t_a, double t_b, double a, double b, double cos_c)
{
  if (!std::isfinite (t_a) || !std::isfinite (t_b) || !(a > 0.0) || !(b > 0.0))
    return triangleUpdate (t_a, t_b, a, b, cos_c);
  const double sin_c = std::sqrt (std::max (0.0, 1.0 - cos_c * cos_c));
  const Eigen::Vector2d pa (b, 0.0), pb (a * cos_c, a * sin_c);
  const Eigen::Vector2d ab = pb - pa;
  const double c = ab.norm();
  if (!(c > 0.0))
    return triangleUpdate (t_a, t_b, a, b, cos_c);
  // S = A + x u + y n: x along AB from A, y >= 0 away from C.
  const double x = (t_a * t_a - t_b * t_b + c * c) / (2.0 * c);
  const double y2 = t_a * t_a - x * x;
  if (!(y2 >= 0.0))
    return triangleUpdate (t_a, t_b, a, b, cos_c);
  const Eigen::Vector2d u = ab / c;
  Eigen::Vector2d n (-u.y(), u.x());
  if (n.dot (pa) < 0.0) // n must point away from C (the origin), i.e. along A's side
    n = -n;
  const Eigen::Vector2d s = pa + x * u + std::sqrt (y2) * n;
  // SC crosses the segment AB where A + lambda (B - A) = mu S: lambda in [0, 1], with a
  // margin, since on regular meshes the ray from the source often runs exactly through
  // A or B; there |SC| equals the edge update, so the margin changes no value, but
  // without it round-off would pick the plane-wave update on one side of a symmetry
  // and not on the other.
  constexpr double kMargin = 1e-9;
  const double den = ab.x() * s.y() - ab.y() * s.x();
  if (den == 0.0)
    return triangleUpdate (t_a, t_b, a, b, cos_c);
  const double lambda = -(pa.x() * s.y() - pa.y() * s.x()) / den;
  if (!(lambda >= -kMargin && lambda <= 1.0 + kMargin))
    return triangleUpdate (t_a, t_b, a, b, cos_c);
  return std::min (s.norm(), std::min (t_a + b, t_b + a));
}

template <typename MeshAdapter>
const FastMarching::VirtualEdge&
FastMarching::virtualEdge (const MeshAdapter& m, int face, int k)
{
  const int key = 3 * face + k;
  if (cache_stamp_[key] == epoch_)
    return cache_[key];
  cache_stamp_[key] = epoch_;
  VirtualEdge& ve = cache_[key];
  ve.d = -1;
  const Eigen::Vector3i& f0 = m.face (face);
  const int c = f0[k], va = f0[(k + 1) % 3], vb = f0[(k + 2) % 3];
  // 2-D frame of the face: C at the origin, A on the +x axis, B in the upper half
  // plane.
  const Eigen::Vector3d& pc = m.vertex (c);
  const Eigen::Vector3d ca = m.vertex (va) - pc, cb = m.vertex (vb) - pc;
  const double b = ca.norm(), a = cb.norm();
  if (!(a > 0.0) || !(b > 0.0))
    return ve;
  const double cos_c = ca.dot (cb) / (a * b);
  const double sin_c = std::sqrt (std::max (0.0, 1.0 - cos_c * cos_c));
  const Eigen::Vector2d A2 (b, 0.0), B2 (a * cos_c, a * sin_c);
  int cur = face, p = va, q = vb;
  Eigen::Vector2d P2 = A2, Q2 = B2;
  for (int step = 0; step < settings_.max_unfold_steps; ++step) {
    const Eigen::Vector3i& fv = m.face (cur);
    const int j = localEdge (fv, p, q);
    if (j < 0)
      break;
    const int g = m.oppositeFace (m.faceEdges (cur)[j], cur);
    if (g < 0)
      break; // boundary or non-manifold edge: give up, as ITK does
    const Eigen::Vector3i& gv = m.face (g);
    const int r = (gv[0] != p && gv[0] != q)
                      ? gv[0]
                      : ((gv[1] != p && gv[1] != q) ? gv[1] : gv[2]);
    if (r == c)
      break;
    // Unfold r across (p, q), away from C.
    const double rp2 = (m.vertex (r) - m.vertex (p)).squaredNorm();
    const double rq2 = (m.vertex (r) - m.vertex (q)).squaredNorm();
    const Eigen::Vector2d d = Q2 - P2;
    const double len = d.norm();
    if (!(len > 0.0))
      break;
    const Eigen::Vector2d u = d / len;
    const double along = (rp2 - rq2 + len * len) / (2.0 * len);
    const double perp = std::sqrt (std::max (0.0, rp2 - along * along));
    Eigen::Vector2d nrm (-u.y(), u.x());
    if (nrm.dot (-P2) > 0.0)
      nrm = -nrm;
    const Eigen::Vector2d R2 = P2 + along * u + perp * nrm;
    const double dA = R2.dot (A2), dB = R2.dot (B2);
    if (dA >= 0.0 && dB >= 0.0) {
      // R lies in the section between the perpendiculars to CA and CB: the virtual edge
      // CR splits the obtuse angle into two non-obtuse ones.
      const double cd = R2.norm();
      if (!(cd > 0.0))
        break;
      ve.d = r;
      ve.cd = cd;
      ve.cos_ad = dA / (cd * b);
      ve.cos_db = dB / (cd * a);
      return ve;
    }
    if (dA < 0.0) { // R beyond the perpendicular to CA: the section crosses edge (P, R)
      q = r;
      Q2 = R2;
    }
    else { // beyond the perpendicular to CB: the section crosses edge (R, Q)
      p = r;
      P2 = R2;
    }
    cur = g;
  }
  return ve;
}

template <typename MeshAdapter>
double
FastMarching::obtuseUpdate (
    const MeshAdapter& m, int face, int k, double t_a, double t_b, double a, double b)
{
  // Corner k = C of `face`; A = corner k+1, B = corner k+2 (t_a, t_b: +inf when not
  // final yet).
  const double edge = std::min (t_a + b, t_b + a);
  const VirtualEdge& ve = virtualEdge (m, face, k);
  if (ve.d < 0 || !std::isfinite (distance_[ve.d])) {
    ++stats_.unfold_fallback;
    return edge;
  }
  ++stats_.unfold_success;
  // D's value may still be tentative: it is then an upper bound, and the update is
  // monotone, so the candidate is an upper bound too; it is recomputed when A or B is
  // accepted later.
  const double t_d = distance_[ve.d];
  const double v1 = faceUpdate (t_a, t_d, ve.cd, b, ve.cos_ad); // (A, D, C): |CD|, |CA|
  const double v2 = faceUpdate (t_d, t_b, a, ve.cd, ve.cos_db); // (D, B, C): |CB|, |CD|
  return std::min (edge, std::min (v1, v2));
}

template <typename MeshAdapter>
bool
FastMarching::run (const MeshAdapter& m,
                   const int* sources,
                   const double* values,
                   int num_sources,
                   double stop_distance,
                   std::vector<double>& distance,
                   std::string* error)
{
  const int n = m.numVertices();
  stats_ = FastMarchingStats();
  distance.assign (n, kInf);
  if (std::isnan (stop_distance)) {
    setError (error, "fast marching: the stop distance is NaN");
    return false;
  }
  if (num_sources <= 0) {
    setError (error, "fast marching: no source");
    return false;
  }
  state_.assign (n, kFar);
  heap_.clear();
  accepted_.clear();
  distance_ = distance.data();
  const std::size_t corners = 3 * static_cast<std::size_t> (m.numFaces());
  if (cache_stamp_.size() < corners) {
    cache_stamp_.assign (corners, 0u);
    cache_.resize (corners);
    epoch_ = 0;
  }
  if (++epoch_ == 0) {
    std::fill (cache_stamp_.begin(), cache_stamp_.end(), 0u);
    epoch_ = 1;
  }
  for (int i = 0; i < num_sources; ++i) {
    const int s = sources[i];
    if (s < 0 || s >= n) {
      setError (error,
                "fast marching: source " + std::to_string (s) + " out of range [0, " +
                    std::to_string (n) + ")");
      distance.assign (n, kInf);
      return false;
    }
    if (!(values[i] >= 0.0) || !std::isfinite (values[i])) {
      setError (error,
                "fast marching: the initial value of source " + std::to_string (s) +
                    " is negative or not finite");
      distance.assign (n, kInf);
      return false;
    }
    if (values[i] < distance[s]) {
      distance[s] = values[i];
      state_[s] = kTrial | kFrozen;
      heap_.emplace_back (values[i], s);
    }
  }
  const auto cmp = std::greater<std::pair<double, int>>();
  std::make_heap (heap_.begin(), heap_.end(), cmp);
  const bool unfold = settings_.unfold_obtuse && settings_.max_unfold_steps > 0;

  while (!heap_.empty()) {
    std::pop_heap (heap_.begin(), heap_.end(), cmp);
    const std::pair<double, int> top = heap_.back();
    heap_.pop_back();
    const int v = top.second;
    if ((state_[v] & 3) == kFinal || top.first != distance[v])
      continue; // stale entry (lazy deletion)
    if (top.first > stop_distance) {
      distance[v] = kInf; // no longer in the heap, so reset here
      break;
    }
    state_[v] = static_cast<std::uint8_t> (kFinal | (state_[v] & kFrozen));
    ++stats_.accepted;
    accepted_.push_back (v);
    const double t_v = distance[v];
    const Eigen::Vector3d& pv = m.vertex (v);
    for (const int* fp = m.vfBegin (v); fp != m.vfEnd (v); ++fp) {
      const int f = *fp;
      const Eigen::Vector3i& fv = m.face (f);
      const int kv = fv[0] == v ? 0 : (fv[1] == v ? 1 : 2);
      for (int side = 1; side <= 2; ++side) {
        // z = the corner to update, w = the third corner.
        const int kz = (kv + side) % 3, kw = (kv + 3 - side) % 3;
        const int z = fv[kz], w = fv[kw];
        if (state_[z] & (kFinal | kFrozen))
          continue;
        const Eigen::Vector3d& pz = m.vertex (z);
        const bool w_final = (state_[w] & 3) == kFinal;
        const Eigen::Vector3d cv = pv - pz;
        double candidate;
        if (w_final || unfold) {
          const Eigen::Vector3d cw = m.vertex (w) - pz;
          const double lv = cv.norm(), lw = cw.norm();
          const double cos_c = cv.dot (cw) / (lv * lw);
          const double t_w = w_final ? distance[w] : kInf;
          if (cos_c < 0.0 && unfold) {
            // Obtuse corner: the virtual triangles need only one of v, w (and D), so
            // this runs as soon as either is accepted: with A downwind of C the face
            // (A, B, C) is never complete in time.
            ++stats_.obtuse_updates;
            if (kz == (kv + 2) % 3) // v = corner kz+1 = "A", w = corner kz+2 = "B"
              candidate = obtuseUpdate (m, f, kz, t_v, t_w, lw, lv);
            else
              candidate = obtuseUpdate (m, f, kz, t_w, t_v, lv, lw);
          }
          else if (w_final) {
            ++stats_.face_updates;
            candidate = faceUpdate (t_v, t_w, lw, lv, cos_c);
          }
          else
            candidate = t_v + lv;
        }
        else
          candidate = t_v + cv.norm();
        if (candidate < distance[z]) {
          distance[z] = candidate;
          state_[z] = kTrial;
          heap_.emplace_back (candidate, z);
          std::push_heap (heap_.begin(), heap_.end(), cmp);
        }
      }
    }
  }
  // Only final values are returned: tentative values beyond the stop are upper bounds,
  // not distances.
  // Trial vertices are exactly those in the heap (a vertex enters it whenever it
  // becomes or improves as trial), so the reset touches the front, not the mesh.
  for (const auto& entry : heap_)
    if ((state_[entry.second] & 3) != kFinal)
      distance[entry.second] = kInf;
  return true;
}

bool
FastMarching::compute (const mesh::TriangleMesh& mesh,
                       int source,
                       double stop_distance,
                       std::vector<double>& distance,
                       std::string* error)
{
  if (source < 0 || source >= mesh.numVertices()) {
    distance.assign (mesh.numVertices(), kInf);
    setError (error,
              "fast marching: source " + std::to_string (source) + " out of range");
    return false;
  }
  TriangleMeshAdapter adapter{mesh};
  collectOneRing (adapter, source, state_, src_scratch_, val_scratch_);
  return run (adapter,
              src_scratch_.data(),
              val_scratch_.data(),
              static_cast<int> (src_scratch_.size()),
              stop_distance,
              distance,
              error);
}

bool
FastMarching::compute (const RefinedPatch& patch,
                       int source,
                       double stop_distance,
                       std::vector<double>& distance,
                       std::string* error)
{
  if (source < 0 || source >= patch.numVertices() ||
      static_cast<int> (patch.vf_offsets.size()) != patch.numVertices() + 1) {
    distance.assign (patch.numVertices(), kInf);
    setError (
        error,
        "fast marching: source out of range or patch without vertex->face adjacency");
    return false;
  }
  PatchAdapter adapter{patch};
  collectOneRing (adapter, source, state_, src_scratch_, val_scratch_);
  return run (adapter,
              src_scratch_.data(),
              val_scratch_.data(),
              static_cast<int> (src_scratch_.size()),
              stop_distance,
              distance,
              error);
}

bool
FastMarching::compute (const mesh::TriangleMesh& mesh,
                       const std::vector<int>& sources,
                       const std::vector<double>& initial_values,
                       double stop_distance,
                       std::vector<double>& distance,
                       std::string* error)
{
  if (sources.size() != initial_values.size()) {
    distance.assign (mesh.numVertices(), kInf);
    setError (error, "fast marching: sources and initial values differ in size");
    return false;
  }
  return run (TriangleMeshAdapter{mesh},
              sources.data(),
              initial_values.data(),
              static_cast<int> (sources.size()),
              stop_distance,
              distance,
              error);
}

bool
FastMarching::compute (const RefinedPatch& patch,
                       const std::vector<int>& sources,
                       const std::vector<double>& initial_values,
                       double stop_distance,
                       std::vector<double>& distance,
                       std::string* error)
{
  if (sources.size() != initial_values.size() ||
      static_cast<int> (patch.vf_offsets.size()) != patch.numVertices() + 1) {
    distance.assign (patch.numVertices(), kInf);
    setError (error,
              "fast marching: sources/values differ in size or patch without "
              "vertex->face adjacency");
    return false;
  }
  return run (PatchAdapter{patch},
              sources.data(),
              initial_values.data(),
              static_cast<int> (sources.size()),
              stop_distance,
              distance,
              error);
}

} // namespace geodesic
} // namespace pcl_mchmm
