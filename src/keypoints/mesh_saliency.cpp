// Multi-scale mesh-saliency keypoints (method.md §2.3).
//
// Fast filter. A Gaussian sum over a connected ball of radius 2 sigma touches
// O((sigma / mr)^2) vertices; on david0 (mr 0.47, edges 0.02 .. 2.3) the widest default
// filter (sigma = 8 eps = 11.3, support 22.5) reaches ~10^4 vertices per ball (brute
// force: ~11 s per filter, one thread). Instead, for each distinct
// filter sigma the vertices are grouped into clusters of spacing h = ratio * sigma
// (greedy Poisson-disk samples in vertex order, each vertex joins its nearest sample
// among the balls that reached it), and each cluster stores its weight W, centroid c
// and second moment C = sum w (x - c)(x - c)^T. With u = c - v, delta = x - c,
// expanding exp(-|u + delta|^2 / 2 s^2) to second order in delta gives
//   sum w K       ~ K(u) [W - tr C / 2 s^2 + u^T C u / 2 s^4]        =: K(u) beta
//   sum w (x-v) K ~ K(u) [u beta - C u / s^2]
// (the first-order term vanishes about the centroid). A cluster straddling the support
// sphere |x - v| = 2 s contributes the fraction of its radial spread inside it (linear
// ramp over +-sqrt(3) sd of the cluster along u, the sd of a uniform distribution), and
// clusters are walked by BFS over the cluster adjacency graph from v's own cluster
// (expanding only clusters whose centroid is inside the ball), which keeps the
// connected-ball semantics. Cost per vertex and filter is ~ (2 / ratio)^2 pi clusters,
// independent of sigma. Where edges are longer than h clusters are single vertices (C =
// 0), and the sums there are exact: TOSCA meshes mix edge lengths from 0.02 to 2.3
// (david0), so a global "sigma vs mr" switch would not do. Measured error against brute
// force: test_mesh_saliency.cpp (FastFilter.*).
//
// TOSCA calibration: the table in SaliencySettings (mesh_saliency.h), produced by
// bench_keypoints --calibration.

