#include <pcl_mchmm/geodesic/observations.h>

#include <algorithm>
#include <cmath>

namespace pcl_mchmm {
namespace geodesic {

namespace {

void
setError (std::string* error, const std::string& message)
{
  if (error != nullptr)
    *error = message;
}

} // namespace

bool
normalizeByMean (const std::vector<double>& in, std::vector<double>& out)
{
  double sum = 0.0;
  for (double x : in)
    sum += x;
  const double mean = in.empty() ? 0.0 : sum / static_cast<double> (in.size());
  if (!(mean > 0.0) || !std::isfinite (mean)) {
    out = in;
    return false;
  }
  out.resize (in.size());
  for (std::size_t i = 0; i < in.size(); ++i)
    out[i] = in[i] / mean;
  return true;
}

namespace {

struct ObservationName {
  Observation observation;
  const char* name;
};

constexpr ObservationName kObservationNames[] = {
    {Observation::Zero, "0"},
    {Observation::ShapeIndex, "si"},
    {Observation::Height, "bv"},
    {Observation::Saliency, "sv"},
    {Observation::NormalDisplacement, "nd"},
    {Observation::Slope, "slope"},
    {Observation::RadialSlope, "rslope"},
    {Observation::ShapeIndexSlope, "dsi"},
    {Observation::RingRadius, "rho"},
    {Observation::PrincipalAngle, "pdir"},
    {Observation::EuclideanRatio, "er"},
    {Observation::Elevation, "el"},
    {Observation::PrincipalAngleCos, "pcos"},
    {Observation::ShapeIndexCoarse, "si2"},
    {Observation::RingLengthRatio, "lr"},
};

/// sin 2 theta (or, with `cosine`, cos 2 theta) between each corner's principal
/// direction and the ring tangent (about the corner normal; invariant to the
/// direction's sign), interpolated at the sample. With d and t unit vectors of the
/// corner's tangent plane, cos theta = d . t and sin theta = (d x t) . n.
double
principalAngle (const Eigen::Vector3i& corners,
                const Eigen::Vector3d& barycentric,
                const std::vector<Eigen::Vector3d>& directions,
                const std::vector<Eigen::Vector3d>& normals,
                const Eigen::Vector3d& tangent,
                bool cosine = false)
{
  double value = 0.0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d& d = directions[corners[k]];
    const Eigen::Vector3d& n = normals[corners[k]];
    Eigen::Vector3d t = tangent - tangent.dot (n) * n;
    const double len = t.norm();
    if (d.isZero() || !(len > 1e-12))
      continue;
    t /= len;
    const double c = d.dot (t), sn = d.cross (t).dot (n);
    value += barycentric[k] * (cosine ? c * c - sn * sn : 2.0 * c * sn);
  }
  return value;
}

/// Rows that read the ring tangent tau_t: the chiral ones, and pcos.
bool
needsTangent (Observation o)
{
  return o == Observation::Slope || o == Observation::RadialSlope ||
         o == Observation::ShapeIndexSlope || o == Observation::PrincipalAngle ||
         o == Observation::PrincipalAngleCos;
}

} // namespace

std::string
toString (Observation observation)
{
  for (const auto& n : kObservationNames)
    if (n.observation == observation)
      return n.name;
  return "?";
}

std::string
observationNames ()
{
  std::string out;
  for (const auto& n : kObservationNames)
    if (n.observation != Observation::Zero)
      out += std::string (n.name) + ", ";
  return out + "0";
}

bool
parseObservation (const std::string& name, Observation& observation)
{
  for (const auto& n : kObservationNames)
    if (name == n.name) {
      observation = n.observation;
      return true;
    }
  return false;
}

bool
parseObservationList (const std::string& text,
                      std::vector<Observation>& rows,
                      std::string* error)
{
  std::vector<Observation> out;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min (text.find (',', begin), text.size());
    const std::string name = text.substr (begin, end - begin);
    Observation o;
    if (!parseObservation (name, o)) {
      setError (error,
                "unknown observation '" + name + "' (" + observationNames() + ")");
      return false;
    }
    out.push_back (o);
    begin = end + 1;
  }
  rows = std::move (out);
  return true;
}

std::string
toString (const std::vector<Observation>& rows)
{
  std::string out;
  for (std::size_t k = 0; k < rows.size(); ++k)
    out += (k > 0 ? "," : "") + toString (rows[k]);
  return out;
}

double
observationRowsCode (const std::vector<Observation>& rows)
{
  double code = 0.0;
  for (Observation o : rows)
    code = 16.0 * code + static_cast<double> (static_cast<int> (o) + 1);
  return code;
}

