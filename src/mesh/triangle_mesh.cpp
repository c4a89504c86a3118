#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <sstream>

namespace pcl_mchmm {
namespace mesh {

namespace {

std::uint64_t
edgeKey (int a, int b)
{
  if (a > b)
    std::swap (a, b);
  return (static_cast<std::uint64_t> (a) << 32) | static_cast<std::uint32_t> (b);
}

void
setError (std::string* error, const std::string& message)
{
  if (error != nullptr)
    *error = message;
}

/// Fills a CSR table from (row, value) pairs; values keep their input order within a
/// row.
CSRAdjacency
makeCSR (int rows, const std::vector<std::pair<int, int>>& pairs)
{
  CSRAdjacency csr;
  csr.offsets.assign (rows + 1, 0);
  for (const auto& p : pairs)
    ++csr.offsets[p.first + 1];
  std::partial_sum (csr.offsets.begin(), csr.offsets.end(), csr.offsets.begin());
  csr.data.resize (pairs.size());
  std::vector<int> cursor (csr.offsets.begin(), csr.offsets.end() - 1);
  for (const auto& p : pairs)
    csr.data[cursor[p.first]++] = p.second;
  return csr;
}

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind (int n) : parent (n)
  {
    std::iota (parent.begin(), parent.end(), 0);
  }
  int
  find (int x)
  {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  }
  void
  unite (int a, int b)
  {
    a = find (a);
    b = find (b);
    if (a != b)
      parent[std::max (a, b)] = std::min (a, b);
  }
};

/// True when face f traverses the undirected edge (a, b) as a -> b.
bool
traversesForward (const Eigen::Vector3i& f, int a, int b)
{
  for (int k = 0; k < 3; ++k)
    if (f[k] == a && f[(k + 1) % 3] == b)
      return true;
  return false;
}

} // namespace

std::string
MeshDiagnostics::summary() const
{
  std::ostringstream out;
  out << input_polygons << " polygons in";
  if (triangulated_polygons)
    out << ", " << triangulated_polygons << " triangulated";
  if (repeated_index_faces)
    out << ", " << repeated_index_faces << " with repeated indices dropped";
  if (degenerate_faces)
    out << ", " << degenerate_faces << " zero-area dropped";
  if (duplicate_faces)
    out << ", " << duplicate_faces << " duplicates dropped";
  out << "; " << components << " component(s), " << boundary_edges
      << " boundary edges, " << non_manifold_edges << " non-manifold edges, "
      << inconsistent_edges << " inconsistently wound edges (" << flipped_faces
      << " faces flipped), " << isolated_vertices << " isolated vertices";
  return out.str();
}

bool
TriangleMesh::build (std::vector<Eigen::Vector3d> vertices,
                     const std::vector<Eigen::Vector3i>& triangles,
                     const MeshBuildSettings& settings,
                     std::string* error)
{
  std::vector<std::vector<int>> polygons (triangles.size());
  for (std::size_t i = 0; i < triangles.size(); ++i)
    polygons[i] = {triangles[i][0], triangles[i][1], triangles[i][2]};
  return build (std::move (vertices), polygons, settings, error);
}

bool
TriangleMesh::build (std::vector<Eigen::Vector3d> vertices,
                     const std::vector<std::vector<int>>& polygons,
                     const MeshBuildSettings& settings,
                     std::string* error)
{
  *this = TriangleMesh();
  settings_ = settings;
  diagnostics_.input_polygons = polygons.size();
  if (vertices.empty()) {
    setError (error, "the mesh has no vertices");
    return false;
  }
  if (polygons.empty()) {
    setError (error, "the mesh has no faces");
    return false;
  }
  for (std::size_t v = 0; v < vertices.size(); ++v)
    if (!vertices[v].allFinite()) {
      setError (error,
                "vertex " + std::to_string (v) + " has a NaN or infinite coordinate");
      return false;
    }

  const int nv = static_cast<int> (vertices.size());
  std::vector<Eigen::Vector3i> candidates;
  candidates.reserve (polygons.size());
  for (std::size_t p = 0; p < polygons.size(); ++p) {
    const auto& poly = polygons[p];
    if (poly.size() < 3) {
      setError (error,
                "polygon " + std::to_string (p) + " has " +
                    std::to_string (poly.size()) + " corners (at least 3 are needed)");
      return false;
    }
    for (int idx : poly)
      if (idx < 0 || idx >= nv) {
        setError (error,
                  "polygon " + std::to_string (p) + " references vertex " +
                      std::to_string (idx) + ", but the mesh has " +
                      std::to_string (nv) + " vertices");
        return false;
      }
    if (poly.size() > 3)
      ++diagnostics_.triangulated_polygons;
    // Fan triangulation keeps the polygon's winding.
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
      const Eigen::Vector3i tri (poly[0], poly[k], poly[k + 1]);
      if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
        ++diagnostics_.repeated_index_faces;
        continue;
      }
      candidates.push_back (tri);
    }
  }

  // Degenerate faces: the threshold is relative to each face's own longest edge, so
  // one far outlier vertex (which would inflate a mesh-wide mean edge) cannot make
  // every other face look zero-area.
  std::vector<Eigen::Vector3i> kept;
  kept.reserve (candidates.size());
  std::vector<std::pair<std::array<int, 3>, int>> sorted_keys;
  sorted_keys.reserve (candidates.size());
  for (const auto& f : candidates) {
    const double area = 0.5 * (vertices[f[1]] - vertices[f[0]])
                                  .cross (vertices[f[2]] - vertices[f[0]])
                                  .norm();
    double longest_sq = 0.0;
    for (int k = 0; k < 3; ++k)
      longest_sq = std::max (longest_sq,
                             (vertices[f[k]] - vertices[f[(k + 1) % 3]]).squaredNorm());
    const double min_area = settings.degenerate_area_ratio * longest_sq;
    if (settings.drop_degenerate_faces && !(area > min_area)) {
      ++diagnostics_.degenerate_faces;
      continue;
    }
    std::array<int, 3> key{f[0], f[1], f[2]};
    std::sort (key.begin(), key.end());
    sorted_keys.emplace_back (key, static_cast<int> (kept.size()));
    kept.push_back (f);
  }
  // Duplicates (same vertex set, whatever the winding): keep the first.
  std::sort (sorted_keys.begin(), sorted_keys.end());
  std::vector<char> drop (kept.size(), 0);
  for (std::size_t i = 1; i < sorted_keys.size(); ++i)
    if (sorted_keys[i].first == sorted_keys[i - 1].first) {
      drop[sorted_keys[i].second] = 1;
      ++diagnostics_.duplicate_faces;
    }
  for (std::size_t i = 0; i < kept.size(); ++i)
    if (!drop[i])
      faces_.push_back (kept[i]);
  if (faces_.empty()) {
    setError (error, "no valid face is left (all are degenerate or repeat an index)");
    return false;
  }

  vertices_ = std::move (vertices);
  buildTopology();
  // Winding consistency of the input, before any repair.
  for (int e = 0; e < numEdges(); ++e) {
    if (edge_faces_.degree (e) != 2)
      continue;
    const int a = edges_[e][0], b = edges_[e][1];
    const int f0 = edge_faces_.begin (e)[0], f1 = edge_faces_.begin (e)[1];
    if (traversesForward (faces_[f0], a, b) == traversesForward (faces_[f1], a, b))
      ++diagnostics_.inconsistent_edges;
  }
  computeComponents();
  if (settings.orient_consistently || settings.orient_outward || settings.viewpoint) {
    orient();
    buildTopology();
  }
  computeBoundaryLoops();
  computeGeometry();
  return true;
}