#include <pcl_mchmm/keypoints/mesh_saliency.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>
#include <utility>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_mchmm {
namespace keypoints {

namespace {

using mesh::CSRAdjacency;
using mesh::TriangleMesh;

void
setError (std::string* error, const std::string& message)
{
  if (error != nullptr)
    *error = message;
}

int
clampThreads (int n)
{
  return std::max (1, n);
}

/// Visit marks with epochs, so that repeated BFS queries need no clearing.
struct Stamps {
  std::vector<unsigned> mark;
  unsigned epoch = 0;
  explicit Stamps (std::size_t n) : mark (n, 0u) {}
  void
  next ()
  {
    if (++epoch == 0) {
      std::fill (mark.begin(), mark.end(), 0u);
      epoch = 1;
    }
  }
  bool
  visit (int i)
  {
    if (mark[i] == epoch)
      return false;
    mark[i] = epoch;
    return true;
  }
};

/// Per-vertex weights of the Gaussian sums.
std::vector<double>
vertexWeights (const TriangleMesh& mesh, bool area_weighted)
{
  if (area_weighted)
    return mesh.vertexAreas();
  std::vector<double> w (mesh.numVertices(), 1.0);
  // Isolated vertices belong to no surface: no weight either way.
  for (int v = 0; v < mesh.numVertices(); ++v)
    if (mesh.vertexFaces().degree (v) == 0)
      w[v] = 0.0;
  return w;
}

/** One filter's summation units: either the vertices themselves (exact) or clusters. */
struct ClusterLevel {
  bool exact = true;
  std::vector<int> label; ///< vertex -> cluster (empty when exact: identity)
  std::vector<Eigen::Vector3d> centroid;
  std::vector<double> weight;
  std::vector<std::array<double, 6>> moment; ///< xx xy xz yy yz zz about the centroid
  std::vector<double> trace;
  CSRAdjacency adjacency; ///< cluster graph (unused when exact)
};

/** A cluster as seen from one query group (contiguous copy). */
struct Candidate {
  Eigen::Vector3d centroid;
  std::array<double, 6> moment;
  double weight, trace;
  double inner2; ///< (radius - ramp bound)^2, or -1: inside without a ramp check
  double outer2; ///< (radius + ramp bound)^2: beyond it the cluster contributes nothing
};

/// Relative tolerances under which two squared distances, or two saliency values, count
/// as tied when SaliencySettings::break_rounding_ties is set: ties are then broken by
/// vertex order instead of by rounding, so that rotated copies of a mesh get the same
/// keypoints. Rotating a TOSCA mesh moves squared distances by ~1e-15 relative and the
/// saliency by up to 3e-13 (cat0), hence the margins.
constexpr double kDistanceTieTolerance = 1e-12;
constexpr double kTieTolerance = 1e-9;

/** Saliency values in [0, 1] rounded to kTieTolerance (unchanged when `quantize` is
 * false), for comparisons only. */
std::vector<double>
tieQuantized (const std::vector<double>& value, bool quantize)
{
  if (!quantize)
    return value;
  std::vector<double> out (value.size());
  for (std::size_t i = 0; i < value.size(); ++i)
    out[i] = std::round (value[i] / kTieTolerance) * kTieTolerance;
  return out;
}

/** Greedy Poisson-disk clusters of spacing h; see the file comment. Serial and
 * deterministic (vertex order). */
void
buildClusters (const TriangleMesh& mesh,
               const std::vector<double>& w,
               double h,
               bool break_ties,
               ClusterLevel& level)
{
  const double keep = break_ties ? 1.0 - kDistanceTieTolerance : 1.0;
  const int n = mesh.numVertices();
  const CSRAdjacency& adj = mesh.vertexNeighbors();
  const auto& p = mesh.vertices();
  level.exact = false;
  level.label.assign (n, -1);
  std::vector<double> best (n, std::numeric_limits<double>::infinity());
  std::vector<int> samples;
  Stamps stamps (n);
  std::vector<int> queue;
  const double h2 = h * h;
  for (int s = 0; s < n; ++s) {
    if (level.label[s] >= 0)
      continue;
    const int id = static_cast<int> (samples.size());
    samples.push_back (s);
    stamps.next();
    stamps.visit (s);
    queue.assign (1, s);
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const int x = queue[q];
      const double d2 = (p[x] - p[s]).squaredNorm();
      // The earlier sample keeps a vertex unless the new one is clearly nearer: mirror
      // twins (TOSCA's meshes are symmetric) are equidistant up to rounding, and
      // letting rounding decide would change the clusters, hence the saliency, when
      // the mesh is rotated.
      if (d2 < best[x] * keep) {
        best[x] = d2;
        level.label[x] = id;
      }
      for (const int* y = adj.begin (x); y != adj.end (x); ++y)
        if (stamps.visit (*y) && (p[*y] - p[s]).squaredNorm() <= h2)
          queue.push_back (*y);
    }
  }
  const int m = static_cast<int> (samples.size());
  // Moments in two passes (about the sample, then about the centroid) for accuracy.
  std::vector<Eigen::Vector3d> first (m, Eigen::Vector3d::Zero());
  level.weight.assign (m, 0.0);
  for (int x = 0; x < n; ++x) {
    const int c = level.label[x];
    level.weight[c] += w[x];
    first[c] += w[x] * (p[x] - p[samples[c]]);
  }
  level.centroid.resize (m);
  for (int c = 0; c < m; ++c)
    level.centroid[c] =
        level.weight[c] > 0.0
            ? Eigen::Vector3d (p[samples[c]] + first[c] / level.weight[c])
            : p[samples[c]];
  level.moment.assign (m, std::array<double, 6>{0, 0, 0, 0, 0, 0});
  for (int x = 0; x < n; ++x) {
    const int c = level.label[x];
    const Eigen::Vector3d d = p[x] - level.centroid[c];
    auto& mo = level.moment[c];
    mo[0] += w[x] * d.x() * d.x();
    mo[1] += w[x] * d.x() * d.y();
    mo[2] += w[x] * d.x() * d.z();
    mo[3] += w[x] * d.y() * d.y();
    mo[4] += w[x] * d.y() * d.z();
    mo[5] += w[x] * d.z() * d.z();
  }
  level.trace.resize (m);
  for (int c = 0; c < m; ++c)
    level.trace[c] = level.moment[c][0] + level.moment[c][3] + level.moment[c][5];
  // Cluster graph: clusters joined by at least one mesh edge.
  std::vector<std::pair<int, int>> pairs;
  pairs.reserve (2 * static_cast<std::size_t> (mesh.numEdges()) / 4);
  for (const auto& e : mesh.edges()) {
    const int a = level.label[e[0]], b = level.label[e[1]];
    if (a != b) {
      pairs.emplace_back (a, b);
      pairs.emplace_back (b, a);
    }
  }
  std::sort (pairs.begin(), pairs.end());
  pairs.erase (std::unique (pairs.begin(), pairs.end()), pairs.end());
  level.adjacency.offsets.assign (m + 1, 0);
  for (const auto& pr : pairs)
    ++level.adjacency.offsets[pr.first + 1];
  std::partial_sum (level.adjacency.offsets.begin(),
                    level.adjacency.offsets.end(),
                    level.adjacency.offsets.begin());
  level.adjacency.data.resize (pairs.size());
  for (std::size_t i = 0; i < pairs.size(); ++i)
    level.adjacency.data[i] =
        pairs[i].second; // sorted by first, so rows are contiguous
}

/** exp(x) for x <= 0 to ~1e-15 relative: Cody-Waite reduction and a degree-11 Taylor
 * polynomial. About 3x faster than std::exp here, platform-independent and
 * deterministic. */
inline double
negExp (double x)
{
  if (x < -700.0)
    return 0.0;
  const double t = x * 1.4426950408889634;
  const int k = static_cast<int> (t - 0.5); // round half down; t <= 0
  const double r = (x - k * 6.93145751953125e-1) - k * 1.42860682030941723212e-6;
  double p = 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  const std::uint64_t bits = static_cast<std::uint64_t> (k + 1023)
                             << 52; // 2^k, k >= -1010
  double scale;
  std::memcpy (&scale, &bits, sizeof scale);
  return p * scale;
}

/** Offsets g(v, sigma) - v for every vertex (see the file comment). */
void
filterOffsets (const TriangleMesh& mesh,
               const std::vector<double>& w,
               double sigma,
               double cluster_spacing_ratio,
               int num_threads,
               std::vector<Eigen::Vector3d>& offsets,
               const ClusterLevel* prebuilt = nullptr)
{
  const int n = mesh.numVertices();
  const auto& p = mesh.vertices();
  const double radius = 2.0 * sigma;
  const double r2 = radius * radius;
  const double inv_s2 = 1.0 / (sigma * sigma);
  const double inv_2s2 = 0.5 * inv_s2;
  offsets.assign (n, Eigen::Vector3d::Zero());

  if (!(cluster_spacing_ratio > 0.0)) {
    // Exact: one connected-ball BFS per vertex.
    const CSRAdjacency& adj = mesh.vertexNeighbors();
#pragma omp parallel num_threads(clampThreads(num_threads))
    {
      Stamps stamps (n);
      std::vector<int> queue;
#pragma omp for schedule(dynamic, 256)
      for (int v = 0; v < n; ++v) {
        double sum_w = 0.0;
        Eigen::Vector3d sum_x = Eigen::Vector3d::Zero();
        stamps.next();
        stamps.visit (v);
        queue.assign (1, v);
        for (std::size_t q = 0; q < queue.size(); ++q) {
          const int x = queue[q];
          const Eigen::Vector3d u = p[x] - p[v];
          const double d2 = u.squaredNorm();
          if (d2 > r2)
            continue;
          const double k = w[x] * negExp (-d2 * inv_2s2);
          sum_w += k;
          sum_x += k * u;
          for (const int* y = adj.begin (x); y != adj.end (x); ++y)
            if (stamps.visit (*y))
              queue.push_back (*y);
        }
        if (sum_w > 0.0)
          offsets[v] = sum_x / sum_w;
      }
    }
    return;
  }

  ClusterLevel own;
  if (prebuilt == nullptr)
    buildClusters (mesh, w, cluster_spacing_ratio * sigma, false, own);
  const ClusterLevel& level = prebuilt != nullptr ? *prebuilt : own;
  const int m = static_cast<int> (level.weight.size());
  // Members of each cluster: the query groups.
  std::vector<int> member_offsets (m + 1, 0), members (n);
  for (int v = 0; v < n; ++v)
    ++member_offsets[level.label[v] + 1];
  std::partial_sum (
      member_offsets.begin(), member_offsets.end(), member_offsets.begin());
  {
    std::vector<int> cursor (member_offsets.begin(), member_offsets.end() - 1);
    for (int v = 0; v < n; ++v)
      members[cursor[level.label[v]]++] = v;
  }
  std::vector<double> ramp_bound (m, 0.0);
  // Upper bound of the ramp half-width sqrt(3 u^T C u / |u|^2 W) <= sqrt(3 tr C / W).
  for (int c = 0; c < m; ++c)
    ramp_bound[c] = level.weight[c] > 0.0
                        ? std::sqrt (3.0 * level.trace[c] / level.weight[c])
                        : 0.0;
  const CSRAdjacency& adj = level.adjacency;

#pragma omp parallel num_threads(clampThreads(num_threads))
  {
    Stamps stamps (m);
    std::vector<int> queue;
    std::vector<Candidate> cand;
#pragma omp for schedule(dynamic, 16)
    for (int g = 0; g < m; ++g) {
      // Candidate clusters for every member of group g: BFS over the cluster graph,
      // expanding clusters whose centroid lies in the group centroid's ball; the
      // unexpanded ring around it (one spacing, >= the group radius, further) covers
      // the members' offsets. Expanding to radius + group radius would bridge more gaps
      // between nearby parts (fingers) than the members' own balls do.
      const Eigen::Vector3d& cg = level.centroid[g];
      const double reach2 = r2;
      stamps.next();
      stamps.visit (g);
      queue.assign (1, g);
      for (std::size_t q = 0; q < queue.size(); ++q) {
        const int c = queue[q];
        if ((level.centroid[c] - cg).squaredNorm() > reach2)
          continue;
        for (const int* y = adj.begin (c); y != adj.end (c); ++y)
          if (stamps.visit (*y))
            queue.push_back (*y);
      }
      // Gather the candidates contiguously: every member walks them.
      const std::size_t nc = queue.size();
      cand.resize (nc);
      for (std::size_t j = 0; j < nc; ++j) {
        const int c = queue[j];
        Candidate& cd = cand[j];
        cd.centroid = level.centroid[c];
        cd.moment = level.moment[c];
        cd.weight = level.weight[c];
        cd.trace = level.trace[c];
        const double inner = radius - ramp_bound[c], outer = radius + ramp_bound[c];
        cd.inner2 = inner > 0.0 ? inner * inner : -1.0;
        cd.outer2 = outer * outer;
      }
      for (int k = member_offsets[g]; k < member_offsets[g + 1]; ++k) {
        const int v = members[k];
        const Eigen::Vector3d pv = p[v];
        double sum_w = 0.0;
        Eigen::Vector3d sum_x = Eigen::Vector3d::Zero();
        for (const Candidate& cd : cand) {
          const Eigen::Vector3d u = cd.centroid - pv;
          const double d2 = u.squaredNorm();
          if (d2 > cd.outer2)
            continue;
          const double wc = cd.weight;
          const auto& mo = cd.moment;
          const Eigen::Vector3d cu (mo[0] * u.x() + mo[1] * u.y() + mo[2] * u.z(),
                                    mo[1] * u.x() + mo[3] * u.y() + mo[4] * u.z(),
                                    mo[2] * u.x() + mo[4] * u.y() + mo[5] * u.z());
          const double ucu = u.dot (cu);
          // Fraction of the cluster inside the support sphere, from its spread along u.
          double fraction = 1.0;
          if (!(d2 <= cd.inner2)) {
            const double half_width =
                d2 > 0.0 && wc > 0.0 ? std::sqrt (3.0 * std::max (ucu, 0.0) / (d2 * wc))
                                     : 0.0;
            if (half_width > 0.0)
              fraction = std::clamp (
                  0.5 + (radius - std::sqrt (d2)) / (2.0 * half_width), 0.0, 1.0);
            else
              fraction = d2 <= r2 ? 1.0 : 0.0;
          }
          if (fraction <= 0.0)
            continue;
          const double e = fraction * negExp (-d2 * inv_2s2);
          const double beta = wc - cd.trace * inv_2s2 + ucu * inv_2s2 * inv_s2;
          sum_w += e * beta;
          sum_x += e * (beta * u - inv_s2 * cu);
        }
        if (sum_w > 0.0)
          offsets[v] = sum_x / sum_w;
      }
    }
  }
}

/** True when `value[v]` beats every eligible vertex of the connected ball N(v, radius)
 * (ties: the lower index wins). Early exit; the 1-ring is checked first. */
bool
isLocalMax (const TriangleMesh& mesh,
            const std::vector<double>& value,
            const std::vector<char>& eligible,
            int v,
            double radius,
            Stamps& stamps,
            std::vector<int>& queue)
{
  const CSRAdjacency& adj = mesh.vertexNeighbors();
  const auto& p = mesh.vertices();
  const double r2 = radius * radius;
  const double mine = value[v];
  auto beaten = [&] (int u) {
    return eligible[u] && (value[u] > mine || (value[u] == mine && u < v));
  };
  for (const int* u = adj.begin (v); u != adj.end (v); ++u)
    if ((p[*u] - p[v]).squaredNorm() <= r2 && beaten (*u))
      return false;
  stamps.next();
  stamps.visit (v);
  queue.assign (1, v);
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const int x = queue[q];
    for (const int* u = adj.begin (x); u != adj.end (x); ++u) {
      if (!stamps.visit (*u) || (p[*u] - p[v]).squaredNorm() > r2)
        continue;
      if (beaten (*u))
        return false;
      queue.push_back (*u);
    }
  }
  return true;
}

