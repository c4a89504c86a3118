#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/common/file_checks.h>
#include <pcl_mchmm/mesh/stanford_conf.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace pcl_mchmm {
namespace mesh {

bool
readStanfordConf (const std::string& path,
                  std::vector<ScanPose>& poses,
                  std::string* error)
{
  poses.clear();
  noteInputFile (path);
  std::string text;
  return readWholeFile (path, text, error) &&
         parseStanfordConf (text, poses, error, path);
}

bool
parseStanfordConf (const std::string& text,
                   std::vector<ScanPose>& poses,
                   std::string* error,
                   const std::string& path)
{
  poses.clear();
  std::istringstream in (text);
  std::string line;
  int line_number = 0;
  while (std::getline (in, line)) {
    ++line_number;
    std::istringstream tokens (line);
    std::string keyword;
    if (!(tokens >> keyword) || keyword != "bmesh")
      continue; // blank lines, "camera" and other keywords do not place a scan
    ScanPose pose;
    double t[3], q[4];
    if (!(tokens >> pose.file >> t[0] >> t[1] >> t[2] >> q[0] >> q[1] >> q[2] >>
          q[3])) {
      poses.clear();
      if (error != nullptr)
        *error = path + ":" + std::to_string (line_number) +
                 ": expected 'bmesh FILE tx ty tz qx qy qz qw'";
      return false;
    }
    // A pose must be rigid and finite: a translation of -1e300 turns every point
    // into an infinity downstream (FLANN asserts on it).
    const auto bad = [&] (const std::string& why) {
      poses.clear();
      if (error != nullptr)
        *error = path + ":" + std::to_string (line_number) + ": " + why;
      return false;
    };
    if (!(std::abs (t[0]) <= kMaxConfTranslation) ||
        !(std::abs (t[1]) <= kMaxConfTranslation) ||
        !(std::abs (t[2]) <= kMaxConfTranslation))
      return bad ("the translation is not finite or exceeds 1e6");
    Eigen::Quaterniond quat (q[3], q[0], q[1], q[2]);
    // .conf files print 6 or more digits, so a unit quaternion is within 1e-3 of 1.
    if (!(std::abs (quat.norm() - 1.0) <= 1e-3))
      return bad ("the quaternion is not a unit quaternion (not a rotation)");
    quat.normalize();
    pose.scan_to_world.setIdentity();
    pose.scan_to_world.linear() = quat.toRotationMatrix().transpose();
    pose.scan_to_world.translation() = Eigen::Vector3d (t[0], t[1], t[2]);
    poses.push_back (pose);
  }
  return true;
}

bool
writeStanfordConf (const std::string& path,
                   const std::vector<ScanPose>& poses,
                   std::string* error)
{
  std::ostringstream out;
  out << std::setprecision (10);
  for (const auto& pose : poses) {
    // Inverse of the reading rule: R(q) = linear^T.
    const Eigen::Quaterniond q (
        Eigen::Matrix3d (pose.scan_to_world.linear().transpose()));
    const Eigen::Vector3d t = pose.scan_to_world.translation();
    out << "bmesh " << pose.file << ' ' << t[0] << ' ' << t[1] << ' ' << t[2] << ' '
        << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  }
  return writeTextAtomically (path, out.str(), error);
}

double
rotationErrorDegrees (const Eigen::Matrix3d& a, const Eigen::Matrix3d& b)
{
  const double c = std::clamp (((a.transpose() * b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos (c) * 180.0 / M_PI;
}

} // namespace mesh
} // namespace pcl_mchmm
