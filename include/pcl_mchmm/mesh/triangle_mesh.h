#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace mesh {

/** \brief Compressed sparse row adjacency: row i holds `data[offsets[i] ..
 * offsets[i+1])`. */
struct CSRAdjacency {
  std::vector<int> offsets{0};
  std::vector<int> data;

  int
  rows () const
  {
    return static_cast<int> (offsets.size()) - 1;
  }
  int
  degree (int i) const
  {
    return offsets[i + 1] - offsets[i];
  }
  const int*
  begin (int i) const
  {
    return data.data() + offsets[i];
  }
  const int*
  end (int i) const
  {
    return data.data() + offsets[i + 1];
  }
};

/** \brief How `TriangleMesh::build` treats imperfect input. */
struct MeshBuildSettings {
  /// Drop faces whose area is below `degenerate_area_ratio * longest_edge^2` of the
  /// face itself (default true): a local test, so an outlier vertex far away does not
  /// change which faces count as zero-area.
  bool drop_degenerate_faces = true;
  /// Relative area under which a face counts as degenerate (default 1e-12, unitless).
  double degenerate_area_ratio = 1e-12;
  /// Flip faces so that neighbours across manifold edges have consistent winding
  /// (default true). TOSCA david0 has 170 inconsistently wound edges, so normals are
  /// only meaningful after this.
  bool orient_consistently = true;
  /// After consistent orientation, flip each component whose signed volume is negative,
  /// so closed models get outward normals (default true). Leave it off for range scans,
  /// whose faces already face the sensor.
  bool orient_outward = true;
  /// When set (range scans), each component is flipped so that its area-weighted
  /// normals face this sensor position instead of pointing outward (default unset).
  std::optional<Eigen::Vector3d> viewpoint;
  /// Vertex normals from angle-weighted (Thuermer-Wuethrich) face normals when true,
  /// area-weighted when false (default true: less sensitive to irregular
  /// triangulations).
  bool angle_weighted_normals = true;
};

/** \brief What `TriangleMesh::build` found and repaired. Nothing here is fatal. */
struct MeshDiagnostics {
  std::size_t input_polygons = 0;
  std::size_t triangulated_polygons =
      0; ///< polygons with more than 3 corners, fan-triangulated
  std::size_t repeated_index_faces = 0; ///< faces naming one vertex twice, dropped
  std::size_t degenerate_faces = 0;     ///< zero-area faces, dropped
  std::size_t duplicate_faces =
      0; ///< faces repeating another face's vertex set, dropped
  std::size_t isolated_vertices =
      0; ///< vertices used by no face (kept, but have no neighbours)
  std::size_t boundary_edges = 0;     ///< edges with exactly one face
  std::size_t non_manifold_edges = 0; ///< edges with more than two faces
  std::size_t inconsistent_edges =
      0; ///< manifold edges whose two faces disagree in winding (input)
  std::size_t flipped_faces = 0; ///< faces flipped by the orientation repair
  std::size_t components = 0;    ///< face-connected components (through manifold edges)

  /** \brief One line for logs, e.g. "52565 v, 105122 f, 270 boundary edges, ...". */
  std::string
  summary () const;
};

/** \brief A compact indexed triangle mesh with the adjacency the descriptor pipeline
 * needs.
 *
 * Built once, queried many times (as geometry-central's solvers are): vertex->face,
 * vertex->vertex, edge->face adjacency in CSR form, unique undirected edges, boundary
 * loops, face and vertex normals, mixed Voronoi areas, bounding-box diagonal and mean
 * edge length. Pure Eigen: `pcl_mchmm/io/mesh_io.h` converts from and to
 * `pcl::PolygonMesh`.
 *
 * Conventions: faces are counter-clockwise about their normal; `faceEdges(f)[k]` is the
 * edge from corner k to corner (k+1)%3; `edges()[e]` stores its two vertices with the
 * smaller index first.
 */