void
TriangleMesh::buildTopology()
{
  const int nf = numFaces();
  const int nv = numVertices();
  std::vector<std::pair<std::uint64_t, int>> corner_keys (
      3 * static_cast<std::size_t> (nf));
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      corner_keys[3 * f + k] = {edgeKey (faces_[f][k], faces_[f][(k + 1) % 3]),
                                3 * f + k};
  std::sort (corner_keys.begin(), corner_keys.end());

  edges_.clear();
  face_edges_.assign (nf, Eigen::Vector3i::Constant (-1));
  std::vector<std::pair<int, int>> edge_face_pairs;
  edge_face_pairs.reserve (corner_keys.size());
  for (std::size_t i = 0; i < corner_keys.size(); ++i) {
    if (i == 0 || corner_keys[i].first != corner_keys[i - 1].first)
      edges_.emplace_back (static_cast<int> (corner_keys[i].first >> 32),
                           static_cast<int> (corner_keys[i].first & 0xffffffffu));
    const int e = static_cast<int> (edges_.size()) - 1;
    const int f = corner_keys[i].second / 3, k = corner_keys[i].second % 3;
    face_edges_[f][k] = e;
    edge_face_pairs.emplace_back (e, f);
  }
  edge_faces_ = makeCSR (numEdges(), edge_face_pairs);

  std::vector<std::pair<int, int>> vf;
  vf.reserve (3 * static_cast<std::size_t> (nf));
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      vf.emplace_back (faces_[f][k], f);
  vertex_faces_ = makeCSR (nv, vf);

  // Neighbour rows sorted by neighbour index (findEdge binary-searches them), with the
  // edge ids aligned.
  std::vector<std::array<int, 3>> half (2 * edges_.size());
  for (int e = 0; e < numEdges(); ++e) {
    half[2 * e] = {edges_[e][0], edges_[e][1], e};
    half[2 * e + 1] = {edges_[e][1], edges_[e][0], e};
  }
  std::sort (half.begin(), half.end());
  std::vector<std::pair<int, int>> vn (half.size()), ve (half.size());
  for (std::size_t i = 0; i < half.size(); ++i) {
    vn[i] = {half[i][0], half[i][1]};
    ve[i] = {half[i][0], half[i][2]};
  }
  vertex_neighbors_ = makeCSR (nv, vn);
  vertex_edges_ = makeCSR (nv, ve);

  boundary_vertex_.assign (nv, 0);
  non_manifold_edges_.clear();
  diagnostics_.boundary_edges = 0;
  for (int e = 0; e < numEdges(); ++e) {
    const int d = edge_faces_.degree (e);
    if (d == 1) {
      ++diagnostics_.boundary_edges;
      boundary_vertex_[edges_[e][0]] = boundary_vertex_[edges_[e][1]] = 1;
    }
    else if (d > 2)
      non_manifold_edges_.push_back (e);
  }
  diagnostics_.non_manifold_edges = non_manifold_edges_.size();
  diagnostics_.isolated_vertices = 0;
  for (int v = 0; v < nv; ++v)
    if (vertex_faces_.degree (v) == 0)
      ++diagnostics_.isolated_vertices;
}

