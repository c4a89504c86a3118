#pragma once

#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace geometry {

/** \brief Per-vertex principal curvature estimators (method.md §3.2-3.3).
 *
 * Sign convention everywhere: a curvature is positive where the surface bends away from
 * its normal, i.e. is convex with respect to an outward normal (a sphere of radius R
 * with outward normals has k1 = k2 = +1/R). Flipping the mesh orientation flips every
 * sign.
 */
enum class CurvatureMethod {
  /// Weighted quadric (height-function) fit over a BFS-connected Euclidean ball of
  /// radius r_c, re-fitted
  /// once in the frame of the fitted normal (method.md §3.3). The default; the most
  /// noise-robust.
  Quadric,
  /// Rusinkiewicz 2004: per-face second fundamental form from normal differences along
  /// the edges,
  /// rotated into each vertex frame and averaged with mixed-Voronoi corner-area
  /// weights. 1-ring support,
  /// so its error follows the vertex-normal noise.
  Rusinkiewicz,
  /// Meyer et al. 2003: cotangent mean-curvature normal and angle deficit over the
  /// 1-ring. Very
  /// noise-sensitive; for cross-checks only. Boundary vertices are reported as failed
  /// (the formulas
  /// need a closed 1-ring).
  Meyer
};

/** \brief Settings of computeCurvature(). Lengths are in mesh units unless stated
 * otherwise. */
struct CurvatureSettings {
  /// Estimator (default Quadric).
  CurvatureMethod method = CurvatureMethod::Quadric;
  /// Quadric only: fit radius r_c = radius_factor * mean edge length (default 2.0,
  /// ~2-ring on clean meshes; use 3..4 on range scans and noisy meshes). Unitless.
  double radius_factor = 2.0;
  /// Quadric only: absolute fit radius r_c in mesh units when > 0; overrides
  /// radius_factor (default 0).
  double radius = 0.0;
  /// Quadric only: the ball is enlarged (x1.5 per step, at most 8 steps) until it holds
  /// at least this many vertices, seed included (default 12; values below 6 are treated
  /// as 6).
  int min_neighbors = 12;
  /// Quadric only: §3.3 step 4. When true the quadric is re-fitted once in the frame of
  /// the fitted normal if that normal is tilted (|grad| > 0.05) and the returned normal
  /// is the fitted quadric's normal; when false a single fit in the mesh-normal frame
  /// is used and the mesh normal is returned (default true).
  bool refine_normals = true;
  /// Quadric only: start the fit frame from the Gaussian-weighted mean of the mesh
  /// normals over the ball instead of the seed's own normal (default true). Single
  /// vertex normals on noisy meshes can be tilted by tens of degrees or flipped, which
  /// flips the curvature sign; on clean meshes the two starts give the same result
  /// after the re-fit.
  bool smooth_initial_normal = true;
  /// Quadric only: also fit a constant term z = ... + f, so the quadric need not
  /// interpolate the (noisy) seed vertex (default true). The 5-parameter fit of §3.3
  /// (false) forces the surface through the seed and turns the seed's own noise
  /// directly into curvature: with vertex noise of 0.1 mean edge length its shape-index
  /// RMSE is 1.5x that of the 6-parameter fit; on clean meshes both agree to < 1e-3.
  bool fit_offset = true;
  /// SI := 0 where max(|k1|, |k2|) < planar_guard / mean edge length, because the shape
  /// index of a near-planar point is the angle of two tiny numbers (default 1e-3,
  /// unitless; 0 disables it).
  double planar_guard = 1e-3;
  /// OpenMP threads (default 1; values < 1 mean 1). Results are bit-identical for any
  /// thread count.
  int num_threads = 1;
};

/** \brief Per-vertex curvature output, aligned with the mesh vertices. */
struct CurvatureField {
  /// Principal curvatures, k1 >= k2, in 1 / mesh unit, convex (w.r.t. the outward
  /// normal) positive.
  std::vector<double> k1, k2;
  /// Unit normals the curvature signs refer to: the fitted quadric's normal for Quadric
  /// with refine_normals, otherwise the mesh vertex normal.
  std::vector<Eigen::Vector3d> normals;
  /// Unit tangent direction of k1 (Quadric only); zero at umbilics, at near-planar
  /// vertices (planar guard), at failed vertices and for the other methods.
  std::vector<Eigen::Vector3d> directions;
  /// Shape index (2/pi) atan2(k1 + k2, k1 - k2) in [-1, 1], planar guard applied.
  std::vector<double> shape_index;
  /// 1 where an estimate was computed, 0 where it failed (isolated vertex, singular
  /// fit, Meyer on the boundary); failed vertices get k1 = k2 = SI = 0 and the mesh
  /// normal.
  std::vector<std::uint8_t> valid;
  /// 1 where the estimate was attempted: everywhere after computeCurvature, at the
  /// requested vertices after computeCurvatureAt (elsewhere the field holds zeros and
  /// the mesh normal).
  std::vector<std::uint8_t> computed;
  /// Number of computed vertices whose estimate failed.
  int failed_vertices = 0;
  /// The fit radius actually requested (r_c before enlargement; 0 for the 1-ring
  /// methods).
  double radius = 0.0;
};

/** \brief Koenderink-van Doorn shape index (2/pi) atan2(k1 + k2, k1 - k2), with the
 * arguments sorted so that k1 >= k2. +1 cap, +0.5 ridge, 0 symmetric saddle (and the
 * planar point (0, 0)), -0.5 rut, -1 cup. */
double
shapeIndex (double k1, double k2);

/** \brief Principal curvatures, normals and shape index of every vertex of `mesh`.
 * \return false with a message in `error` when the mesh is empty or a setting is
 * invalid (negative or non-finite radius / radius_factor / planar_guard, or no positive
 * radius at all); `out` is then cleared. Vertices whose estimate fails are counted in
 * `out.failed_vertices`, never NaN.
 */
bool
computeCurvature (const mesh::TriangleMesh& mesh,
                  const CurvatureSettings& settings,
                  CurvatureField& out,
                  std::string* error = nullptr);

/** \brief computeCurvature at `vertices` only, for callers that need a few regions
 * of a large mesh (the describer needs the corners of the faces its rings cross). An
 * `out` that is empty, or was computed at another fit radius, is first reset to
 * "nothing computed"; vertices already computed are skipped, so growing the set costs
 * only the new vertices. Each vertex's values are those computeCurvature gives
 * (bit-identical: a vertex's estimate depends on that vertex alone). `out` must come
 * from this mesh and settings.
 * \return false with `error` as computeCurvature, or on a vertex index out of range
 * (`out` is then left as it was). */
bool
computeCurvatureAt (const mesh::TriangleMesh& mesh,
                    const CurvatureSettings& settings,
                    const std::vector<int>& vertices,
                    CurvatureField& out,
                    std::string* error = nullptr);

} // namespace geometry
} // namespace pcl_mchmm
