#pragma once

#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/PolygonMesh.h>

#include <cmath>
#include <string>
#include <vector>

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

/** \brief How unorganized point clouds (no faces, height 1) are turned into meshes:
 * non-finite points dropped, an optional voxel grid, PCA normals
 * (pcl::NormalEstimationOMP), then pcl::GreedyProjectionTriangulation.
 *
 * The radii are multiples of the cloud's spacing s: the voxel size when one is set,
 * else the median distance from a point to its nearest neighbour, measured on the
 * cloud (so the defaults fit any unit and any sampling density).
 */
struct PointCloudSettings {
  /// Voxel-grid leaf size in cloud units (default 0: no voxel grid, the cloud is
  /// triangulated at its own sampling and vertex i is the i-th finite point). A leaf
  /// evens out scans whose density varies, and makes two clouds of different density
  /// (a model and a scene) comparable.
  double voxel_size = 0.0;
  /// Normal-estimation radius in multiples of s (default 3).
  double normal_radius_factor = 3.0;
  /// Greedy projection's search radius, the longest edge it may create, in multiples
  /// of s (default 4).
  double search_radius_factor = 4.0;
  /// Greedy projection's mu: neighbours farther than mu x the nearest neighbour's
  /// distance are not connected, which adapts to local density (default 3, unitless).
  double mu = 3.0;
  /// Neighbours considered per point (default 100).
  int max_nearest_neighbors = 100;
  /// No triangle joins points whose normals differ by more than this (default pi/4,
  /// radians): it keeps sheets that nearly touch apart.
  double max_surface_angle = M_PI / 4.0;
  /// Triangle angles are kept within [min_angle, max_angle] (defaults pi/18 = 10 and
  /// 2 pi/3 = 120 degrees, in radians).
  double min_angle = M_PI / 18.0;
  double max_angle = 2.0 * M_PI / 3.0;
  /// The normals are flipped towards this point, cloud units (default the origin: the
  /// sensor of a scan given in its own frame).
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();
  /// Faces of the TriangleMesh made from the result (loadTriangleMesh,
  /// meshBuildSettings) face the viewpoint when true (one scan of a scene), outward
  /// when false (default: a whole object's cloud).
  bool orient_towards_viewpoint = false;
  /// Normal-estimation threads (default 0: all cores; results do not depend on it).
  int num_threads = 0;
};

/** \brief What kind of file a mesh came from; it decides how faces are oriented. */
enum class MeshSource {
  Surface,   ///< a file with faces
  RangeScan, ///< an organized cloud triangulated over its grid
  PointCloud ///< an unorganized cloud triangulated by greedy projection
};

/** \brief Loads a triangle mesh as a `pcl::PolygonMesh`.
 *
 * `.off` (own reader), `.ply` (PCL's reader, checked first), `.obj` (tinyobjloader) and
 * `.pcd`. A PLY or PCD holding an *organized* cloud without faces (a Stanford range
 * scan with its `range_grid`, or a depth camera frame) is triangulated over its grid
 * with `pcl::OrganizedFastMesh`, skipping depth jumps; empty cells are dropped, so the
 * returned cloud holds finite points only. An *unorganized* cloud without faces (UWA's
 * chef.pcd) is triangulated by triangulatePointCloud with `cloud_settings`. `source`
 * (optional) says which of the three it was, and `note` (optional) receives what was
 * done to a cloud, in words for a log (empty for a file with faces).
 * \return false with a message naming the file on any failure; `mesh` is then left
 * empty.
 */
bool
loadPolygonMesh (const std::string& path,
                 pcl::PolygonMesh& mesh,
                 std::string* error = nullptr,
                 MeshSource* source = nullptr,
                 const RangeScanSettings& settings = RangeScanSettings(),
                 const PointCloudSettings& cloud_settings = PointCloudSettings(),
                 std::string* note = nullptr);

/** \brief How a TriangleMesh is built from a mesh of that source: range scans face
 * `range.viewpoint`; point clouds face `cloud.viewpoint` when
 * cloud.orient_towards_viewpoint, else outward like surfaces. */
mesh::MeshBuildSettings
meshBuildSettings (MeshSource source,
                   const RangeScanSettings& range = RangeScanSettings(),
                   const PointCloudSettings& cloud = PointCloudSettings());

/** \brief Loads a file straight into a TriangleMesh (loadPolygonMesh, then the faces
 * oriented by meshBuildSettings). */
bool
loadTriangleMesh (const std::string& path,
                  mesh::TriangleMesh& mesh,
                  std::string* error = nullptr,
                  const RangeScanSettings& settings = RangeScanSettings(),
                  const PointCloudSettings& cloud_settings = PointCloudSettings(),
                  std::string* note = nullptr);

/** \brief Triangulates an unorganized cloud (see PointCloudSettings): non-finite points
 * are dropped, then the voxel grid (if any), normals and greedy projection. The
 * returned cloud holds the points that got a normal, in their order; a point that no
 * triangle uses stays in it (TriangleMesh counts it as isolated), so that with no voxel
 * grid vertex i is still the i-th finite point. `summary` (optional) receives what was
 * done, for a log. \return false on a cloud with fewer than 3 finite points, no
 * spacing (all points coincide) or no triangle; the reason goes to `error`, or to
 * PCL_ERROR when `error` is null, and `mesh` is left empty.
 */
bool
triangulatePointCloud (const pcl::PointCloud<pcl::PointXYZ>& cloud,
                       pcl::PolygonMesh& mesh,
                       const PointCloudSettings& settings = PointCloudSettings(),
                       std::string* error = nullptr,
                       std::string* summary = nullptr);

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
