#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl_mchmm {
namespace mesh {

/** \brief Vertices and polygons as read from a file, before any mesh building. */
struct PolygonSoup {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::vector<int>> polygons;
};

/** \brief Reads an ASCII OFF file (PCL has no OFF reader).
 *
 * Accepts the `OFF` keyword alone or with the counts on the same line, `#` comments
 * anywhere, blank lines, the `nv nf ne` header (ne is ignored), polygons of any size,
 * and optional per-face colour values after the indices (ignored). The COFF / NOFF /
 * STOFF variants are read with their per-vertex extras ignored; 4OFF / nOFF (other
 * dimensions) and binary OFF are rejected with a clear message. \return false with
 * `error` = "<file>:<line>: <what>" on a missing file, a bad header, a truncated file,
 * a non-numeric token or a polygon with fewer than 3 corners. Index range is checked by
 * TriangleMesh::build.
 */
bool
readOFF (const std::string& path, PolygonSoup& soup, std::string* error = nullptr);

/** \brief Parses OFF text already in memory; `source_name` prefixes error messages. */
bool
parseOFF (const std::string& text,
          PolygonSoup& soup,
          std::string* error = nullptr,
          const std::string& source_name = "<memory>");

/** \brief Writes an ASCII OFF file atomically (temporary file in the same folder, then
 * rename), with 17 significant digits so that a write/read round trip is exact. */
bool
writeOFF (const std::string& path,
          const PolygonSoup& soup,
          std::string* error = nullptr);

} // namespace mesh
} // namespace pcl_mchmm
