#include <pcl_mchmm/geodesic/refined_patch.h>

#include <algorithm>
#include <cmath>

namespace pcl_mchmm {
namespace geodesic {

Eigen::Vector3d
barycentricCoordinates (const Eigen::Vector3d& p,
                        const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b,
                        const Eigen::Vector3d& c)
{
  const Eigen::Vector3d v0 = b - a, v1 = c - a, v2 = p - a;
  const double d00 = v0.dot (v0), d01 = v0.dot (v1), d11 = v1.dot (v1);
  const double d20 = v2.dot (v0), d21 = v2.dot (v1);
  const double denom = d00 * d11 - d01 * d01;
  if (!(denom > 0.0))
    return Eigen::Vector3d (1.0, 0.0, 0.0);
  const double l1 = (d11 * d20 - d01 * d21) / denom;
  const double l2 = (d00 * d21 - d01 * d20) / denom;
  return Eigen::Vector3d (1.0 - l1 - l2, l1, l2);
}

namespace {

/// Fills edge_faces from faces/face_edges; an edge with more than two faces gets (-1,
/// -1).
void
fillEdgeFaces (const std::vector<Eigen::Vector3i>& face_edges,
               int num_edges,
               std::vector<Eigen::Vector2i>& edge_faces,
               std::vector<unsigned char>& count)
{
  edge_faces.assign (num_edges, Eigen::Vector2i (-1, -1));
  count.assign (num_edges, 0);
  const int nf = static_cast<int> (face_edges.size());
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const int e = face_edges[f][k];
      const unsigned char c = count[e];
      if (c < 2)
        edge_faces[e][c] = f;
      else
        edge_faces[e] = Eigen::Vector2i (-1, -1);
      if (c < 255)
        count[e] = c + 1;
    }
  for (int e = 0; e < num_edges; ++e)
    if (count[e] > 2)
      edge_faces[e] = Eigen::Vector2i (-1, -1);
}

} // namespace

void
RefinedPatch::computeVertexAreas (std::vector<double>& areas) const
{
  areas.assign (vertices.size(), 0.0);
  for (const auto& f : faces) {
    const double a = 0.5 *
                     (vertices[f[1]] - vertices[f[0]])
                         .cross (vertices[f[2]] - vertices[f[0]])
                         .norm() /
                     3.0;
    areas[f[0]] += a;
    areas[f[1]] += a;
    areas[f[2]] += a;
  }
}

void
RefinedPatch::buildVertexFaces()
{
  const int nv = numVertices();
  vf_offsets.assign (nv + 1, 0);
  for (const auto& f : faces) {
    ++vf_offsets[f[0] + 1];
    ++vf_offsets[f[1] + 1];
    ++vf_offsets[f[2] + 1];
  }
  for (int v = 0; v < nv; ++v)
    vf_offsets[v + 1] += vf_offsets[v];
  vf_data.resize (3 * faces.size());
  // Fill backwards with a decrementing cursor stored in vf_offsets[v + 1], then it ends
  // at vf_offsets[v].
  for (int f = numFaces() - 1; f >= 0; --f)
    for (int k = 2; k >= 0; --k)
      vf_data[--vf_offsets[faces[f][k] + 1]] = f;
  // vf_offsets[v + 1] now equals the start of row v; shift back.
  for (int v = 0; v < nv; ++v)
    vf_offsets[v] = vf_offsets[v + 1];
  vf_offsets[nv] = static_cast<int> (vf_data.size());
}

PatchBuilder::PatchBuilder (const mesh::TriangleMesh& mesh)
: mesh_ (&mesh)

, vertex_stamp_ (mesh.numVertices(), 0u)
, vertex_map_ (mesh.numVertices(), -1)
, face_stamp_ (mesh.numFaces(), 0u)
, edge_stamp_ (mesh.numEdges(), 0u)
, edge_map_ (mesh.numEdges(), -1)
{}

int
PatchBuilder::gatherVertices (int seed,
                              const std::vector<int>& vertices,
                              double radius,
                              RefinedPatch& patch,
                              double quantile)
{
  ball_.clear();
  const int nv = mesh_->numVertices();
  if (seed >= 0 && seed < nv) {
    ball_.push_back (seed);
    for (int v : vertices)
      if (v != seed && v >= 0 && v < nv)
        ball_.push_back (v);
  }
  return build (seed, radius, patch, quantile);
}

int
PatchBuilder::build (int seed, double radius, RefinedPatch& patch, double quantile)
{
  const mesh::TriangleMesh& m = *mesh_;
  patch.vertices.clear();
  patch.faces.clear();
  patch.face_edges.clear();
  patch.edges.clear();
  patch.edge_faces.clear();
  patch.face_origin.clear();
  patch.vertex_origin_face.clear();
  patch.vertex_barycentric.clear();
  patch.vertex_origin.clear();
  patch.distance.clear();
  patch.vf_offsets.assign (1, 0);
  patch.vf_data.clear();
  patch.keypoint = -1;
  patch.refinement_levels = 0;
  patch.original_faces = 0;
  patch.max_edge_length = 0.0;
  patch.reference_edge_length = 0.0;
  patch.patch_radius = radius;
  lengths_.clear();
  if (seed < 0 || seed >= m.numVertices() || ball_.empty())
    return 0;

  if (++epoch_ == 0) {
    std::fill (vertex_stamp_.begin(), vertex_stamp_.end(), 0u);
    std::fill (face_stamp_.begin(), face_stamp_.end(), 0u);
    std::fill (edge_stamp_.begin(), edge_stamp_.end(), 0u);
    epoch_ = 1;
  }
  // Duplicates (a caller's list) keep their first position.
  std::size_t unique = 0;
  for (std::size_t i = 0; i < ball_.size(); ++i) {
    const int v = ball_[i];
    if (vertex_stamp_[v] == epoch_)
      continue;
    vertex_stamp_[v] = epoch_;
    vertex_map_[v] = static_cast<int> (unique);
    ball_[unique++] = v;
  }
  ball_.resize (unique);
  patch.vertices.reserve (ball_.size());
  patch.vertex_origin.reserve (ball_.size());
  for (int v : ball_) {
    patch.vertices.push_back (m.vertex (v));
    patch.vertex_origin.push_back (v);
  }
  patch.vertex_origin_face.assign (ball_.size(), -1);
  patch.vertex_barycentric.assign (ball_.size(), Eigen::Vector3d::Zero());

  const mesh::CSRAdjacency& vf = m.vertexFaces();
  double max_edge2 = 0.0;
  for (int v : ball_)
    for (const int* fp = vf.begin (v); fp != vf.end (v); ++fp) {
      const int f = *fp;
      if (face_stamp_[f] == epoch_)
        continue;
      face_stamp_[f] = epoch_;
      const Eigen::Vector3i& fv = m.face (f);
      if (vertex_stamp_[fv[0]] != epoch_ || vertex_stamp_[fv[1]] != epoch_ ||
          vertex_stamp_[fv[2]] != epoch_)
        continue;
      const Eigen::Vector3i pv (
          vertex_map_[fv[0]], vertex_map_[fv[1]], vertex_map_[fv[2]]);
      patch.faces.push_back (pv);
      patch.face_origin.push_back (f);
      Eigen::Vector3i pe;
      const Eigen::Vector3i& fe = m.faceEdges (f);
      for (int k = 0; k < 3; ++k) {
        const int e = fe[k];
        if (edge_stamp_[e] != epoch_) {
          edge_stamp_[e] = epoch_;
          edge_map_[e] = static_cast<int> (patch.edges.size());
          patch.edges.emplace_back (pv[k], pv[(k + 1) % 3]);
          const double l2 =
              (m.vertex (fv[k]) - m.vertex (fv[(k + 1) % 3])).squaredNorm();
          max_edge2 = std::max (max_edge2, l2);
          lengths_.push_back (l2);
        }
        pe[k] = edge_map_[e];
        if (patch.vertex_origin_face[pv[k]] < 0) {
          patch.vertex_origin_face[pv[k]] = f;
          Eigen::Vector3d bary = Eigen::Vector3d::Zero();
          bary[k] = 1.0;
          patch.vertex_barycentric[pv[k]] = bary;
        }
      }
      patch.face_edges.push_back (pe);
    }
  // Ball vertices whose faces all leave the ball stay isolated in the patch (never
  // reached by the FMM); they still get a provenance: an incident original face.
  for (std::size_t i = 0; i < ball_.size(); ++i)
    if (patch.vertex_origin_face[i] < 0 && vf.degree (ball_[i]) > 0) {
      const int f = *vf.begin (ball_[i]);
      const Eigen::Vector3i& fv = m.face (f);
      Eigen::Vector3d bary = Eigen::Vector3d::Zero();
      bary[fv[0] == ball_[i] ? 0 : (fv[1] == ball_[i] ? 1 : 2)] = 1.0;
      patch.vertex_origin_face[i] = f;
      patch.vertex_barycentric[i] = bary;
    }
  fillEdgeFaces (patch.face_edges, patch.numEdges(), patch.edge_faces, edge_count_);
  patch.keypoint = 0;
  patch.original_faces = patch.numFaces();
  patch.max_edge_length = std::sqrt (max_edge2);
  if (!lengths_.empty()) {
    const double q = std::min (1.0, std::max (0.0, quantile));
    const std::size_t k =
        std::min (lengths_.size() - 1, static_cast<std::size_t> (q * lengths_.size()));
    std::nth_element (lengths_.begin(), lengths_.begin() + k, lengths_.end());
    patch.reference_edge_length = std::sqrt (lengths_[k]);
  }
  return patch.numFaces();
}

void
PatchBuilder::subdivide (RefinedPatch& patch)
{
  const mesh::TriangleMesh& m = *mesh_;
  const int nv = patch.numVertices(), ne = patch.numEdges(), nf = patch.numFaces();
  // New vertices: one per old edge, index nv + e.
  patch.vertices.resize (nv + ne);
  patch.vertex_origin.resize (nv + ne, -1);
  patch.vertex_origin_face.resize (nv + ne);
  patch.vertex_barycentric.resize (nv + ne);
  for (int e = 0; e < ne; ++e) {
    const Eigen::Vector2i& ev = patch.edges[e];
    const Eigen::Vector3d p = 0.5 * (patch.vertices[ev[0]] + patch.vertices[ev[1]]);
    patch.vertices[nv + e] = p;
    int f = patch.edge_faces[e][0];
    if (f < 0) { // non-manifold edge: any face holding it will do; the first one found
      for (int g = 0; g < nf && f < 0; ++g)
        for (int k = 0; k < 3; ++k)
          if (patch.face_edges[g][k] == e) {
            f = g;
            break;
          }
    }
    const int of = patch.face_origin[f];
    const Eigen::Vector3i& ov = m.face (of);
    patch.vertex_origin_face[nv + e] = of;
    patch.vertex_barycentric[nv + e] = barycentricCoordinates (
        p, m.vertex (ov[0]), m.vertex (ov[1]), m.vertex (ov[2]));
  }
  // New edges: old edge e -> halves 2e (at edges[e][0]) and 2e+1 (at edges[e][1]); face
  // f -> interior edges 2 ne + 3 f + {0: m0-m1, 1: m1-m2, 2: m2-m0}.
  edges_next_.resize (2 * ne + 3 * nf);
  for (int e = 0; e < ne; ++e) {
    const Eigen::Vector2i& ev = patch.edges[e];
    edges_next_[2 * e] = Eigen::Vector2i (ev[0], nv + e);
    edges_next_[2 * e + 1] = Eigen::Vector2i (nv + e, ev[1]);
  }
  faces_next_.resize (4 * nf);
  face_edges_next_.resize (4 * nf);
  face_origin_next_.resize (4 * nf);
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3i& fv = patch.faces[f];
    const Eigen::Vector3i& fe = patch.face_edges[f];
    const int m0 = nv + fe[0], m1 = nv + fe[1], m2 = nv + fe[2];
    const int i0 = 2 * ne + 3 * f, i1 = i0 + 1, i2 = i0 + 2;
    edges_next_[i0] = Eigen::Vector2i (m0, m1);
    edges_next_[i1] = Eigen::Vector2i (m1, m2);
    edges_next_[i2] = Eigen::Vector2i (m2, m0);
    // Half of old edge e at vertex x.
    auto half = [&] (int e, int x) {
      return patch.edges[e][0] == x ? 2 * e : 2 * e + 1;
    };
    const int h0a = half (fe[0], fv[0]), h0b = half (fe[0], fv[1]);
    const int h1a = half (fe[1], fv[1]), h1b = half (fe[1], fv[2]);
    const int h2a = half (fe[2], fv[2]), h2b = half (fe[2], fv[0]);
    const int c = 4 * f;
    // Children keep the winding: (v0, m0, m2), (m0, v1, m1), (m2, m1, v2), (m0, m1,
    // m2).
    faces_next_[c] = Eigen::Vector3i (fv[0], m0, m2);
    face_edges_next_[c] = Eigen::Vector3i (h0a, i2, h2b);
    faces_next_[c + 1] = Eigen::Vector3i (m0, fv[1], m1);
    face_edges_next_[c + 1] = Eigen::Vector3i (h0b, h1a, i0);
    faces_next_[c + 2] = Eigen::Vector3i (m2, m1, fv[2]);
    face_edges_next_[c + 2] = Eigen::Vector3i (i1, h1b, h2a);
    faces_next_[c + 3] = Eigen::Vector3i (m0, m1, m2);
    face_edges_next_[c + 3] = Eigen::Vector3i (i0, i1, i2);
    const int of = patch.face_origin[f];
    face_origin_next_[c] = face_origin_next_[c + 1] = face_origin_next_[c + 2] =
        face_origin_next_[c + 3] = of;
  }
  patch.faces.swap (faces_next_);
  patch.face_edges.swap (face_edges_next_);
  patch.edges.swap (edges_next_);
  patch.face_origin.swap (face_origin_next_);
  fillEdgeFaces (patch.face_edges, patch.numEdges(), patch.edge_faces, edge_count_);
  ++patch.refinement_levels;
  patch.max_edge_length *= 0.5;
  patch.reference_edge_length *= 0.5;
}

} // namespace geodesic
} // namespace pcl_mchmm