void
TriangleMesh::computeComponents()
{
  const int nf = numFaces();
  UnionFind uf (nf);
  for (int e = 0; e < numEdges(); ++e)
    for (const int* f = edge_faces_.begin (e) + 1; f < edge_faces_.end (e); ++f)
      uf.unite (edge_faces_.begin (e)[0], *f);
  face_component_.assign (nf, -1);
  std::vector<int> root_to_id (nf, -1);
  int count = 0;
  for (int f = 0; f < nf; ++f) {
    const int r = uf.find (f);
    if (root_to_id[r] < 0)
      root_to_id[r] = count++;
    face_component_[f] = root_to_id[r];
  }
  diagnostics_.components = count;
  vertex_component_.assign (numVertices(), -1);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      vertex_component_[faces_[f][k]] = face_component_[f];
}

void
TriangleMesh::orient()
{
  const int nf = numFaces();
  std::vector<char> flip (nf, 0), visited (nf, 0);
  std::vector<int> queue;
  queue.reserve (nf);
  if (settings_.orient_consistently) {
    // Breadth-first over manifold edges: a neighbour must traverse the shared edge in
    // the opposite direction; flip it when it does not. Non-manifold edges do not
    // propagate orientation.
    for (int seed = 0; seed < nf; ++seed) {
      if (visited[seed])
        continue;
      visited[seed] = 1;
      queue.assign (1, seed);
      for (std::size_t q = 0; q < queue.size(); ++q) {
        const int f = queue[q];
        Eigen::Vector3i fv = faces_[f];
        if (flip[f])
          std::swap (fv[1], fv[2]);
        for (int k = 0; k < 3; ++k) {
          const int e = face_edges_[f][k];
          if (edge_faces_.degree (e) != 2)
            continue;
          const int g = oppositeFace (e, f);
          if (visited[g])
            continue;
          visited[g] = 1;
          const int a = edges_[e][0], b = edges_[e][1];
          flip[g] = traversesForward (fv, a, b) == traversesForward (faces_[g], a, b);
          queue.push_back (g);
        }
      }
    }
  }
  for (int f = 0; f < nf; ++f)
    if (flip[f])
      std::swap (faces_[f][1], faces_[f][2]);

  if (settings_.viewpoint) {
    const int nc = static_cast<int> (diagnostics_.components);
    std::vector<double> vote (nc, 0.0);
    for (int f = 0; f < nf; ++f) {
      const Eigen::Vector3d& p0 = vertices_[faces_[f][0]];
      const Eigen::Vector3d area_normal =
          (vertices_[faces_[f][1]] - p0).cross (vertices_[faces_[f][2]] - p0);
      vote[face_component_[f]] += area_normal.dot (*settings_.viewpoint - p0);
    }
    for (int f = 0; f < nf; ++f)
      if (vote[face_component_[f]] < 0.0) {
        std::swap (faces_[f][1], faces_[f][2]);
        flip[f] = !flip[f];
      }
  }
  else if (settings_.orient_outward) {
    // Signed volume about each component's centroid: positive for outward normals of a
    // closed surface, and a robust majority vote for nearly closed ones (TOSCA's small
    // holes).
    const int nc = static_cast<int> (diagnostics_.components);
    std::vector<Eigen::Vector3d> centroid (nc, Eigen::Vector3d::Zero());
    std::vector<double> weight (nc, 0.0), volume (nc, 0.0);
    for (int f = 0; f < nf; ++f) {
      const Eigen::Vector3d c = (vertices_[faces_[f][0]] + vertices_[faces_[f][1]] +
                                 vertices_[faces_[f][2]]) /
                                3.0;
      centroid[face_component_[f]] += c;
      weight[face_component_[f]] += 1.0;
    }
    for (int c = 0; c < nc; ++c)
      centroid[c] /= std::max (weight[c], 1.0);
    for (int f = 0; f < nf; ++f) {
      const Eigen::Vector3d& o = centroid[face_component_[f]];
      volume[face_component_[f]] +=
          (vertices_[faces_[f][0]] - o)
              .dot ((vertices_[faces_[f][1]] - o).cross (vertices_[faces_[f][2]] - o));
    }
    for (int f = 0; f < nf; ++f)
      if (volume[face_component_[f]] < 0.0) {
        std::swap (faces_[f][1], faces_[f][2]);
        flip[f] = !flip[f];
      }
  }
  diagnostics_.flipped_faces =
      static_cast<std::size_t> (std::count (flip.begin(), flip.end(), 1));
}