/** Connected ball N(seed, radius), seed first. */
void
collectBall (const TriangleMesh& mesh,
             int seed,
             double radius,
             Stamps& stamps,
             std::vector<int>& out)
{
  const CSRAdjacency& adj = mesh.vertexNeighbors();
  const auto& p = mesh.vertices();
  const double r2 = radius * radius;
  stamps.next();
  stamps.visit (seed);
  out.assign (1, seed);
  for (std::size_t q = 0; q < out.size(); ++q)
    for (const int* u = adj.begin (out[q]); u != adj.end (out[q]); ++u)
      if (stamps.visit (*u) && (p[*u] - p[seed]).squaredNorm() <= r2)
        out.push_back (*u);
}

/** Per-vertex flags of `value`'s local maxima among eligible vertices (parallel). */
std::vector<char>
localMaxima (const TriangleMesh& mesh,
             const std::vector<double>& value,
             const std::vector<char>& eligible,
             double radius,
             double min_value,
             int num_threads)
{
  const int n = mesh.numVertices();
  std::vector<char> flag (n, 0);
#pragma omp parallel num_threads(clampThreads(num_threads))
  {
    Stamps stamps (n);
    std::vector<int> queue;
#pragma omp for schedule(dynamic, 1024)
    for (int v = 0; v < n; ++v)
      if (eligible[v] && value[v] >= min_value && mesh.vertexFaces().degree (v) > 0)
        flag[v] = isLocalMax (mesh, value, eligible, v, radius, stamps, queue) ? 1 : 0;
  }
  return flag;
}

