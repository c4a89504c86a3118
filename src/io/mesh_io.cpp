#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/io/checked_io.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/off_io.h>

#include <pcl/console/print.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/io/obj_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/search/kdtree.h>
#include <pcl/surface/gp3.h>
#include <pcl/surface/organized_fast_mesh.h>
#include <pcl/conversions.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <sstream>

namespace pcl_mchmm {
namespace io {

namespace {

/// The extension of the file name (a dot in a folder name is not one).
std::string
lowerExtension (const std::string& path)
{
  std::string ext = std::filesystem::path (path).extension().string();
  std::transform (ext.begin(), ext.end(), ext.begin(), [] (unsigned char c) {
    return static_cast<char> (std::tolower (c));
  });
  return ext;
}

bool
fail (std::string* error, const std::string& message)
{
  if (error != nullptr)
    *error = message;
  return false;
}

bool
hasXYZ (const pcl::PCLPointCloud2& cloud)
{
  int found = 0;
  for (const auto& f : cloud.fields)
    found += (f.name == "x" || f.name == "y" || f.name == "z");
  return found == 3;
}

/// Median distance between horizontally or vertically adjacent valid grid cells.
double
medianGridSpacing (const pcl::PointCloud<pcl::PointXYZ>& cloud)
{
  std::vector<float> d;
  const int w = static_cast<int> (cloud.width), h = static_cast<int> (cloud.height);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const auto& p = cloud.at (c, r);
      if (!pcl::isFinite (p))
        continue;
      if (c + 1 < w && pcl::isFinite (cloud.at (c + 1, r)))
        d.push_back (
            (cloud.at (c + 1, r).getVector3fMap() - p.getVector3fMap()).norm());
      if (r + 1 < h && pcl::isFinite (cloud.at (c, r + 1)))
        d.push_back (
            (cloud.at (c, r + 1).getVector3fMap() - p.getVector3fMap()).norm());
    }
  if (d.empty())
    return 0.0;
  std::nth_element (d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

/// Median distance from a point to its nearest other point (0 when all coincide).
double
medianNearestNeighbourDistance (const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud)
{
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud (cloud);
  std::vector<float> d;
  d.reserve (cloud->size());
  pcl::Indices nn (2);
  std::vector<float> d2 (2);
  for (const auto& p : *cloud)
    if (tree.nearestKSearch (p, 2, nn, d2) == 2 && d2[1] > 0.0f)
      d.push_back (std::sqrt (d2[1]));
  if (d.empty())
    return 0.0;
  std::nth_element (d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

/// triangulatePointCloud's failure: the message goes to `error`, or to PCL_ERROR.
bool
cloudFail (std::string* error, const std::string& message)
{
  if (error != nullptr)
    *error = "triangulatePointCloud: " + message;
  else
    PCL_ERROR ("[pcl_mchmm::io::triangulatePointCloud] %s.\n", message.c_str());
  return false;
}

} // namespace

bool
triangulatePointCloud (const pcl::PointCloud<pcl::PointXYZ>& cloud,
                       pcl::PolygonMesh& mesh,
                       const PointCloudSettings& settings,
                       std::string* error,
                       std::string* summary)
{
  mesh = pcl::PolygonMesh();
  const bool bad_settings =
      !(settings.voxel_size >= 0.0) || !std::isfinite (settings.voxel_size) ||
      !(settings.normal_radius_factor > 0.0) ||
      !(settings.search_radius_factor > 0.0) || !(settings.mu > 0.0) ||
      settings.max_nearest_neighbors < 3 ||
      !(settings.min_angle < settings.max_angle) || !settings.viewpoint.allFinite();
  if (bad_settings)
    return cloudFail (
        error,
        "invalid PointCloudSettings (voxel_size >= 0; radius factors, mu > "
        "0; max_nearest_neighbors >= 3; min_angle < max_angle; finite "
        "viewpoint)");
  auto finite = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& p : cloud)
    if (pcl::isFinite (p))
      finite->push_back (p);
  std::ostringstream log;
  log << cloud.size() << " points";
  if (finite->size() < cloud.size())
    log << " (" << cloud.size() - finite->size() << " not finite, dropped)";
  if (finite->size() < 3)
    return cloudFail (error,
                      "the cloud has " + std::to_string (finite->size()) +
                          " finite points; a surface needs at least 3");

  pcl::PointCloud<pcl::PointXYZ>::Ptr points = finite;
  double spacing = settings.voxel_size;
  if (settings.voxel_size > 0.0) {
    points = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setInputCloud (finite);
    const float leaf = static_cast<float> (settings.voxel_size);
    grid.setLeafSize (leaf, leaf, leaf);
    grid.filter (*points);
    log << ", voxel grid " << settings.voxel_size << ": " << points->size()
        << " points";
  }
  else {
    spacing = medianNearestNeighbourDistance (finite);
    log << ", spacing " << spacing << " (median nearest-neighbour distance)";
  }
  if (!(spacing > 0.0) || points->size() < 3)
    return cloudFail (error,
                      "the finite points coincide (no spacing) or too few are left "
                      "after the voxel grid");

  pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> normal_estimation;
  normal_estimation.setNumberOfThreads (
      static_cast<unsigned int> (std::max (0, settings.num_threads)));
  normal_estimation.setInputCloud (points);
  normal_estimation.setRadiusSearch (settings.normal_radius_factor * spacing);
  normal_estimation.setViewPoint (static_cast<float> (settings.viewpoint.x()),
                                  static_cast<float> (settings.viewpoint.y()),
                                  static_cast<float> (settings.viewpoint.z()));
  pcl::PointCloud<pcl::Normal> normals;
  normal_estimation.compute (normals);
  auto oriented = pcl::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  for (std::size_t i = 0; i < points->size() && i < normals.size(); ++i) {
    // A point with too few neighbours for a plane fit has no normal: greedy
    // projection cannot place it.
    if (!std::isfinite (normals[i].normal_x))
      continue;
    pcl::PointNormal p;
    p.getVector3fMap() = (*points)[i].getVector3fMap();
    p.getNormalVector3fMap() = normals[i].getNormalVector3fMap();
    p.curvature = normals[i].curvature;
    oriented->push_back (p);
  }
  if (oriented->size() < points->size())
    log << ", " << points->size() - oriented->size()
        << " without a normal (too few neighbours) dropped";
  if (oriented->size() < 3)
    return cloudFail (error, "fewer than 3 points got a normal");

  auto tree = pcl::make_shared<pcl::search::KdTree<pcl::PointNormal>>();
  pcl::GreedyProjectionTriangulation<pcl::PointNormal> greedy;
  greedy.setSearchRadius (settings.search_radius_factor * spacing);
  greedy.setMu (settings.mu);
  greedy.setMaximumNearestNeighbors (settings.max_nearest_neighbors);
  greedy.setMaximumSurfaceAngle (settings.max_surface_angle);
  greedy.setMinimumAngle (settings.min_angle);
  greedy.setMaximumAngle (settings.max_angle);
  // The normals are PCA normals flipped towards the viewpoint, not a consistent
  // orientation of the surface; TriangleMesh orients the faces afterwards.
  greedy.setNormalConsistency (false);
  greedy.setInputCloud (oriented);
  greedy.setSearchMethod (tree);
  pcl::PolygonMesh result;
  greedy.reconstruct (result);
  if (result.polygons.empty())
    return cloudFail (error,
                      "greedy projection made no triangle (search radius " +
                          std::to_string (settings.search_radius_factor * spacing) +
                          "; a voxel size or a larger search_radius_factor may help)");
  log << "; greedy projection triangulation (search radius "
      << settings.search_radius_factor * spacing << "): " << result.polygons.size()
      << " triangles over " << oriented->size() << " points";
  mesh = std::move (result);
  mesh.header = cloud.header;
  if (summary != nullptr)
    *summary = log.str();
  return true;
}

mesh::MeshBuildSettings
meshBuildSettings (MeshSource source,
                   const RangeScanSettings& range,
                   const PointCloudSettings& cloud)
{
  mesh::MeshBuildSettings build;
  if (source == MeshSource::RangeScan) {
    build.orient_outward = false;
    build.viewpoint = range.viewpoint;
  }
  else if (source == MeshSource::PointCloud && cloud.orient_towards_viewpoint) {
    build.orient_outward = false;
    build.viewpoint = cloud.viewpoint;
  }
  return build;
}

bool
triangulateOrganizedCloud (const pcl::PointCloud<pcl::PointXYZ>& organized,
                           pcl::PolygonMesh& mesh,
                           const RangeScanSettings& settings,
                           std::string* error,
                           std::vector<int>* grid_index)
{
  mesh = pcl::PolygonMesh();
  if (!organized.isOrganized() || organized.width < 2 || organized.height < 2)
    return fail (
        error,
        "triangulateOrganizedCloud: the cloud is not organized (height must be > 1)");
  const double spacing = medianGridSpacing (organized);
  if (!(spacing > 0.0))
    return fail (error,
                 "triangulateOrganizedCloud: no two neighbouring grid cells are valid");

  auto input = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>> (organized);
  pcl::OrganizedFastMesh<pcl::PointXYZ> fast_mesh;
  fast_mesh.setInputCloud (input);
  fast_mesh.setTriangulationType (
      pcl::OrganizedFastMesh<pcl::PointXYZ>::TRIANGLE_ADAPTIVE_CUT);
  fast_mesh.setTrianglePixelSize (1);
  fast_mesh.setViewpoint (settings.viewpoint.cast<float>());
  fast_mesh.setMaxEdgeLength (static_cast<float> (settings.max_edge_factor * spacing));
  std::vector<pcl::Vertices> polygons;
  fast_mesh.reconstruct (polygons);
  if (polygons.empty())
    return fail (error,
                 "triangulateOrganizedCloud: no triangle passed the depth-jump test");

  // Compact: keep the finite points that some triangle uses.
  std::vector<int> remap (organized.size(), -1);
  pcl::PointCloud<pcl::PointXYZ> compact;
  std::vector<int> kept_cells;
  for (auto& poly : polygons)
    for (auto& idx : poly.vertices) {
      if (remap[idx] < 0) {
        remap[idx] = static_cast<int> (compact.size());
        kept_cells.push_back (idx);
        compact.push_back (organized[idx]);
      }
      idx = remap[idx];
    }
  pcl::toPCLPointCloud2 (compact, mesh.cloud);
  mesh.polygons = std::move (polygons);
  mesh.header = organized.header;
  if (grid_index != nullptr)
    *grid_index = std::move (kept_cells);
  return true;
}

bool
loadPolygonMesh (const std::string& path,
                 pcl::PolygonMesh& mesh,
                 std::string* error,
                 MeshSource* source,
                 const RangeScanSettings& settings,
                 const PointCloudSettings& cloud_settings,
                 std::string* note)
{
  mesh = pcl::PolygonMesh();
  if (source != nullptr)
    *source = MeshSource::Surface;
  if (note != nullptr)
    note->clear();
  // No writer of this process may replace a mesh it reads (-o equal to an input).
  noteInputFile (path);
  const std::string ext = lowerExtension (path);
  if (ext == ".off") {
    mesh::PolygonSoup soup;
    if (!mesh::readOFF (path, soup, error))
      return false;
    pcl::PointCloud<pcl::PointXYZ> cloud;
    cloud.resize (soup.vertices.size());
    for (std::size_t i = 0; i < soup.vertices.size(); ++i)
      cloud[i].getVector3fMap() = soup.vertices[i].cast<float>();
    pcl::toPCLPointCloud2 (cloud, mesh.cloud);
    mesh.polygons.resize (soup.polygons.size());
    for (std::size_t i = 0; i < soup.polygons.size(); ++i)
      mesh.polygons[i].vertices.assign (soup.polygons[i].begin(),
                                        soup.polygons[i].end());
    return true;
  }

  // PLY and PCD go through our own validation first, OBJ through tinyobjloader
  // (checked_io.h): PCL's readers trust their input.
  bool loaded = false;
  std::string read_error;
  if (ext == ".ply")
    loaded = loadPLYFileChecked (path, mesh, &read_error);
  else if (ext == ".pcd")
    loaded = loadPCDFileChecked (path, mesh.cloud, &read_error);
  else if (ext == ".obj")
    loaded = loadOBJFileChecked (path, mesh, &read_error);
  else
    return fail (error,
                 path + ": unknown mesh format '" + ext +
                     "' (expected .off, .ply, .obj or .pcd)");
  if (!loaded) {
    mesh = pcl::PolygonMesh();
    return fail (error,
                 read_error.empty() ? path + ": the file could not be read (missing, "
                                             "truncated or malformed)"
                                    : read_error);
  }
  if (!hasXYZ (mesh.cloud)) {
    mesh = pcl::PolygonMesh();
    return fail (error, path + ": the file has no x, y, z vertex fields");
  }
  if (static_cast<std::uint64_t> (mesh.cloud.width) * mesh.cloud.height == 0) {
    mesh = pcl::PolygonMesh();
    return fail (error, path + ": the file holds no vertices");
  }
  if (!mesh.polygons.empty())
    return true;
  if (mesh.cloud.height > 1) {
    pcl::PointCloud<pcl::PointXYZ> organized;
    pcl::fromPCLPointCloud2 (mesh.cloud, organized);
    std::string why;
    if (!triangulateOrganizedCloud (organized, mesh, settings, &why)) {
      mesh = pcl::PolygonMesh();
      return fail (error, path + ": range scan: " + why);
    }
    if (source != nullptr)
      *source = MeshSource::RangeScan;
    if (note != nullptr)
      *note = "a range scan (organized " + std::to_string (organized.width) + " x " +
              std::to_string (organized.height) +
              " cloud) triangulated over its grid (pcl::OrganizedFastMesh): " +
              std::to_string (mesh.polygons.size()) + " triangles";
    return true;
  }
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2 (mesh.cloud, cloud);
  std::string why, summary;
  if (!triangulatePointCloud (cloud, mesh, cloud_settings, &why, &summary)) {
    mesh = pcl::PolygonMesh();
    return fail (error, path + ": an unorganized point cloud without faces: " + why);
  }
  if (source != nullptr)
    *source = MeshSource::PointCloud;
  if (note != nullptr)
    *note = "an unorganized point cloud without faces, triangulated: " + summary;
  return true;
}

bool
toTriangleMesh (const pcl::PolygonMesh& polygon_mesh,
                mesh::TriangleMesh& mesh,
                const mesh::MeshBuildSettings& settings,
                std::string* error)
{
  if (!hasXYZ (polygon_mesh.cloud))
    return fail (error, "toTriangleMesh: the mesh cloud has no x, y, z fields");
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2 (polygon_mesh.cloud, cloud);
  std::vector<Eigen::Vector3d> vertices (cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i)
    vertices[i] = cloud[i].getVector3fMap().cast<double>();
  std::vector<std::vector<int>> polygons (polygon_mesh.polygons.size());
  for (std::size_t i = 0; i < polygons.size(); ++i)
    polygons[i].assign (polygon_mesh.polygons[i].vertices.begin(),
                        polygon_mesh.polygons[i].vertices.end());
  return mesh.build (std::move (vertices), polygons, settings, error);
}

void
fromTriangleMesh (const mesh::TriangleMesh& mesh, pcl::PolygonMesh& polygon_mesh)
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.resize (mesh.numVertices());
  for (int v = 0; v < mesh.numVertices(); ++v)
    cloud[v].getVector3fMap() = mesh.vertex (v).cast<float>();
  polygon_mesh = pcl::PolygonMesh();
  pcl::toPCLPointCloud2 (cloud, polygon_mesh.cloud);
  polygon_mesh.polygons.resize (mesh.numFaces());
  for (int f = 0; f < mesh.numFaces(); ++f)
    polygon_mesh.polygons[f].vertices = {
        mesh.face (f)[0], mesh.face (f)[1], mesh.face (f)[2]};
}

bool
loadTriangleMesh (const std::string& path,
                  mesh::TriangleMesh& mesh,
                  std::string* error,
                  const RangeScanSettings& settings,
                  const PointCloudSettings& cloud_settings,
                  std::string* note)
{
  pcl::PolygonMesh polygon_mesh;
  MeshSource source;
  if (!loadPolygonMesh (
          path, polygon_mesh, error, &source, settings, cloud_settings, note))
    return false;
  const mesh::MeshBuildSettings build =
      meshBuildSettings (source, settings, cloud_settings);
  std::string why;
  if (!toTriangleMesh (polygon_mesh, mesh, build, &why))
    return fail (error, path + ": " + why);
  return true;
}

bool
savePolygonMesh (const std::string& path,
                 const pcl::PolygonMesh& mesh,
                 std::string* error)
{
  const std::string ext = lowerExtension (path);
  if (ext == ".off") {
    mesh::PolygonSoup soup;
    pcl::PointCloud<pcl::PointXYZ> cloud;
    pcl::fromPCLPointCloud2 (mesh.cloud, cloud);
    soup.vertices.resize (cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i)
      soup.vertices[i] = cloud[i].getVector3fMap().cast<double>();
    soup.polygons.resize (mesh.polygons.size());
    for (std::size_t i = 0; i < mesh.polygons.size(); ++i)
      soup.polygons[i].assign (mesh.polygons[i].vertices.begin(),
                               mesh.polygons[i].vertices.end());
    return mesh::writeOFF (path, soup, error);
  }
  if (ext != ".ply" && ext != ".obj")
    return fail (error,
                 path + ": unknown mesh format '" + ext +
                     "' (expected .off, .ply or .obj)");
  // writeFileAtomically keeps the extension on its temporary name: PCL's writers
  // need it.
  return writeFileAtomically (
      path,
      [&] (const std::string& tmp) {
        return (ext == ".ply" ? pcl::io::savePLYFileBinary (tmp, mesh)
                              : pcl::io::saveOBJFile (tmp, mesh)) >= 0;
      },
      error);
}

} // namespace io
} // namespace pcl_mchmm
