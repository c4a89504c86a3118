#include <pcl_mchmm/features/exponential_map_descriptor.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace pcl_mchmm {
namespace features {

namespace {

constexpr double kTwoPi = 2.0 * M_PI;

/// Cell centre of index k along one axis, in units of d_K: -1 + (k + 0.5) 2 / G.
inline double
cellCentre (int k)
{
  return -1.0 + (k + 0.5) * 2.0 / EMD_GRID;
}

} // namespace

int
exponentialMapDiscCells ()
{
  int n = 0;
  for (int i = 0; i < EMD_GRID; ++i)
    for (int j = 0; j < EMD_GRID; ++j)
      n += cellCentre (i) * cellCentre (i) + cellCentre (j) * cellCentre (j) <= 1.0;
  return n;
}

bool
ExponentialMapDescriber::setMesh (std::shared_ptr<const mesh::TriangleMesh> mesh,
                                  std::string* error)
{
  if (settings_.orientation_bins < 4) {
    mesh_.reset();
    if (error)
      *error = "orientation_bins must be >= 4";
    return false;
  }
  return PatchFieldDescriber::setMesh (std::move (mesh), error);
}

void
ExponentialMapDescriber::embed (const GeodesicPatchField& field,
                                const ExponentialMapSettings& settings,
                                std::vector<Eigen::Vector2d>& u)
{
  const geodesic::RefinedPatch& patch = *field.patch;
  const int n = patch.numVertices();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  u.assign (n, Eigen::Vector2d (nan, nan));
  std::vector<int> order;
  order.reserve (n);
  for (int v = 0; v < n; ++v)
    if (std::isfinite (patch.distance[v]))
      order.push_back (v);
  if (!settings.use_exponential_map) {
    for (int v : order) {
      const Eigen::Vector3d d = patch.vertices[v] - field.origin;
      u[v] = Eigen::Vector2d (d.dot (field.e1), d.dot (field.e2));
    }
  }
  else {
    // Vertex adjacency of the patch (CSR from its edges).
    std::vector<int> offsets (n + 1, 0), data (2 * patch.numEdges());
    for (const auto& e : patch.edges) {
      ++offsets[e[0] + 1];
      ++offsets[e[1] + 1];
    }
    std::partial_sum (offsets.begin(), offsets.end(), offsets.begin());
    std::vector<int> fill (offsets.begin(), offsets.end() - 1);
    for (const auto& e : patch.edges) {
      data[fill[e[0]]++] = e[1];
      data[fill[e[1]]++] = e[0];
    }
    std::stable_sort (order.begin(), order.end(), [&] (int a, int b) {
      return patch.distance[a] < patch.distance[b];
    });
    std::vector<char> done (n, 0);
    const Eigen::Vector3d& np = field.normal;
    for (int x : order) {
      if (x == patch.keypoint || patch.distance[x] == 0.0) {
        u[x].setZero();
        done[x] = 1;
        continue;
      }
      Eigen::Vector2d acc = Eigen::Vector2d::Zero();
      double wsum = 0.0;
      for (int k = offsets[x]; k < offsets[x + 1]; ++k) {
        const int w = data[k];
        if (!done[w])
          continue;
        const Eigen::Vector3d d = patch.vertices[x] - patch.vertices[w];
        const double len2 = d.squaredNorm();
        if (!(len2 > 0.0))
          continue;
        const Eigen::Vector3d& nw = field.normals[w];
        Eigen::Vector3d t = d - nw * d.dot (nw);
        const double tl = t.norm();
        if (tl > 0.0)
          t *= std::sqrt (len2) / tl;
        // Minimal rotation n_w -> n_p (Rodrigues with c = n_w x n_p, cos = n_w . n_p).
        const Eigen::Vector3d c = nw.cross (np);
        const double cs = nw.dot (np);
        if (cs > -0.999)
          t = t + c.cross (t) + c.cross (c.cross (t)) / (1.0 + cs);
        const double omega = 1.0 / len2;
        acc += omega * (u[w] + Eigen::Vector2d (t.dot (field.e1), t.dot (field.e2)));
        wsum += omega;
      }
      if (wsum > 0.0)
        u[x] = acc / wsum;
      else { // no processed neighbour (should not happen on a connected patch): tangent
             // projection
        const Eigen::Vector3d d = patch.vertices[x] - field.origin;
        u[x] = Eigen::Vector2d (d.dot (field.e1), d.dot (field.e2));
      }
      done[x] = 1;
    }
  }
  if (settings.rescale_to_geodesic)
    for (int v : order) {
      const double len = u[v].norm();
      if (len > 0.0)
        u[v] *= patch.distance[v] / len;
    }
}

void
ExponentialMapDescriber::describeField (const GeodesicPatchField& field,
                                        const ExponentialMapSettings& settings,
                                        ExponentialMapDescription& out)
{
  const geodesic::RefinedPatch& patch = *field.patch;
  const int n = patch.numVertices();
  const double d_k = field.support_radius;
  std::vector<Eigen::Vector2d> u;
  embed (field, settings, u);
  std::vector<Eigen::Vector3d> rn (n);
  for (int v = 0; v < n; ++v)
    rn[v] = Eigen::Vector3d (field.e1.dot (field.normals[v]),
                             field.e2.dot (field.normals[v]),
                             field.normal.dot (field.normals[v]));

  // Dominant orientation(s).
  const int bins = settings.orientation_bins;
  std::vector<double> hist (bins, 0.0);
  const double sigma = 0.5 * d_k;
  for (int v = 0; v < n; ++v) {
    const double r = patch.distance[v];
    if (!(r <= d_k))
      continue;
    const double mag = std::hypot (rn[v].x(), rn[v].y());
    if (!(mag > 0.0))
      continue;
    double phi = std::atan2 (rn[v].y(), rn[v].x());
    if (phi < 0.0)
      phi += kTwoPi;
    const int b = std::min (bins - 1, static_cast<int> (phi / kTwoPi * bins));
    hist[b] += mag * std::exp (-r * r / (2.0 * sigma * sigma)) * field.areas[v];
  }
  std::vector<std::pair<double, int>>
      peaks; // (height, bin), local maxima of the circular histogram
  for (int b = 0; b < bins; ++b) {
    const double h = hist[b], l = hist[(b + bins - 1) % bins], r = hist[(b + 1) % bins];
    if (h > 0.0 && h > l && h >= r)
      peaks.emplace_back (h, b);
  }
  std::sort (peaks.begin(), peaks.end(), [] (const auto& a, const auto& b) {
    return a.first > b.first || (a.first == b.first && a.second < b.second);
  });
  out.angles.clear();
  if (peaks.empty())
    out.angles.push_back (0.0); // flat or empty patch: no preferred direction
  for (std::size_t k = 0;
       k < peaks.size() && k < static_cast<std::size_t> (EMD_MAX_ORIENTATIONS);
       ++k) {
    if (k > 0 && !(peaks[k].first > settings.second_peak_ratio * peaks[0].first))
      break;
    const int b = peaks[k].second;
    const double h = hist[b], l = hist[(b + bins - 1) % bins], r = hist[(b + 1) % bins];
    const double den = l - 2.0 * h + r;
    const double offset = den < 0.0 ? std::clamp (0.5 * (l - r) / den, -0.5, 0.5) : 0.0;
    out.angles.push_back ((b + 0.5 + offset) * kTwoPi / bins);
  }
  out.orientations = static_cast<int> (out.angles.size());

  // Rasterise each orientation.
  const float nanf = std::numeric_limits<float>::quiet_NaN();
  out.grid.assign (static_cast<std::size_t> (out.orientations) * EMD_CELLS * 3, nanf);
  const double cell = 2.0 * d_k / EMD_GRID;
  std::vector<Eigen::Vector2d> ur (n);
  std::vector<Eigen::Vector3d> nr (n);
  std::vector<double> depth (EMD_CELLS);
  for (int o = 0; o < out.orientations; ++o) {
    const double c = std::cos (out.angles[o]), s = std::sin (out.angles[o]);
    for (int v = 0; v < n; ++v) { // rotate by -phi
      ur[v] =
          Eigen::Vector2d (c * u[v].x() + s * u[v].y(), -s * u[v].x() + c * u[v].y());
      nr[v] = Eigen::Vector3d (
          c * rn[v].x() + s * rn[v].y(), -s * rn[v].x() + c * rn[v].y(), rn[v].z());
    }
    std::fill (depth.begin(), depth.end(), std::numeric_limits<double>::infinity());
    float* g = out.grid.data() + static_cast<std::size_t> (o) * EMD_CELLS * 3;
    for (const Eigen::Vector3i& f : patch.faces) {
      const Eigen::Vector2d &a = ur[f[0]], &b = ur[f[1]], &q = ur[f[2]];
      if (!a.allFinite() || !b.allFinite() || !q.allFinite())
        continue;
      const double det = (b - a).x() * (q - a).y() - (b - a).y() * (q - a).x();
      if (!(std::abs (det) > 0.0))
        continue;
      const double xmin = std::min ({a.x(), b.x(), q.x()}),
                   xmax = std::max ({a.x(), b.x(), q.x()});
      const double ymin = std::min ({a.y(), b.y(), q.y()}),
                   ymax = std::max ({a.y(), b.y(), q.y()});
      const int j0 =
          std::max (0, static_cast<int> (std::ceil ((xmin + d_k) / cell - 0.5)));
      const int j1 = std::min (
          EMD_GRID - 1, static_cast<int> (std::floor ((xmax + d_k) / cell - 0.5)));
      const int i0 =
          std::max (0, static_cast<int> (std::ceil ((ymin + d_k) / cell - 0.5)));
      const int i1 = std::min (
          EMD_GRID - 1, static_cast<int> (std::floor ((ymax + d_k) / cell - 0.5)));
      for (int i = i0; i <= i1; ++i)
        for (int j = j0; j <= j1; ++j) {
          const Eigen::Vector2d p (cellCentre (j) * d_k, cellCentre (i) * d_k);
          if (p.squaredNorm() > d_k * d_k)
            continue;
          const double l1 =
              ((b - p).x() * (q - p).y() - (b - p).y() * (q - p).x()) / det;
          const double l2 =
              ((q - p).x() * (a - p).y() - (q - p).y() * (a - p).x()) / det;
          const double l3 = 1.0 - l1 - l2;
          const double eps = -1e-9;
          if (l1 < eps || l2 < eps || l3 < eps)
            continue;
          const double dep = l1 * patch.distance[f[0]] + l2 * patch.distance[f[1]] +
                             l3 * patch.distance[f[2]];
          const int k = i * EMD_GRID + j;
          if (!(dep < depth[k]))
            continue;
          depth[k] = dep;
          Eigen::Vector3d v = l1 * nr[f[0]] + l2 * nr[f[1]] + l3 * nr[f[2]];
          const double len = v.norm();
          if (len > 0.0)
            v /= len;
          for (int d = 0; d < 3; ++d)
            g[3 * k + d] = static_cast<float> (v[d]);
        }
    }
  }
}

bool
ExponentialMapDescriber::describe (const std::vector<int>& vertices,
                                   std::vector<ExponentialMapDescription>& out) const
{
  const int min_cells =
      static_cast<int> (std::ceil (settings_.min_overlap * exponentialMapDiscCells()));
  const auto describe_one = [this, min_cells] (const GeodesicPatchField& field,
                                               ExponentialMapDescription& e) {
    describeField (field, settings_, e);
    int valid_cells = 0;
    for (int k = 0; k < EMD_CELLS; ++k)
      valid_cells += std::isfinite (e.grid[3 * k]);
    e.valid = valid_cells >= min_cells;
    if (!e.valid) {
      e.reason = "too few grid cells covered (" + std::to_string (valid_cells) + ")";
      e.grid.clear();
      e.orientations = 0;
    }
  };
  return describePatches (vertices, out, describe_one);
}

double
exponentialMapSimilarity (const float* a,
                          int orientations_a,
                          const float* b,
                          int orientations_b,
                          double min_overlap)
{
  static const int disc = exponentialMapDiscCells();
  const int min_cells = std::max (4, static_cast<int> (std::ceil (min_overlap * disc)));
  double best = -std::numeric_limits<double>::infinity();
  for (int oa = 0; oa < orientations_a; ++oa)
    for (int ob = 0; ob < orientations_b; ++ob) {
      const float* ga = a + static_cast<std::size_t> (oa) * EMD_CELLS * 3;
      const float* gb = b + static_cast<std::size_t> (ob) * EMD_CELLS * 3;
      Eigen::Vector3d sa = Eigen::Vector3d::Zero(), sb = Eigen::Vector3d::Zero();
      int count = 0;
      for (int k = 0; k < EMD_CELLS; ++k) {
        if (!std::isfinite (ga[3 * k]) || !std::isfinite (gb[3 * k]))
          continue;
        for (int d = 0; d < 3; ++d) {
          sa[d] += ga[3 * k + d];
          sb[d] += gb[3 * k + d];
        }
        ++count;
      }
      if (count < min_cells)
        continue;
      const Eigen::Vector3d ma = sa / count, mb = sb / count;
      double num = 0, da = 0, db = 0;
      for (int k = 0; k < EMD_CELLS; ++k) {
        if (!std::isfinite (ga[3 * k]) || !std::isfinite (gb[3 * k]))
          continue;
        const Eigen::Vector3d x =
            Eigen::Vector3d (ga[3 * k], ga[3 * k + 1], ga[3 * k + 2]) - ma;
        const Eigen::Vector3d y =
            Eigen::Vector3d (gb[3 * k], gb[3 * k + 1], gb[3 * k + 2]) - mb;
        num += x.dot (y);
        da += x.squaredNorm();
        db += y.squaredNorm();
      }
      const double ncc = da > 0.0 && db > 0.0 ? num / std::sqrt (da * db) : 0.0;
      best = std::max (best, ncc);
    }
  return best;
}

} // namespace features
} // namespace pcl_mchmm
