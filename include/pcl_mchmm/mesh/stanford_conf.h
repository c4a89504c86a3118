#pragma once

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace pcl_mchmm {
namespace mesh {

/** \brief One scan of a Stanford `.conf` file and its pose in the common (world) frame.
 */
struct ScanPose {
  std::string
      file; ///< file name as written in the .conf (relative to the .conf's folder)
  Eigen::Isometry3d scan_to_world; ///< p_world = scan_to_world * p_scan
};

/** \brief Reads a Stanford Scanning Repository `.conf` file (lines `bmesh FILE tx ty tz
 * qx qy qz qw`).
 *
 * The verified convention is `p_world = R(q)^T * p + t` (R(q) the usual rotation of the
 * unit quaternion (x, y, z, w)); the naive `R(q) * p + t` puts the bunny scans about 1%
 * into overlap instead of 99%. `camera` lines are skipped. \return false with `error` =
 * "<file>:<line>: ..." on a malformed line.
 */
bool
readStanfordConf (const std::string& path,
                  std::vector<ScanPose>& poses,
                  std::string* error = nullptr);

/** \brief Largest translation a .conf may give (any unit used here is far below). */
constexpr double kMaxConfTranslation = 1e6;

/** \brief Parses .conf text already in memory (readStanfordConf reads the file, then
 * calls this). Every pose must be finite and rigid: translations within
 * kMaxConfTranslation, the quaternion of unit norm (within 1e-3, then normalised).
 * `source_name` prefixes the messages; `poses` is empty on failure. */
bool
parseStanfordConf (const std::string& text,
                   std::vector<ScanPose>& poses,
                   std::string* error = nullptr,
                   const std::string& source_name = "<memory>");

/** \brief Writes poses in the same format and convention (atomically: temporary file +
 * rename). */
bool
writeStanfordConf (const std::string& path,
                   const std::vector<ScanPose>& poses,
                   std::string* error = nullptr);

/** \brief Rotation angle of R_a^T R_b in degrees (the geodesic distance on SO(3)). */
double
rotationErrorDegrees (const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

} // namespace mesh
} // namespace pcl_mchmm
