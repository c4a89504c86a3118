#pragma once

#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <string>

namespace pcl_mchmm {
namespace mesh {

/** \brief Settings of Taubin's lambda|mu smoothing (Taubin, "A signal processing
 * approach to fair surface design", SIGGRAPH 1995).
 */
struct TaubinSettings {
  /// lambda|mu step pairs (default 0 = no smoothing). The low-pass filter removes
  /// wavelengths below roughly 2 pi sqrt(iterations) edge lengths, without the
  /// shrinkage of plain Laplacian smoothing.
  int iterations = 0;
  /// Shrinking step (default 0.5, in (0, 1)).
  double lambda = 0.5;
  /// Inflating step (default -0.53: pass-band k_PB = 1/lambda + 1/mu = 0.11).
  double mu = -0.53;
  /// When > 0 (mesh units; default 0), stop before `iterations` once sqrt(n) times the
  /// current mean edge length reaches this smoothing length. The mean edge is
  /// re-measured after every step because noise inflates it: on a noisy copy of a mesh
  /// a count from the input's edges alone would smooth it less than the clean mesh.
  double target_length = 0.0;
  /// OpenMP threads (default 1; the result does not depend on it).
  int num_threads = 1;
};

/** \brief Taubin smoothing with uniform umbrella weights: a copy of `mesh` with the
 * same vertex indices and faces and smoothed positions. Interior vertices move towards
 * the mean of their edge neighbours; border vertices only along the border (towards the
 * mean of their border neighbours), so holes and scan borders keep their shape; a
 * non-manifold or isolated vertex stays where it is.
 *
 * Why here and not VTK's windowed-sinc filter: the describer that needs it belongs to
 * the Eigen-only core, and the filter is a few lines over the mesh's own adjacency.
 * \return false with a message on an empty mesh or bad settings (`out` unchanged).
 * `iterations_done` receives the lambda|mu pairs applied.
 */
bool
smoothTaubin (const TriangleMesh& mesh,
              const TaubinSettings& settings,
              TriangleMesh& out,
              std::string* error = nullptr,
              int* iterations_done = nullptr);

} // namespace mesh
} // namespace pcl_mchmm
