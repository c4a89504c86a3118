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
  patch.reference_edge_length = quantileLength (quantile);
  return patch.numFaces();
}

int
PatchBuilder::splitLongEdges (RefinedPatch& patch,
                              const EdgeLengthBound& bound,
                              double quantile)
{
  const mesh::TriangleMesh& m = *mesh_;
  const int nv = patch.numVertices(), ne = patch.numEdges(), nf = patch.numFaces();
  // Mark the edges longer than their bound, then close: a face with two marked edges
  // gets the third too, so every face splits 1 -> 2 (one edge, towards the opposite
  // corner) or 1 -> 4, both unique. Cutting the quad of a two-edge split would need a
  // diagonal, and a choice between two would not commute with a reflection of the
  // surface (the chiral rows' test measures that).
  split_.assign (ne, 0);
  int marked = 0;
  for (int e = 0; e < ne; ++e) {
    const Eigen::Vector3d& a = patch.vertices[patch.edges[e][0]];
    const Eigen::Vector3d& b = patch.vertices[patch.edges[e][1]];
    if ((a - b).squaredNorm() > bound.squaredAt (0.5 * (a + b))) {
      split_[e] = 1;
      ++marked;
    }
  }
  if (marked == 0)
    return 0; // nothing longer than its bound
  for (bool changed = true; changed;) {
    changed = false;
    for (int f = 0; f < nf; ++f) {
      const Eigen::Vector3i& fe = patch.face_edges[f];
      if (split_[fe[0]] + split_[fe[1]] + split_[fe[2]] == 2) {
        split_[fe[0]] = split_[fe[1]] = split_[fe[2]] = 1;
        changed = true;
      }
    }
  }
  // Old edge e -> first new edge edge_base_[e]: two halves (at edges[e][0], then at
  // edges[e][1]) when split, else one; a split edge's midpoint is vertex midpoint_[e].
  edge_base_.resize (ne);
  midpoint_.assign (ne, -1);
  int next_edge = 0, next_vertex = nv;
  for (int e = 0; e < ne; ++e) {
    edge_base_[e] = next_edge;
    if (split_[e]) {
      midpoint_[e] = next_vertex++;
      next_edge += 2;
    }
    else
      next_edge += 1;
  }
  patch.vertices.resize (next_vertex);
  patch.vertex_origin.resize (next_vertex, -1);
  patch.vertex_origin_face.resize (next_vertex);
  patch.vertex_barycentric.resize (next_vertex);
  edges_next_.resize (next_edge);
  for (int e = 0; e < ne; ++e) {
    const Eigen::Vector2i& ev = patch.edges[e];
    const int mid = midpoint_[e];
    if (mid < 0) {
      edges_next_[edge_base_[e]] = ev;
      continue;
    }
    edges_next_[edge_base_[e]] = Eigen::Vector2i (ev[0], mid);
    edges_next_[edge_base_[e] + 1] = Eigen::Vector2i (mid, ev[1]);
    const Eigen::Vector3d p = 0.5 * (patch.vertices[ev[0]] + patch.vertices[ev[1]]);
    patch.vertices[mid] = p;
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
    patch.vertex_origin_face[mid] = of;
    patch.vertex_barycentric[mid] = barycentricCoordinates (
        p, m.vertex (ov[0]), m.vertex (ov[1]), m.vertex (ov[2]));
  }
  // The new edge of old edge e that starts or ends at vertex x: its half at x when e
  // is split.
  auto part = [&] (int e, int x) {
    return edge_base_[e] + (midpoint_[e] >= 0 && patch.edges[e][0] != x ? 1 : 0);
  };
  auto addEdge = [&] (int a, int b) {
    edges_next_.emplace_back (a, b);
    return static_cast<int> (edges_next_.size()) - 1;
  };
  faces_next_.clear();
  face_edges_next_.clear();
  face_origin_next_.clear();
  // Children keep the parent's winding; edge k of a face joins corners k and k + 1.
  auto emit = [&] (int of, int a, int b, int c, int ab, int bc, int ca) {
    faces_next_.emplace_back (a, b, c);
    face_edges_next_.emplace_back (ab, bc, ca);
    face_origin_next_.push_back (of);
  };
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3i& fv = patch.faces[f];
    const Eigen::Vector3i& fe = patch.face_edges[f];
    const int of = patch.face_origin[f];
    const int split =
        (midpoint_[fe[0]] >= 0) + (midpoint_[fe[1]] >= 0) + (midpoint_[fe[2]] >= 0);
    if (split == 0) {
      emit (of,
            fv[0],
            fv[1],
            fv[2],
            part (fe[0], fv[0]),
            part (fe[1], fv[1]),
            part (fe[2], fv[2]));
    }
    else if (split == 3) {
      const int m0 = midpoint_[fe[0]], m1 = midpoint_[fe[1]], m2 = midpoint_[fe[2]];
      const int i0 = addEdge (m0, m1), i1 = addEdge (m1, m2), i2 = addEdge (m2, m0);
      emit (of, fv[0], m0, m2, part (fe[0], fv[0]), i2, part (fe[2], fv[0]));
      emit (of, m0, fv[1], m1, part (fe[0], fv[1]), part (fe[1], fv[1]), i0);
      emit (of, m2, m1, fv[2], i1, part (fe[1], fv[2]), part (fe[2], fv[2]));
      emit (of, m0, m1, m2, i0, i1, i2);
    }
    else { // one split edge (the closure above left no face with two)
      // Edge k (corners a -> b) is split at mid; c is the opposite corner.
      const int k = midpoint_[fe[0]] >= 0 ? 0 : (midpoint_[fe[1]] >= 0 ? 1 : 2);
      const int a = fv[k], b = fv[(k + 1) % 3], c = fv[(k + 2) % 3];
      const int mid = midpoint_[fe[k]];
      const int inner = addEdge (mid, c);
      emit (of, a, mid, c, part (fe[k], a), inner, part (fe[(k + 2) % 3], c));
      emit (of, mid, b, c, part (fe[k], b), part (fe[(k + 1) % 3], b), inner);
    }
  }
  patch.faces.swap (faces_next_);
  patch.face_edges.swap (face_edges_next_);
  patch.edges.swap (edges_next_);
  patch.face_origin.swap (face_origin_next_);
  fillEdgeFaces (patch.face_edges, patch.numEdges(), patch.edge_faces, edge_count_);
  ++patch.refinement_levels;
  if (bound.max_length > 0.0) {
    lengths_.resize (patch.numEdges());
    double longest2 = 0.0;
    for (int e = 0; e < patch.numEdges(); ++e) {
      const Eigen::Vector2i& ev = patch.edges[e];
      lengths_[e] = (patch.vertices[ev[0]] - patch.vertices[ev[1]]).squaredNorm();
      longest2 = std::max (longest2, lengths_[e]);
    }
    patch.max_edge_length = std::sqrt (longest2);
    patch.reference_edge_length = quantileLength (quantile);
  }
  else { // 1->4: every length halves (the uniform rule's sizes, as before)
    patch.max_edge_length *= 0.5;
    patch.reference_edge_length *= 0.5;
  }
  return next_vertex - nv;
}

double
PatchBuilder::quantileLength (double quantile)
{
  if (lengths_.empty())
    return 0.0;
  const double q = std::min (1.0, std::max (0.0, quantile));
  const std::size_t k =
      std::min (lengths_.size() - 1, static_cast<std::size_t> (q * lengths_.size()));
  std::nth_element (lengths_.begin(), lengths_.begin() + k, lengths_.end());
  return std::sqrt (lengths_[k]);
}

} // namespace geodesic
} // namespace pcl_mchmm