void
TriangleMesh::computeBoundaryLoops()
{
  boundary_loops_.clear();
  // Directed boundary edges follow their face's winding; chain them head to tail.
  std::vector<std::pair<int, int>> outgoing;
  for (int e = 0; e < numEdges(); ++e) {
    if (edge_faces_.degree (e) != 1)
      continue;
    const Eigen::Vector3i& f = faces_[edge_faces_.begin (e)[0]];
    const int a = edges_[e][0], b = edges_[e][1];
    if (traversesForward (f, a, b))
      outgoing.emplace_back (a, b);
    else
      outgoing.emplace_back (b, a);
  }
  std::sort (outgoing.begin(), outgoing.end());
  CSRAdjacency next = makeCSR (numVertices(), outgoing);
  std::vector<int> used (numVertices(), 0);
  for (int start = 0; start < numVertices(); ++start) {
    while (used[start] < next.degree (start)) {
      std::vector<int> loop;
      int v = start;
      while (used[v] < next.degree (v)) {
        loop.push_back (v);
        const int w = next.begin (v)[used[v]++];
        v = w;
        if (v == start)
          break;
      }
      boundary_loops_.push_back (std::move (loop));
    }
  }
}

void
TriangleMesh::computeGeometry()
{
  const int nf = numFaces();
  const int nv = numVertices();
  face_normals_.assign (nf, Eigen::Vector3d::Zero());
  face_areas_.assign (nf, 0.0);
  vertex_normals_.assign (nv, Eigen::Vector3d::Zero());
  vertex_areas_.assign (nv, 0.0);
  total_area_ = 0.0;
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d& p0 = vertices_[faces_[f][0]];
    const Eigen::Vector3d& p1 = vertices_[faces_[f][1]];
    const Eigen::Vector3d& p2 = vertices_[faces_[f][2]];
    const Eigen::Vector3d cross = (p1 - p0).cross (p2 - p0);
    const double norm = cross.norm();
    face_areas_[f] = 0.5 * norm;
    total_area_ += face_areas_[f];
    face_normals_[f] =
        norm > 0.0 ? Eigen::Vector3d (cross / norm) : Eigen::Vector3d::Zero();
    // A face with no area adds nothing (its angles would give 0/0 Voronoi areas);
    // build() drops such faces, setVertexPositions() and transform() may make them.
    if (!(norm > 0.0))
      continue;

    const Eigen::Vector3d p[3] = {p0, p1, p2};
    double angle[3];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d u = p[(k + 1) % 3] - p[k], w = p[(k + 2) % 3] - p[k];
      angle[k] = std::atan2 (u.cross (w).norm(), u.dot (w));
    }
    for (int k = 0; k < 3; ++k) {
      const double weight =
          settings_.angle_weighted_normals ? angle[k] : face_areas_[f];
      vertex_normals_[faces_[f][k]] += weight * face_normals_[f];
    }
    // Mixed Voronoi areas (Meyer, Desbrun, Schroeder, Barr 2003, Fig. 4).
    const int obtuse = angle[0] > M_PI_2   ? 0
                       : angle[1] > M_PI_2 ? 1
                       : angle[2] > M_PI_2 ? 2
                                           : -1;
    for (int k = 0; k < 3; ++k) {
      double a;
      if (obtuse < 0) {
        const int i = (k + 1) % 3, j = (k + 2) % 3;
        // Edge k->i is opposite corner j, edge k->j opposite corner i.
        a = ((p[i] - p[k]).squaredNorm() / std::tan (angle[j]) +
             (p[j] - p[k]).squaredNorm() / std::tan (angle[i])) /
            8.0;
      }
      else
        a = face_areas_[f] * (k == obtuse ? 0.5 : 0.25);
      vertex_areas_[faces_[f][k]] += a;
    }
  }
  for (auto& n : vertex_normals_) {
    const double len = n.norm();
    if (len > 0.0)
      n /= len;
  }

  bbox_.setEmpty();
  for (int v = 0; v < nv; ++v)
    if (vertex_faces_.degree (v) > 0)
      bbox_.extend (vertices_[v]);
  bbox_diagonal_ = bbox_.isEmpty() ? 0.0 : bbox_.diagonal().norm();
  double sum = 0.0;
  max_edge_length_ = 0.0;
  for (const auto& e : edges_) {
    const double len = (vertices_[e[0]] - vertices_[e[1]]).norm();
    sum += len;
    max_edge_length_ = std::max (max_edge_length_, len);
  }
  mean_edge_length_ = edges_.empty() ? 0.0 : sum / edges_.size();
}

