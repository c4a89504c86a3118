#include <pcl_mchmm/common/file_checks.h>
#include <pcl_mchmm/io/checked_io.h>

#include <pcl/conversions.h>
#include <pcl/point_types.h>

#include <tiny_obj_loader.h>

#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <sstream>

namespace pcl_mchmm {
namespace io {

namespace {

/// tinyobjloader reads a coordinate it cannot parse as 0; so each `v` line is checked
/// first: 3 to 7 numbers (x y z, an optional w or an r g b colour), each a whole token,
/// finite and within float range. \return the number of `v` lines, or -1 with `error`.
long long
checkVertexLines (const std::string& text, std::string& error)
{
  long long count = 0, line_number = 0;
  std::istringstream lines (text);
  std::string line;
  while (std::getline (lines, line)) {
    ++line_number;
    std::istringstream tokens (line);
    std::string keyword;
    if (!(tokens >> keyword) || keyword != "v")
      continue;
    int values = 0;
    for (std::string token; tokens >> token; ++values) {
      char* end = nullptr;
      const double value = std::strtod (token.c_str(), &end);
      if (end == token.c_str() || *end != '\0' || !std::isfinite (value) ||
          std::abs (value) > std::numeric_limits<float>::max()) {
        error = "line " + std::to_string (line_number) + ": '" + token +
                "' is not a finite coordinate";
        return -1;
      }
    }
    if (values < 3 || values > 7) {
      error = "line " + std::to_string (line_number) + ": a vertex of " +
              std::to_string (values) +
              " numbers (expected x y z, w or r g b optional)";
      return -1;
    }
    ++count;
  }
  return count;
}

} // namespace

bool
loadOBJFileChecked (const std::string& path, pcl::PolygonMesh& mesh, std::string* error)
{
  mesh = pcl::PolygonMesh();
  auto fail = [&] (const std::string& what) {
    mesh = pcl::PolygonMesh();
    if (error != nullptr)
      *error = path + ": " + what;
    return false;
  };
  std::string text;
  if (!readWholeFile (path, text, error))
    return false;
  std::string vertex_error;
  const long long vertex_lines = checkVertexLines (text, vertex_error);
  if (vertex_lines < 0)
    return fail (vertex_error);
  tinyobj::ObjReaderConfig config;
  config.triangulate = false; // TriangleMesh::build fans the polygons itself
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  try {
    // From the text with an empty material library: the reader opens no other file.
    if (!reader.ParseFromString (text, std::string(), config) || !reader.Valid())
      return fail ("not a valid OBJ file (" + reader.Error() + ")");
  }
  catch (const std::exception& e) {
    return fail (std::string ("not a valid OBJ file (") + e.what() + ")");
  }
  const std::vector<tinyobj::real_t>& coordinates = reader.GetAttrib().vertices;
  const std::size_t num_vertices = coordinates.size() / 3;
  if (num_vertices == 0 || coordinates.size() % 3 != 0)
    return fail ("no vertices");
  if (static_cast<long long> (num_vertices) != vertex_lines)
    return fail ("the reader found " + std::to_string (num_vertices) + " of " +
                 std::to_string (vertex_lines) + " vertex lines");
  if (num_vertices > kMaxFileElements)
    return fail ("more than " + std::to_string (kMaxFileElements) + " vertices");
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.resize (num_vertices);
  for (std::size_t i = 0; i < num_vertices; ++i) {
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite (coordinates[3 * i + k]))
        return fail ("vertex " + std::to_string (i + 1) + " is not finite");
    cloud[i].x = coordinates[3 * i];
    cloud[i].y = coordinates[3 * i + 1];
    cloud[i].z = coordinates[3 * i + 2];
  }
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    const tinyobj::mesh_t& faces = shape.mesh;
    std::size_t next = 0;
    for (const unsigned char corners : faces.num_face_vertices) {
      if (corners < 3 || next + corners > faces.indices.size())
        return fail ("a face with fewer than 3 corners or past its indices");
      pcl::Vertices polygon;
      for (unsigned c = 0; c < corners; ++c, ++next) {
        const int v = faces.indices[next].vertex_index;
        if (v < 0 || static_cast<std::size_t> (v) >= num_vertices)
          return fail ("a face names vertex " + std::to_string (v + 1) + " of " +
                       std::to_string (num_vertices));
        polygon.vertices.push_back (static_cast<pcl::index_t> (v));
      }
      mesh.polygons.push_back (std::move (polygon));
    }
  }
  pcl::toPCLPointCloud2 (cloud, mesh.cloud);
  return true;
}

} // namespace io
} // namespace pcl_mchmm
