#include <pcl_mchmm/features/geodesic_patch_field.h>

#include <cmath>

namespace pcl_mchmm {
namespace features {

void
mixedVoronoiAreas (const std::vector<Eigen::Vector3d>& vertices,
                   const std::vector<Eigen::Vector3i>& faces,
                   std::vector<double>& areas)
{
  areas.assign (vertices.size(), 0.0);
  for (const Eigen::Vector3i& f : faces) {
    const Eigen::Vector3d p[3] = {vertices[f[0]], vertices[f[1]], vertices[f[2]]};
    const double area = 0.5 * (p[1] - p[0]).cross (p[2] - p[0]).norm();
    if (!(area > 0.0))
      continue;
    int obtuse = -1;
    double cot[3];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d a = p[(k + 1) % 3] - p[k], b = p[(k + 2) % 3] - p[k];
      const double dot = a.dot (b);
      if (dot < 0.0)
        obtuse = k;
      cot[k] = dot / (2.0 * area); // cot of the angle at corner k (|a x b| = 2 area)
    }
    if (obtuse >= 0) {
      for (int k = 0; k < 3; ++k)
        areas[f[k]] += k == obtuse ? 0.5 * area : 0.25 * area;
      continue;
    }
    // Voronoi: corner k gets (|e_k,k+1|^2 cot(k+2) + |e_k,k+2|^2 cot(k+1)) / 8.
    for (int k = 0; k < 3; ++k) {
      const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
      areas[f[k]] += ((p[k1] - p[k]).squaredNorm() * cot[k2] +
                      (p[k2] - p[k]).squaredNorm() * cot[k1]) /
                     8.0;
    }
  }
}

bool
resolvePatchSupportRadius (const mesh::TriangleMesh* mesh,
                           double support_radius,
                           double support_ratio,
                           double& d_k,
                           std::string* error)
{
  if (!mesh || mesh->empty()) {
    if (error)
      *error = "the mesh is empty";
    return false;
  }
  d_k = support_radius > 0.0 ? support_radius
                             : support_ratio * mesh->boundingBoxDiagonal();
  if (!(d_k > 0.0) || !std::isfinite (d_k)) {
    if (error)
      *error = "the support radius d_K is not a positive finite length";
    return false;
  }
  return true;
}

bool
computeGeodesicPatchField (geodesic::GeodesicRingExtractor& extractor,
                           int vertex,
                           const Eigen::Vector3d& normal,
                           GeodesicPatchField& out,
                           std::string* reason)
{
  auto fail = [&] (const std::string& why) {
    out.patch = nullptr;
    if (reason)
      *reason = why;
    return false;
  };
  const mesh::TriangleMesh& mesh = extractor.mesh();
  if (vertex < 0 || vertex >= mesh.numVertices())
    return fail ("vertex out of range");
  geodesic::KeypointRings rings;
  extractor.compute (
      vertex,
      normal,
      rings); // false also for "too few valid rings": the field is still fine
  const geodesic::RefinedPatch& patch = extractor.lastPatch();
  // The extractor fails before fast marching on bad input; then the patch is stale or
  // empty.
  if (rings.patch_faces == 0 || patch.numVertices() == 0 ||
      patch.vertex_origin.empty() || patch.vertex_origin[0] != vertex ||
      patch.distance.size() != static_cast<std::size_t> (patch.numVertices()))
    return fail (rings.reason.empty() ? "no geodesic patch" : rings.reason);
  out.patch = &patch;
  out.support_radius = rings.support_radius;
  out.origin = mesh.vertex (vertex);
  out.normal = rings.normal;
  out.e1 = rings.e1;
  out.e2 = rings.e2;
  const auto& vn = mesh.vertexNormals();
  out.normals.resize (patch.numVertices());
  for (int v = 0; v < patch.numVertices(); ++v) {
    const Eigen::Vector3i& of = mesh.face (patch.vertex_origin_face[v]);
    const Eigen::Vector3d& b = patch.vertex_barycentric[v];
    Eigen::Vector3d n = b[0] * vn[of[0]] + b[1] * vn[of[1]] + b[2] * vn[of[2]];
    const double len = n.norm();
    out.normals[v] = len > 0.0 && std::isfinite (len)
                         ? Eigen::Vector3d (n / len)
                         : mesh.faceNormals()[patch.vertex_origin_face[v]];
  }
  mixedVoronoiAreas (patch.vertices, patch.faces, out.areas);
  return true;
}

} // namespace features
} // namespace pcl_mchmm