int
TriangleMesh::findEdge (int a, int b) const
{
  if (a < 0 || b < 0 || a >= numVertices() || b >= numVertices())
    return -1;
  const int* first = vertex_neighbors_.begin (a);
  const int* last = vertex_neighbors_.end (a);
  const int* it = std::lower_bound (first, last, b);
  if (it == last || *it != b)
    return -1;
  return vertex_edges_.begin (a)[it - first];
}

int
TriangleMesh::oppositeFace (int edge, int f) const
{
  if (edge_faces_.degree (edge) != 2)
    return -1;
  const int f0 = edge_faces_.begin (edge)[0], f1 = edge_faces_.begin (edge)[1];
  return f0 == f ? f1 : f1 == f ? f0 : -1;
}

void
TriangleMesh::transform (const Eigen::Isometry3d& motion)
{
  for (auto& v : vertices_)
    v = motion * v;
  computeGeometry();
}

bool
TriangleMesh::setVertexPositions (std::vector<Eigen::Vector3d> positions,
                                  std::string* error)
{
  if (positions.size() != vertices_.size()) {
    setError (error,
              "setVertexPositions: " + std::to_string (positions.size()) +
                  " positions for " + std::to_string (vertices_.size()) + " vertices");
    return false;
  }
  for (const auto& p : positions)
    if (!p.allFinite()) {
      setError (error, "setVertexPositions: a position is not finite");
      return false;
    }
  vertices_ = std::move (positions);
  computeGeometry();
  return true;
}

void
TriangleMesh::flipOrientation()
{
  for (auto& f : faces_)
    std::swap (f[1], f[2]);
  buildTopology();
  computeBoundaryLoops();
  computeGeometry();
}

} // namespace mesh
} // namespace pcl_mchmm