/** eligible[v] = edge-path distance from v to the mesh boundary >= margin (Dijkstra).
 */
std::vector<char>
borderEligibility (const TriangleMesh& mesh, double margin)
{
  const int n = mesh.numVertices();
  std::vector<char> eligible (n, 1);
  if (mesh.diagnostics().boundary_edges == 0 || !(margin > 0.0))
    return eligible;
  std::vector<double> dist (n, std::numeric_limits<double>::infinity());
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;
  for (int v = 0; v < n; ++v)
    if (mesh.isBoundaryVertex (v)) {
      dist[v] = 0.0;
      heap.emplace (0.0, v);
    }
  const CSRAdjacency& adj = mesh.vertexNeighbors();
  const auto& p = mesh.vertices();
  while (!heap.empty()) {
    const auto [d, v] = heap.top();
    heap.pop();
    if (d > dist[v])
      continue;
    for (const int* u = adj.begin (v); u != adj.end (v); ++u) {
      const double nd = d + (p[*u] - p[v]).norm();
      if (nd < dist[*u] && nd < margin) {
        dist[*u] = nd;
        heap.emplace (nd, *u);
      }
    }
  }
  for (int v = 0; v < n; ++v)
    eligible[v] = dist[v] >= margin ? 1 : 0;
  return eligible;
}

