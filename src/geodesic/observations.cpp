#include <pcl_mchmm/geodesic/observations.h>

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
  if ((fields.shape_index != nullptr && fields.shape_index->size() != nv) ||
      (fields.normals != nullptr && fields.normals->size() != nv) ||
      (fields.saliency != nullptr && fields.saliency->size() != nv)) {
    setError (
        error,
        "observations: a per-vertex field does not have one value per mesh vertex (" +
            std::to_string (nv) + ")");
    return false;
  }
  const std::vector<Eigen::Vector3d>& normals =
      fields.normals != nullptr ? *fields.normals : mesh.vertexNormals();
  const std::vector<double>* si = fields.shape_index;
  const std::vector<double>* sv = settings.use_saliency ? fields.saliency : nullptr;
  const Eigen::Vector3d& ni = rings.normal;
  const Eigen::Vector3d& vi = mesh.vertex (rings.vertex);

  int count = 0;
  for (const GeodesicRing& ring : rings.rings)
    count += ring.valid ? 1 : 0;
  observations.reserve (count);
  for (std::size_t r = 0; r < rings.rings.size(); ++r) {
    const GeodesicRing& ring = rings.rings[r];
    if (!ring.valid)
      continue;
    const int T = static_cast<int> (ring.samples.size());
    Eigen::MatrixXd o (4, T);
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
      o (0, t) = si != nullptr
                     ? l[0] * (*si)[fv[0]] + l[1] * (*si)[fv[1]] + l[2] * (*si)[fv[2]]
                     : 0.0;
      o (1, t) = ni.dot (s.position - vi) / scale;
      o (2, t) = sv != nullptr
                     ? l[0] * (*sv)[fv[0]] + l[1] * (*sv)[fv[1]] + l[2] * (*sv)[fv[2]]
                     : 0.0;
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
      o (3, t) = (ns / len - ni).norm();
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
