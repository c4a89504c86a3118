#pragma once

#include <cstdint>
#include <string>

namespace pcl_mchmm {

/** \brief Largest element count (points, vertices, faces, grid cells) a file may
 * declare: far above any mesh or scan here (a 640 x 480 frame is 3e5), far below what
 * would exhaust memory. */
constexpr std::uint64_t kMaxFileElements = std::uint64_t (1) << 27;

/** \brief Largest payload a PCD header may announce (bytes). */
constexpr std::uint64_t kMaxFileBytes = std::uint64_t (1) << 31;

/** \brief Validates a whole PLY file (header and body) before PCL's PLYReader sees it.
 *
 * PCL's reader trusts the header: a negative or huge element count, a count of 2^32, a
 * range grid that does not match `num_cols` x `num_rows`, or a list index past the
 * vertices reach an allocation failure, an assertion or a wild read. This walks the
 * file with our own rules: `ply`, a known `format ... 1.0`, elements with counts up to
 * kMaxFileElements, known property types, a `vertex` element with scalar x, y, z; then
 * every element instance is read (ascii tokens or binary bytes) so that each list fits
 * in the rest of the file, face and range-grid indices name an existing vertex, a
 * range grid has one cell per `num_cols` x `num_rows` and at most one index per cell.
 * \return false with `error` = "<name>: <what>" on the first problem.
 */
bool
checkPLYData (const std::string& bytes,
              std::string* error = nullptr,
              const std::string& name = "<memory>");

/** \brief checkPLYData on the contents of `path`. */
bool
checkPLYFile (const std::string& path, std::string* error = nullptr);

/** \brief Validates a PCD header and the size of its data before PCL's PCDReader sees
 * it.
 *
 * Accepts what PCL writes (v0.7 / v0.6): FIELDS, then SIZE, TYPE and COUNT with one
 * value per field (sizes 1/2/4 for I and U, 4/8 for F), WIDTH x HEIGHT = POINTS up to
 * kMaxFileElements, an optional VIEWPOINT of 7 finite numbers, and DATA ascii, binary
 * or binary_compressed. The data must be able to hold POINTS points (binary: every
 * byte; ascii: at least one character and one separator per value; binary_compressed:
 * the compressed block fits and unpacks to exactly the announced size). \return false
 * with `error` = "<name>: <what>" on the first problem.
 */
bool
checkPCDData (const std::string& bytes,
              std::string* error = nullptr,
              const std::string& name = "<memory>");

/** \brief checkPCDData on the contents of `path`. */
bool
checkPCDFile (const std::string& path, std::string* error = nullptr);

/** \brief Reads a whole file into `bytes`; false with a message when it cannot. */
bool
readWholeFile (const std::string& path,
               std::string& bytes,
               std::string* error = nullptr);

} // namespace pcl_mchmm