bool
positiveFinite (double x)
{
  return std::isfinite (x) && x > 0.0;
}

bool
validate (const TriangleMesh& mesh, const SaliencySettings& s, std::string* error)
{
  const std::string who = "MeshSaliencyDetector: ";
  if (mesh.empty() || mesh.numVertices() == 0) {
    setError (error, who + "the mesh is empty");
    return false;
  }
  if (!positiveFinite (mesh.boundingBoxDiagonal()) ||
      !positiveFinite (mesh.meanEdgeLength())) {
    setError (error,
              who + "the mesh has a zero or non-finite bounding-box diagonal / mean "
                    "edge length");
    return false;
  }
  if (!std::isfinite (s.diagonal)) {
    setError (error, who + "diagonal must be finite");
    return false;
  }
  if (s.scales.empty()) {
    setError (error, who + "scales is empty");
    return false;
  }
  for (double x : s.scales)
    if (!positiveFinite (x)) {
      setError (error, who + "every scale must be positive and finite");
      return false;
    }
  if (!std::isfinite (s.eps_ratio) || s.eps_ratio < 0.0 ||
      !std::isfinite (s.eps_resolution) || s.eps_resolution < 0.0 ||
      !(s.eps_ratio > 0.0 || s.eps_resolution > 0.0)) {
    setError (error,
              who + "eps_ratio and eps_resolution must be finite, >= 0 and not both 0");
    return false;
  }
  if (!std::isfinite (s.support_radius) ||
      (s.support_radius <= 0.0 && !positiveFinite (s.support_ratio))) {
    setError (
        error,
        who + "support_radius must be finite, and support_ratio > 0 when it is <= 0");
    return false;
  }
  if (!positiveFinite (s.nms_radius_ratio)) {
    setError (error, who + "nms_radius_ratio must be positive and finite");
    return false;
  }
  if (!(s.threshold >= 0.0 && s.threshold <= 1.0)) {
    setError (error, who + "threshold must be in [0, 1]");
    return false;
  }
  if (s.max_keypoints < 1) {
    setError (error, who + "max_keypoints must be >= 1");
    return false;
  }
  if (!std::isfinite (s.border_margin_ratio) || s.border_margin_ratio < 0.0) {
    setError (error, who + "border_margin_ratio must be finite and >= 0");
    return false;
  }
  if (!(s.cluster_spacing_ratio >= 0.0 && s.cluster_spacing_ratio <= 1.0)) {
    setError (error, who + "cluster_spacing_ratio must be in [0, 1]");
    return false;
  }
  if (!std::isfinite (s.coverage_density) || s.coverage_density < 0.0) {
    setError (error, who + "coverage_density must be finite and >= 0");
    return false;
  }
  if (!std::isfinite (s.min_peak_strength) || s.min_peak_strength < 0.0) {
    setError (error, who + "min_peak_strength must be finite and >= 0");
    return false;
  }
  return true;
}

} // namespace