class TriangleMesh {
public:
  using Ptr = std::shared_ptr<TriangleMesh>;
  using ConstPtr = std::shared_ptr<const TriangleMesh>;

  TriangleMesh() = default;

  /** \brief Builds the mesh from vertices and polygons (3 or more corners; larger ones
   * are fan-triangulated). \return false, with a message in `error`, when the input
   * cannot give a mesh: no vertices, NaN/Inf coordinates, an index out of range, a
   * polygon with fewer than 3 corners, or no valid face left. Repeated-index, zero-area
   * and duplicate faces are dropped and counted in `diagnostics()`.
   */
  bool
  build (std::vector<Eigen::Vector3d> vertices,
         const std::vector<std::vector<int>>& polygons,
         const MeshBuildSettings& settings = MeshBuildSettings(),
         std::string* error = nullptr);

  /** \brief Same as above for triangles given as index triplets. */
  bool
  build (std::vector<Eigen::Vector3d> vertices,
         const std::vector<Eigen::Vector3i>& triangles,
         const MeshBuildSettings& settings = MeshBuildSettings(),
         std::string* error = nullptr);

  bool
  empty () const
  {
    return faces_.empty();
  }
  int
  numVertices () const
  {
    return static_cast<int> (vertices_.size());
  }
  int
  numFaces () const
  {
    return static_cast<int> (faces_.size());
  }
  int
  numEdges () const
  {
    return static_cast<int> (edges_.size());
  }

  const std::vector<Eigen::Vector3d>&
  vertices () const
  {
    return vertices_;
  }
  const Eigen::Vector3d&
  vertex (int v) const
  {
    return vertices_[v];
  }
  const std::vector<Eigen::Vector3i>&
  faces () const
  {
    return faces_;
  }
  const Eigen::Vector3i&
  face (int f) const
  {
    return faces_[f];
  }
  /** \brief Undirected edges, smaller vertex index first. */
  const std::vector<Eigen::Vector2i>&
  edges () const
  {
    return edges_;
  }
  /** \brief `faceEdges(f)[k]` = edge id of (face(f)[k], face(f)[(k+1)%3]). */
  const Eigen::Vector3i&
  faceEdges (int f) const
  {
    return face_edges_[f];
  }

  /** \brief Faces incident to each vertex. */
  const CSRAdjacency&
  vertexFaces () const
  {
    return vertex_faces_;
  }
  /** \brief Vertices sharing an edge with each vertex (sorted ascending). */
  const CSRAdjacency&
  vertexNeighbors () const
  {
    return vertex_neighbors_;
  }
  /** \brief Faces incident to each edge: 1 = boundary, 2 = interior, more =
   * non-manifold. */
  const CSRAdjacency&
  edgeFaces () const
  {
    return edge_faces_;
  }
  /** \brief Edge id joining a and b, or -1. O(degree). */
  int
  findEdge (int a, int b) const;
  /** \brief The face across edge `edge` from face `f`, or -1 on a boundary or
   * non-manifold edge. */
  int
  oppositeFace (int edge, int f) const;

  bool
  isBoundaryEdge (int e) const
  {
    return edge_faces_.degree (e) == 1;
  }
  bool
  isBoundaryVertex (int v) const
  {
    return boundary_vertex_[v] != 0;
  }
  /** \brief Closed loops of boundary vertices (holes and borders), each in
   * boundary-edge order. Boundaries through non-manifold vertices are split where the
   * walk cannot continue. */
  const std::vector<std::vector<int>>&
  boundaryLoops () const
  {
    return boundary_loops_;
  }
  /** \brief Ids of the edges with more than two faces. */
  const std::vector<int>&
  nonManifoldEdges () const
  {
    return non_manifold_edges_;
  }

