#pragma once

#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

#include <algorithm>
#include <vector>

namespace pcl_mchmm {
namespace geodesic {

/** \brief A local piece of a TriangleMesh, optionally refined by midpoint splits of
 * its long edges, with the adjacency fast marching and contour chaining need and the
 * provenance of every vertex and face.
 *
 * Lighter than a TriangleMesh (no normals, areas, boundary loops, components): it is
 * rebuilt for every keypoint, so every buffer keeps its capacity between keypoints.
 * Faces keep the winding of the original mesh (counter-clockwise about its normal).
 * Midpoint subdivision is planar, so the refined surface and its exact polyhedral
 * geodesics are those of the original patch.
 *
 * Conventions: `face_edges[f][k]` is the edge from corner k to corner (k+1)%3;
 * `edge_faces[e]` holds the one or two faces of edge e, -1 in the second slot on a
 * boundary edge. An edge of the original mesh with more than two faces (non-manifold)
 * gets -1 in both slots: it is treated as a border by unfolding and chaining, while
 * fast marching still crosses it through the vertex->face adjacency.
 */
struct RefinedPatch {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;
  std::vector<Eigen::Vector3i> face_edges;
  std::vector<Eigen::Vector2i> edges;      ///< vertex pairs, no particular order
  std::vector<Eigen::Vector2i> edge_faces; ///< see above
  /// Vertex->face adjacency in CSR form: faces of v are vf_data[vf_offsets[v] ..
  /// vf_offsets[v+1]).
  std::vector<int> vf_offsets;
  std::vector<int> vf_data;

  /// Original-mesh face containing each patch face (every refined face lies inside one
  /// original face).
  std::vector<int> face_origin;
  /// Original-mesh face containing each patch vertex, and the vertex's barycentric
  /// coordinates in it (an original vertex gets one of its faces and a unit vector).
  std::vector<int> vertex_origin_face;
  std::vector<Eigen::Vector3d> vertex_barycentric;
  /// Original vertex id of each patch vertex, -1 for vertices created by refinement.
  std::vector<int> vertex_origin;

  /// Geodesic distance from the keypoint (filled by GeodesicRingExtractor; +inf beyond
  /// the stop distance).
  std::vector<double> distance;

  int keypoint = -1;         ///< patch index of the keypoint (0 for extractor patches)
  int refinement_levels = 0; ///< number of refinement passes (splitLongEdges)
  int original_faces = 0;    ///< faces before refinement
  double max_edge_length = 0.0; ///< longest edge after refinement (mesh units)
  /// The `quantile` edge length of the patch (see PatchBuilder::gatherVertices),
  /// updated by each refinement pass: a robust size that a few long sliver edges do
  /// not dominate (mesh units).
  double reference_edge_length = 0.0;
  /// Radius of the gathered ball (mesh units): geodesic, as measured by the march that
  /// grew it (GeodesicRingExtractor).
  double patch_radius = 0.0;

  int
  numVertices () const
  {
    return static_cast<int> (vertices.size());
  }
  int
  numFaces () const
  {
    return static_cast<int> (faces.size());
  }
  int
  numEdges () const
  {
    return static_cast<int> (edges.size());
  }
  /** \brief The face across edge `e` from face `f`, or -1 (boundary / non-manifold). */
  int
  oppositeFace (int e, int f) const
  {
    const Eigen::Vector2i& ef = edge_faces[e];
    return ef[0] == f ? ef[1] : (ef[1] == f ? ef[0] : -1);
  }

  /** \brief Barycentric vertex areas (a third of each incident face's area), aligned
   * with `vertices`. They sum to the patch area. Computed on demand (the ring
   * extraction does not need them). */
  void
  computeVertexAreas (std::vector<double>& areas) const;

  /** \brief Rebuilds `vf_offsets` / `vf_data` from `faces` (keeps buffer capacity). */
  void
  buildVertexFaces ();
};

/** \brief Barycentric coordinates of p (assumed in the plane of a, b, c) in triangle
 * (a, b, c); (1, 0, 0) for a degenerate triangle. */
Eigen::Vector3d
barycentricCoordinates (const Eigen::Vector3d& p,
                        const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b,
                        const Eigen::Vector3d& c);

/** \brief The longest edge a refined patch may keep at a point x (mesh units): grading
 * x |x - center|, clamped to [grading x min_distance, max_length]. With grading > 0 the
 * faces grow with the distance from the keypoint, as the rings do: a ring of radius r
 * is then a polygon of at least 2 pi / grading sides, and the patch holds
 * O(log(max / min) / grading^2) more faces than a uniform one of max_length. grading
 * <= 0 gives the uniform bound max_length; max_length <= 0 splits every edge (the
 * 1->4 subdivision). */
struct EdgeLengthBound {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double max_length = 0.0;
  double grading = 0.0;
  double min_distance = 0.0;