bool
gaussianFilterPositions (const mesh::TriangleMesh& mesh,
                         double sigma,
                         std::vector<Eigen::Vector3d>& out,
                         double cluster_spacing_ratio,
                         bool area_weighted,
                         int num_threads,
                         std::string* error)
{
  out.clear();
  if (mesh.empty() || mesh.numVertices() == 0) {
    setError (error, "gaussianFilterPositions: the mesh is empty");
    return false;
  }
  if (!positiveFinite (sigma)) {
    setError (error, "gaussianFilterPositions: sigma must be positive and finite");
    return false;
  }
  if (!(cluster_spacing_ratio >= 0.0 && cluster_spacing_ratio <= 1.0)) {
    setError (error,
              "gaussianFilterPositions: cluster_spacing_ratio must be in [0, 1]");
    return false;
  }
  const std::vector<double> w = vertexWeights (mesh, area_weighted);
  filterOffsets (mesh, w, sigma, cluster_spacing_ratio, num_threads, out);
  for (int v = 0; v < mesh.numVertices(); ++v)
    out[v] += mesh.vertex (v);
  return true;
}

bool
MeshSaliencyDetector::compute (const mesh::TriangleMesh& mesh,
                               SaliencyResult& result,
                               std::string* error) const
{
  result = SaliencyResult();
  const SaliencySettings& s = settings_;
  if (!validate (mesh, s, error))
    return false;
  const int n = mesh.numVertices();
  const int threads = clampThreads (s.num_threads);
  const double diag =
      s.diagonal > 0.0 ? s.diagonal : mesh::boundingBoxDiagonal (mesh, s.diagonal_box);
  const double eps =
      std::max (s.eps_ratio * diag, s.eps_resolution * mesh.meanEdgeLength());
  const double d_k = s.support_radius > 0.0 ? s.support_radius : s.support_ratio * diag;
  result.eps = eps;
  result.support_radius = d_k;

  // Distinct filters: the coarse filter of scale i (2 s_i) is often the fine one of
  // another.
  std::vector<double> multipliers;
  for (double x : s.scales) {
    multipliers.push_back (x);
    multipliers.push_back (2.0 * x);
  }
  std::sort (multipliers.begin(), multipliers.end());
  multipliers.erase (std::unique (multipliers.begin(), multipliers.end()),
                     multipliers.end());
  const std::vector<double> w = vertexWeights (mesh, s.area_weighted);
  const auto& normals = mesh.vertexNormals();
  std::vector<std::vector<double>> normal_offset (multipliers.size());
  // The cluster builds are serial (greedy, vertex order) and independent: one per
  // thread.
  const int num_levels = static_cast<int> (multipliers.size());
  std::vector<ClusterLevel> levels (s.cluster_spacing_ratio > 0.0 ? num_levels : 0);
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
  for (int l = 0; l < static_cast<int> (levels.size()); ++l)
    buildClusters (mesh,
                   w,
                   s.cluster_spacing_ratio * multipliers[l] * eps,
                   s.break_rounding_ties,
                   levels[l]);
  std::vector<Eigen::Vector3d> offsets;
  for (std::size_t l = 0; l < multipliers.size(); ++l) {
    filterOffsets (mesh,
                   w,
                   multipliers[l] * eps,
                   s.cluster_spacing_ratio,
                   threads,
                   offsets,
                   levels.empty() ? nullptr : &levels[l]);
    normal_offset[l].resize (n);
    for (int v = 0; v < n; ++v)
      normal_offset[l][v] = normals[v].dot (offsets[v]);
  }
  auto levelOf = [&] (double m) {
    return static_cast<std::size_t> (
        std::lower_bound (multipliers.begin(), multipliers.end(), m) -
        multipliers.begin());
  };

  const std::vector<char> eligible =
      borderEligibility (mesh, s.border_margin_ratio * d_k);
  const std::size_t num_scales = s.scales.size();
  std::vector<double> total (n, 0.0), mh (n);
  result.scale_weights.assign (num_scales, 0.0);
  for (std::size_t i = 0; i < num_scales; ++i) {
    const std::vector<double>& fine = normal_offset[levelOf (s.scales[i])];
    const std::vector<double>& coarse = normal_offset[levelOf (2.0 * s.scales[i])];
    double max_m = 0.0;
    int argmax = -1;
    for (int v = 0; v < n; ++v) {
      mh[v] = std::abs (fine[v] - coarse[v]);
      if (eligible[v] && mh[v] > max_m) {
        max_m = mh[v];
        argmax = v;
      }
    }
    if (!(max_m > 0.0))
      continue; // a flat map carries no information: W_i = 0
    for (int v = 0; v < n; ++v)
      mh[v] = std::min (1.0, mh[v] / max_m);
    const std::vector<char> lm =
        localMaxima (mesh, mh, eligible, s.scales[i] * eps, 0.0, threads);
    double sum = 0.0;
    int count = 0;
    for (int v = 0; v < n; ++v)
      if (lm[v] && v != argmax) {
        sum += mh[v];
        ++count;
      }
    const double mbar = count > 0 ? sum / count : 0.0;
    const double weight = (1.0 - mbar) * (1.0 - mbar);
    result.scale_weights[i] = weight;
    for (int v = 0; v < n; ++v)
      total[v] += weight * mh[v];
  }

  double peak = 0.0;
  for (int v = 0; v < n; ++v)
    if (eligible[v])
      peak = std::max (peak, total[v]);
  result.saliency.assign (n, 0.0);
  if (!(peak > 0.0))
    return true; // flat everywhere (or no eligible vertex): no keypoints
  for (int v = 0; v < n; ++v)
    result.saliency[v] = std::min (1.0, total[v] / peak);
  result.peak_strength = peak / static_cast<double> (num_scales);
  if (result.peak_strength < s.min_peak_strength)
    return true; // every scale map is nearly uniform: nothing stands out

  // Candidates: local maxima of S within r_nms above tau, then greedy suppression so
  // that no kept point lies in another's ball (the connected ball is not symmetric).
  const double r_nms = s.nms_radius_ratio * d_k;
  // Competitors are all vertices (method.md §2.3 step 4: local maxima first, then the
  // border filter), so a salient part cut by the margin cannot leave a spurious maximum
  // on its flank just inside it.
  const std::vector<char> everyone (n, 1);
  // Values within kTieTolerance are ties, broken by vertex index (see tieQuantized).
  const std::vector<double> ranked =
      tieQuantized (result.saliency, s.break_rounding_ties);
  std::vector<char> cand =
      localMaxima (mesh, ranked, everyone, r_nms, s.threshold, threads);
  for (int v = 0; v < n; ++v)
    cand[v] = cand[v] && eligible[v];
  std::vector<int> order;
  for (int v = 0; v < n; ++v)
    if (cand[v])
      order.push_back (v);
  std::sort (order.begin(), order.end(), [&] (int a, int b) {
    const double sa = ranked[a], sb = ranked[b];
    return sa > sb || (sa == sb && a < b);
  });
  result.num_candidates = static_cast<int> (order.size());
  std::vector<char> suppressed (n, 0), is_key (n, 0);
  Stamps stamps (n);
  std::vector<int> ball;
  for (int c : order) {
    if (static_cast<int> (result.keypoints.size()) >= s.max_keypoints)
      break;
    if (suppressed[c])
      continue;
    collectBall (mesh, c, r_nms, stamps, ball);
    if (std::any_of (ball.begin(), ball.end(), [&] (int u) { return is_key[u] != 0; }))
      continue;
    result.keypoints.push_back (c);
    is_key[c] = 1;
    for (int u : ball)
      suppressed[u] = 1;
  }

  // Coverage: fill sparse views with the most salient vertices away from every
  // keypoint, until the target count per d_K^2 of eligible surface.
  if (s.coverage_density > 0.0) {
    const auto& areas = mesh.vertexAreas();
    double area = 0.0;
    for (int v = 0; v < n; ++v)
      if (eligible[v])
        area += areas[v];
    result.eligible_area = area;
    const double wanted = std::ceil (s.coverage_density * area / (d_k * d_k));
    const int target =
        static_cast<int> (std::min (static_cast<double> (s.max_keypoints), wanted));
    if (static_cast<int> (result.keypoints.size()) < target) {
      // Random sequential packing with exclusion radius r reaches about 0.7 / r^2
      // points per unit area, so r = sqrt(0.5 / density) d_K can reach the target.
      const double r_fill = std::sqrt (0.5 / s.coverage_density) * d_k;
      std::vector<char> blocked (n, 0);
      for (int k : result.keypoints) {
        collectBall (mesh, k, r_fill, stamps, ball);
        for (int u : ball)
          blocked[u] = 1;
      }
      std::vector<int> fill;
      for (int v = 0; v < n; ++v)
        if (eligible[v] && !blocked[v])
          fill.push_back (v);
      std::sort (fill.begin(), fill.end(), [&] (int a, int b) {
        const double sa = ranked[a], sb = ranked[b];
        return sa > sb || (sa == sb && a < b);
      });
      for (int c : fill) {
        if (static_cast<int> (result.keypoints.size()) >= target)
          break;
        if (blocked[c])
          continue;
        result.keypoints.push_back (c);
        ++result.num_coverage;
        collectBall (mesh, c, r_fill, stamps, ball);
        for (int u : ball)
          blocked[u] = 1;
      }
    }
  }
  return true;
}

} // namespace keypoints
} // namespace pcl_mchmm
