#pragma once

#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <string>

namespace pcl_mchmm {
namespace surface {

/** \brief Splits the triangles of `mesh` until no edge is longer than
 * `max_edge_length` (mesh units; REQUIRED > 0), by VTK's vtkAdaptiveSubdivisionFilter.
 *
 * New vertices are edge midpoints, so the surface itself does not change (same area,
 * same boundary, same winding; watertight meshes stay watertight): only its sampling
 * gets denser. Used to describe a coarse library model at a range scan's resolution.
 * The result is rebuilt without re-orientation, so it keeps `mesh`'s face orientation.
 * \return false, with a message in `error`, on an empty mesh or a non-positive or
 * non-finite length; `out` is then left unchanged.
 */
bool
subdivideLongEdges (const mesh::TriangleMesh& mesh,
                    double max_edge_length,
                    mesh::TriangleMesh& out,
                    std::string* error = nullptr);

} // namespace surface
} // namespace pcl_mchmm