  double
  squaredAt (const Eigen::Vector3d& x) const
  {
    if (!(max_length > 0.0))
      return 0.0;
    double l = max_length;
    if (grading > 0.0)
      l = std::min (l, grading * std::max (min_distance, (x - center).norm()));
    return l * l;
  }
};

/** \brief Gathers and refines local patches of one mesh; reusable scratch buffers (one
 * per thread). */
class PatchBuilder {
public:
  explicit PatchBuilder (const mesh::TriangleMesh& mesh);

  /** \brief Patch = the faces whose three vertices are listed (e.g.
   * FastMarching::acceptedVertices(): a geodesic ball, which unlike a Euclidean one
   * takes in no other fold). The seed becomes patch vertex 0 whether or not it is
   * listed; duplicates and out-of-range entries are ignored. Fills topology and
   * provenance; no refinement, no vertex->face adjacency yet. `radius` is stored as
   * RefinedPatch::patch_radius; `quantile` (in [0, 1]) selects
   * RefinedPatch::reference_edge_length. \return the number of faces. */
  int
  gatherVertices (int seed,
                  const std::vector<int>& vertices,
                  double radius,
                  RefinedPatch& patch,
                  double quantile = 0.9);

  /** \brief One refinement pass: every edge longer than `bound` at its midpoint is
   * split there; a face with two such edges gets its third
   * split too, so each face stays, becomes 2 (one edge split, towards the opposite
   * corner) or 4 (1->4). The result is conforming, commutes with a reflection of the
   * surface, keeps the winding and
   * the provenance, and splitting every edge is the 1->4 midpoint subdivision. Only
   * what is too long for the rings' accuracy bound is refined, so a mesh whose edges
   * are mostly short enough grows by the few faces that are not. Updates
   * max_edge_length and reference_edge_length (the `quantile` edge of the result).
   * No vertex->face adjacency (call RefinedPatch::buildVertexFaces). \return the
   * number of edges split (0: the patch is unchanged). */
  int
  splitLongEdges (RefinedPatch& patch, const EdgeLengthBound& bound, double quantile);

  const mesh::TriangleMesh&
  mesh () const
  {
    return *mesh_;
  }

private:
  /// The patch of the vertex set in ball_ (seed first).
  int
  build (int seed, double radius, RefinedPatch& patch, double quantile);
  /// The `quantile` of sqrt(lengths_) (squared edge lengths); reorders lengths_.
  double
  quantileLength (double quantile);

  const mesh::TriangleMesh* mesh_;
  std::vector<int> ball_; ///< the patch's vertex set, seed first
  std::vector<unsigned>
      vertex_stamp_; ///< per original vertex: epoch when in the current ball
  std::vector<int>
      vertex_map_; ///< per original vertex: patch index (valid when stamped)
  std::vector<unsigned> face_stamp_; ///< per original face: epoch when already taken
  std::vector<unsigned> edge_stamp_; ///< per original edge: epoch when mapped
  std::vector<int> edge_map_;        ///< per original edge: patch edge index
  unsigned epoch_ = 0;
  // Double buffers for subdivision (swapped with the patch's, so capacities survive
  // across keypoints).
  std::vector<Eigen::Vector3i> faces_next_, face_edges_next_;
  std::vector<Eigen::Vector2i> edges_next_, edge_faces_next_;
  std::vector<int> face_origin_next_;
  std::vector<unsigned char>
      edge_count_;              ///< faces seen per edge while filling edge_faces
  std::vector<double> lengths_; ///< squared edge lengths, for the quantile
  /// splitLongEdges: first new edge of each old edge, and its midpoint vertex or -1.
  std::vector<int> edge_base_, midpoint_;
  std::vector<unsigned char> split_; ///< splitLongEdges: the edges to split
};

} // namespace geodesic
} // namespace pcl_mchmm
