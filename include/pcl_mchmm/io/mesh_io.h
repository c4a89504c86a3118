#pragma once

#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/PolygonMesh.h>

#include <string>

namespace pcl_mchmm {
namespace io {

/** \brief How range scans (organized clouds) are turned into meshes. */
struct RangeScanSettings {
  /// Triangles with an edge longer than this multiple of the median grid spacing are
  /// depth jumps and are skipped (default 4, unitless). The spacing is measured on the
  /// scan itself.
  double max_edge_factor = 4.0;
  /// Sensor position used to orient the faces (default +z far away: the Stanford
  /// Cyberware scans and our virtual scanner look down -z, so +z is towards the
  /// sensor).
  Eigen::Vector3d viewpoint = Eigen::Vector3d (0.0, 0.0, 1e3);
};

/** \brief What kind of file a mesh came from; it decides how faces are oriented. */
enum class MeshSource { Surface, RangeScan };

/** \brief Loads a triangle mesh as a `pcl::PolygonMesh`.
 *
 * `.off` (own reader), `.ply` and `.obj` (PCL's readers), and `.pcd`. A PLY or PCD
 * holding an *organized* cloud without faces (a Stanford range scan with its
 * `range_grid`, or a depth camera frame) is triangulated over its grid with
 * `pcl::OrganizedFastMesh`, skipping depth jumps; empty cells are dropped, so the
 * returned cloud holds finite points only. An unorganized cloud without faces is an
 * error (it needs a surface reconstruction first). \return false with a message naming
 * the file on any failure; `mesh` is then left empty.
 */
bool
loadPolygonMesh (const std::string& path,
                 pcl::PolygonMesh& mesh,
                 std::string* error = nullptr,
                 MeshSource* source = nullptr,
                 const RangeScanSettings& settings = RangeScanSettings());

/** \brief Loads a file straight into a TriangleMesh (range scans get viewpoint
 * orientation). */
bool
loadTriangleMesh (const std::string& path,
                  mesh::TriangleMesh& mesh,
                  std::string* error = nullptr,
                  const RangeScanSettings& settings = RangeScanSettings());

/** \brief Saves by extension (`.ply` binary, `.off`, `.obj`), atomically (temporary
 * file + rename). */
bool
savePolygonMesh (const std::string& path,
                 const pcl::PolygonMesh& mesh,
                 std::string* error = nullptr);

/** \brief Triangulates an organized cloud over its grid (see loadPolygonMesh); NaN
 * cells are dropped and the polygons index the compacted cloud. `grid_index` (optional)
 * receives the grid cell of each kept point.
 */
bool
triangulateOrganizedCloud (const pcl::PointCloud<pcl::PointXYZ>& organized,
                           pcl::PolygonMesh& mesh,
                           const RangeScanSettings& settings = RangeScanSettings(),
                           std::string* error = nullptr,
                           std::vector<int>* grid_index = nullptr);

/** \brief Builds a TriangleMesh from a PolygonMesh (xyz fields of its cloud; polygons
 * fan-triangulated). */
bool
toTriangleMesh (const pcl::PolygonMesh& polygon_mesh,
                mesh::TriangleMesh& mesh,
                const mesh::MeshBuildSettings& settings = mesh::MeshBuildSettings(),
                std::string* error = nullptr);

/** \brief The reverse: vertices as PointXYZ, faces as polygons (as repaired/oriented by
 * the mesh). */
void
fromTriangleMesh (const mesh::TriangleMesh& mesh, pcl::PolygonMesh& polygon_mesh);

} // namespace io
} // namespace pcl_mchmm