  const std::vector<Eigen::Vector3d>&
  faceNormals () const
  {
    return face_normals_;
  }
  const std::vector<double>&
  faceAreas () const
  {
    return face_areas_;
  }
  /** \brief Unit vertex normals (angle- or area-weighted, see MeshBuildSettings); zero
   * for isolated vertices. */
  const std::vector<Eigen::Vector3d>&
  vertexNormals () const
  {
    return vertex_normals_;
  }
  /** \brief Mixed Voronoi areas (Meyer et al. 2003): Voronoi for non-obtuse triangles,
   * area/2 at the obtuse corner, area/4 at the others. They sum to the total area. */
  const std::vector<double>&
  vertexAreas () const
  {
    return vertex_areas_;
  }

  /** \brief Component id (0-based) of each face / vertex (-1 for isolated vertices). */
  const std::vector<int>&
  faceComponents () const
  {
    return face_component_;
  }
  const std::vector<int>&
  vertexComponents () const
  {
    return vertex_component_;
  }
  int
  numComponents () const
  {
    return static_cast<int> (diagnostics_.components);
  }

  /** \brief Length of the main diagonal of the axis-aligned bounding box of the used
   * vertices ("D"). */
  double
  boundingBoxDiagonal () const
  {
    return bbox_diagonal_;
  }
  Eigen::AlignedBox3d
  boundingBox () const
  {
    return bbox_;
  }
  /** \brief Mean edge length ("mesh resolution", mr). */
  double
  meanEdgeLength () const
  {
    return mean_edge_length_;
  }
  double
  maxEdgeLength () const
  {
    return max_edge_length_;
  }
  double
  totalArea () const
  {
    return total_area_;
  }

  const MeshDiagnostics&
  diagnostics () const
  {
    return diagnostics_;
  }
  const MeshBuildSettings&
  settings () const
  {
    return settings_;
  }

  /** \brief Applies a rigid (or any affine) motion to the vertices and recomputes the
   * geometry. */
  void
  transform (const Eigen::Isometry3d& motion);

  /** \brief Reverses every face's winding (normals flip) and recomputes the geometry.
   */
  void
  flipOrientation ();

  /** \brief Moves the vertices to `positions` (one finite point per vertex) and
   * recomputes the geometry, keeping faces and topology as they are (a smoothed or
   * deformed copy has the same connectivity, so it need not be rebuilt). Faces that
   * become degenerate are kept (zero area and normal), unlike in build().
   * \return false, with the mesh unchanged, on a count mismatch or a non-finite point.
   */
  bool
  setVertexPositions (std::vector<Eigen::Vector3d> positions,
                      std::string* error = nullptr);

private:
  void
  buildTopology ();
  void
  orient ();
  void
  computeGeometry ();
  void
  computeComponents ();
  void
  computeBoundaryLoops ();

  MeshBuildSettings settings_;
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<Eigen::Vector3i> faces_;
  std::vector<Eigen::Vector2i> edges_;
  std::vector<Eigen::Vector3i> face_edges_;
  CSRAdjacency vertex_faces_;
  CSRAdjacency vertex_neighbors_;
  CSRAdjacency
      vertex_edges_; ///< aligned with vertex_neighbors_: the edge to each neighbour
  CSRAdjacency edge_faces_;
  std::vector<char> boundary_vertex_;
  std::vector<std::vector<int>> boundary_loops_;
  std::vector<int> non_manifold_edges_;
  std::vector<Eigen::Vector3d> face_normals_;
  std::vector<double> face_areas_;
  std::vector<Eigen::Vector3d> vertex_normals_;
  std::vector<double> vertex_areas_;
  std::vector<int> face_component_;
  std::vector<int> vertex_component_;
  Eigen::AlignedBox3d bbox_;
  double bbox_diagonal_ = 0.0;
  double mean_edge_length_ = 0.0;
  double max_edge_length_ = 0.0;
  double total_area_ = 0.0;
  MeshDiagnostics diagnostics_;
};

} // namespace mesh
} // namespace pcl_mchmm
