#pragma once

#include <pcl/common/io.h> // pcl::getFields, pcl::getFieldIndex
#include <pcl/conversions.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/point_cloud.h>
#include <pcl/PolygonMesh.h>

#include <cstdint>
#include <functional>
#include <string>

namespace pcl_mchmm {
namespace io {

/** \brief Reads a PCD file through PCL's PCDReader, after checkPCDFile has validated
 * its header and data size, catching anything PCL throws. Every PCD this project reads
 * (meshes, keypoints, signature and model caches) comes through here, so no file can
 * reach a PCL crash. \return false with a message naming the file; `cloud` is then
 * empty. */
bool
loadPCDFileChecked (const std::string& path,
                    pcl::PCLPointCloud2& cloud,
                    std::string* error = nullptr);

/** \brief The same for a PLY file (checkPLYFile walks header and body first). */
bool
loadPLYFileChecked (const std::string& path,
                    pcl::PCLPointCloud2& cloud,
                    std::string* error = nullptr);

/** \brief A PLY mesh (vertices and faces) through the same check. */
bool
loadPLYFileChecked (const std::string& path,
                    pcl::PolygonMesh& mesh,
                    std::string* error = nullptr);

/** \brief An OBJ mesh (`v` and `f` lines) through tinyobjloader instead of PCL's
 * OBJReader, which indexes past the tokens of a short `v` or `vn` line, writes more
 * normals than vertices, counts tab-separated vertices in its header pass but not in
 * its read pass, and opens any `mtllib` path the file names. Materials, texture
 * coordinates, normals, lines and points are ignored (the mesh is recomputed from the
 * faces); every coordinate must be finite and every face index name a vertex.
 * \return false with a message naming the file; `mesh` is then empty. */
bool
loadOBJFileChecked (const std::string& path,
                    pcl::PolygonMesh& mesh,
                    std::string* error = nullptr);

/** \brief Converts a checked blob to typed points, catching PCL's exceptions. */
bool
fromBlobChecked (const pcl::PCLPointCloud2& blob,
                 const std::string& path,
                 const std::function<void (const pcl::PCLPointCloud2&)>& convert,
                 std::string* error);

/** \brief Converts a blob that `loaded` says was read to typed points; false and an
 * empty `cloud` otherwise. */
template <typename PointT>
bool
toTypedCloud (bool loaded,
              const pcl::PCLPointCloud2& blob,
              const std::string& path,
              pcl::PointCloud<PointT>& cloud,
              std::string* error)
{
  cloud.clear();
  return loaded && fromBlobChecked (
                       blob,
                       path,
                       [&] (const pcl::PCLPointCloud2& b) {
                         // PCL's conversion takes &cloud[0] even of an empty cloud
                         // (undefined behaviour; UBSan on a fuzzed "POINTS 0" file).
                         if (static_cast<std::uint64_t> (b.width) * b.height > 0)
                           pcl::fromPCLPointCloud2 (b, cloud);
                       },
                       error);
}

/** \brief Typed PCD load (as pcl::io::loadPCDFile), checked first. */
template <typename PointT>
bool
loadPCDFileChecked (const std::string& path,
                    pcl::PointCloud<PointT>& cloud,
                    std::string* error = nullptr)
{
  pcl::PCLPointCloud2 blob;
  const bool loaded = loadPCDFileChecked (path, blob, error);
  return toTypedCloud (loaded, blob, path, cloud, error);
}

/** \brief Typed PCD load that also requires every field of PointT in the file, with
 * PCL's element count: pcl::fromPCLPointCloud2 leaves a missing or resized field at
 * zero after a console warning, so a file written with an older layout of a point type
 * (MCHMMSignature gained num_features and a fifth feature) would load as garbage.
 * \return false with a message naming the first such field. */
template <typename PointT>
bool
loadPCDFileWithEveryField (const std::string& path,
                           pcl::PointCloud<PointT>& cloud,
                           std::string* error = nullptr)
{
  pcl::PCLPointCloud2 blob;
  cloud.clear();
  if (!loadPCDFileChecked (path, blob, error))
    return false;
  for (const pcl::PCLPointField& want : pcl::getFields<PointT>()) {
    const int have = pcl::getFieldIndex (blob, want.name);
    if (have >= 0 && blob.fields[have].count == want.count &&
        blob.fields[have].datatype == want.datatype)
      continue;
    if (error != nullptr)
      *error = path + ": field " + want.name +
               (have < 0 ? " is missing" : " has another type or count") +
               " (written by another version? describe again)";
    return false;
  }
  return toTypedCloud (true, blob, path, cloud, error);
}

/** \brief Typed PLY load (as pcl::io::loadPLYFile), checked first. */
template <typename PointT>
bool
loadPLYFileChecked (const std::string& path,
                    pcl::PointCloud<PointT>& cloud,
                    std::string* error = nullptr)
{
  pcl::PCLPointCloud2 blob;
  const bool loaded = loadPLYFileChecked (path, blob, error);
  return toTypedCloud (loaded, blob, path, cloud, error);
}

} // namespace io
} // namespace pcl_mchmm