bool
ObservationSettings::usesSaliency() const
{
  return std::find (rows.begin(), rows.end(), Observation::Saliency) != rows.end();
}

bool
ObservationSettings::usesCoarseShapeIndex() const
{
  return std::find (rows.begin(), rows.end(), Observation::ShapeIndexCoarse) !=
         rows.end();
}

bool
computeObservations (const mesh::TriangleMesh& mesh,
                     const KeypointRings& rings,
                     const VertexFields& fields,
                     const ObservationSettings& settings,
                     std::vector<Eigen::MatrixXd>& observations,
                     std::string* error)
{
  observations.clear();
  const std::size_t nv = static_cast<std::size_t> (mesh.numVertices());
  if (settings.rows.empty()) {
    setError (error, "observations: no observation rows requested");
    return false;
  }
  if (rings.vertex < 0 || rings.vertex >= mesh.numVertices()) {
    setError (error, "observations: the rings' vertex is not a vertex of this mesh");
    return false;
  }
  if (!rings.normal.allFinite() || std::abs (rings.normal.norm() - 1.0) > 1e-6) {
    setError (error,
              "observations: the rings carry no unit normal (were they computed?)");
    return false;
  }
  const double scale =
      settings.beta_scale > 0.0 ? settings.beta_scale : rings.support_radius;
  if (!(scale > 0.0) || !std::isfinite (scale)) {
    setError (
        error,
        "observations: bv scale (beta_scale or d_K) is not a positive finite length");
    return false;
  }
  const bool chiral =
      std::any_of (settings.rows.begin(), settings.rows.end(), needsTangent);
  // Ring spacing d_K / K: the unit of the tangent chord and of d si / ds.
  const double spacing =
      rings.support_radius / std::max<std::size_t> (1, rings.rings.size());
  if (chiral &&
      (!(settings.tangent_span > 0.0) || !std::isfinite (settings.tangent_span) ||
       !(spacing > 0.0) || !std::isfinite (spacing))) {
    setError (error,
              "observations: tangent_span and d_K must be positive and finite for the "
              "chiral rows");
    return false;
  }
  if ((fields.shape_index != nullptr && fields.shape_index->size() != nv) ||
      (fields.normals != nullptr && fields.normals->size() != nv) ||
      (fields.saliency != nullptr && fields.saliency->size() != nv) ||
      (fields.directions != nullptr && fields.directions->size() != nv) ||
      (fields.shape_index_2 != nullptr && fields.shape_index_2->size() != nv)) {
    setError (
        error,
        "observations: a per-vertex field does not have one value per mesh vertex (" +
            std::to_string (nv) + ")");
    return false;
  }
  const std::vector<Eigen::Vector3d>& normals =
      fields.normals != nullptr ? *fields.normals : mesh.vertexNormals();
  const std::vector<double>* si = fields.shape_index;
  const std::vector<double>* sv = fields.saliency;
  const std::vector<double>* si2 = fields.shape_index_2;
  const Eigen::Vector3d& ni = rings.normal;
  const Eigen::Vector3d& vi = mesh.vertex (rings.vertex);
  auto interpolate = [&] (const std::vector<double>* field,
                          const Eigen::Vector3i& fv,
                          const Eigen::Vector3d& l) {
    return field != nullptr ? l[0] * (*field)[fv[0]] + l[1] * (*field)[fv[1]] +
                                  l[2] * (*field)[fv[2]]
                            : 0.0;
  };

  int count = 0;
  for (const GeodesicRing& ring : rings.rings)
    count += ring.valid ? 1 : 0;
  observations.reserve (count);
  const int D = static_cast<int> (settings.rows.size());
  std::vector<double> si_ring, sv_ring, nd_ring;
  for (std::size_t r = 0; r < rings.rings.size(); ++r) {
    const GeodesicRing& ring = rings.rings[r];
    if (!ring.valid)
      continue;
    const int T = static_cast<int> (ring.samples.size());
    si_ring.resize (T);
    sv_ring.resize (T);
    nd_ring.resize (T);
    for (int t = 0; t < T; ++t) {
      const RingSample& s = ring.samples[t];
      if (s.face < 0 || s.face >= mesh.numFaces()) {
        observations.clear();
        setError (error,
                  "observations: ring sample on a face that is not in this mesh");
        return false;
      }
      const Eigen::Vector3i& fv = mesh.face (s.face);
      const Eigen::Vector3d& l = s.barycentric;
      si_ring[t] = interpolate (si, fv, l);
      sv_ring[t] = interpolate (sv, fv, l);
      const Eigen::Vector3d ns =
          l[0] * normals[fv[0]] + l[1] * normals[fv[1]] + l[2] * normals[fv[2]];
      const double len = ns.norm();
      // nd = ||n_s - n_i|| = sqrt(2 - 2 n_s . n_i); a vanishing interpolated normal
      // (opposite corner normals) gives no direction: report it as an error rather than
      // inventing one.
      if (!(len > 1e-12)) {
        observations.clear();
        setError (error,
                  "observations: the interpolated normal vanishes at a ring sample");
        return false;
      }
      nd_ring[t] = (ns / len - ni).norm();
    }
    // Half-width of the tangent chord: the samples are equally spaced in arc length
    // (length / T apart), so 2 w of them span tangent_span ring spacings.
    int w = 1;
    if (chiral && ring.length > 0.0) {
      const double step = ring.length / T;
      w = static_cast<int> (std::lround (0.5 * settings.tangent_span * spacing / step));
      w = std::max (1, std::min (w, std::max (1, T / 4)));
    }
    Eigen::MatrixXd o (D, T);
    for (int t = 0; t < T; ++t) {
      const Eigen::Vector3d& p = ring.samples[t].position;
      Eigen::Vector3d tangent = Eigen::Vector3d::Zero();
      double chord = 0.0;
      int next = 0, prev = 0;
      if (chiral) {
        // Circular neighbours: the rings are chained clockwise and wrap around.
        next = (t + w) % T;
        prev = (t - w % T + T) % T;
        const Eigen::Vector3d d =
            ring.samples[next].position - ring.samples[prev].position;
        chord = d.norm();
        if (chord > 1e-12 * spacing)
          tangent = d / chord;
      }
      for (int k = 0; k < D; ++k) {
        double value = 0.0;
        switch (settings.rows[k]) {
        case Observation::Zero:
          break;
        case Observation::ShapeIndex:
          value = si_ring[t];
          break;
        case Observation::Height:
          value = ni.dot (p - vi) / scale;
          break;
        case Observation::Saliency:
          value = sv_ring[t];
          break;
        case Observation::NormalDisplacement:
          value = nd_ring[t];
          break;
        case Observation::Slope:
          value = ni.dot (tangent);
          break;
        case Observation::RadialSlope: {
          Eigen::Vector3d u = p - vi;
          u -= ni.dot (u) * ni;
          const double n = u.norm();
          value = n > 1e-12 * spacing ? u.dot (tangent) / n : 0.0;
          break;
        }
        case Observation::RingRadius:
          value = ring.radius / rings.support_radius;
          break;
        case Observation::EuclideanRatio:
          value = ring.radius > 0.0 ? (p - vi).norm() / ring.radius : 1.0;
          break;
        case Observation::Elevation:
          value = ring.radius > 0.0 ? ni.dot (p - vi) / ring.radius : 0.0;
          break;
        case Observation::PrincipalAngle:
          value = fields.directions != nullptr
                      ? principalAngle (mesh.face (ring.samples[t].face),
                                        ring.samples[t].barycentric,
                                        *fields.directions,
                                        normals,
                                        tangent)
                      : 0.0;
          break;
        case Observation::PrincipalAngleCos:
          value = fields.directions != nullptr
                      ? principalAngle (mesh.face (ring.samples[t].face),
                                        ring.samples[t].barycentric,
                                        *fields.directions,
                                        normals,
                                        tangent,
                                        true)
                      : 0.0;
          break;
        case Observation::ShapeIndexCoarse:
          value = interpolate (
              si2, mesh.face (ring.samples[t].face), ring.samples[t].barycentric);
          break;
        case Observation::RingLengthRatio: {
          const double turn = ring.closed ? 1.0 : ring.coverage;
          value = ring.radius > 0.0 && turn > 0.0
                      ? ring.length / (2.0 * M_PI * ring.radius * turn)
                      : 1.0;
          break;
        }
        case Observation::ShapeIndexSlope:
          value = chord > 1e-12 * spacing
                      ? (si_ring[next] - si_ring[prev]) / chord * spacing
                      : 0.0;
          break;
        }
        o (k, t) = value;
      }
    }
    if (!o.allFinite()) {
      observations.clear();
      setError (error,
                "observations: NaN or infinite value at ring " +
                    std::to_string (r + 1) + " (check the per-vertex fields)");
      return false;
    }
    observations.push_back (std::move (o));
  }
  return true;
}

} // namespace geodesic
} // namespace pcl_mchmm
