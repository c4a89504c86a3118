#include <pcl_mchmm/registration/pair_verification.h>

#include <Eigen/Geometry>

#include <algorithm>

namespace pcl_mchmm {
namespace registration {

bool
VerificationView::setView (std::shared_ptr<const mesh::TriangleMesh> view,
                           const Eigen::Vector3d& viewpoint,
                           const PairVerificationSettings& settings,
                           std::string* error)
{
  points_.clear();
  normals_.clear();
  if (settings.samples < 10) {
    if (error)
      *error = "VerificationView: samples must be >= 10";
    return false;
  }
  if (!viewpoint.allFinite()) {
    if (error)
      *error = "VerificationView: the viewpoint must be finite";
    return false;
  }
  recognition::VerificationSettings scan = settings.scan;
  scan.viewpoint = viewpoint;
  if (!scan_.setScene (view, scan, error))
    return false;
  // An even stride over the vertex list (scanner order: rows of the range image) covers
  // the view uniformly without a random generator, so results do not depend on threads.
  const int n = view->numVertices();
  const int count = std::min (n, settings.samples);
  const auto& N = view->vertexNormals();
  for (int k = 0; k < count; ++k) {
    const int v = static_cast<int> (static_cast<long long> (k) * n / count);
    Eigen::Vector3d normal = N[v];
    if (normal.dot (viewpoint - view->vertex (v)) < 0.0)
      normal = -normal; // facing its own scanner, as SceneVerifier's scene normals
    points_.push_back (view->vertex (v));
    normals_.push_back (normal);
  }
  return true;
}

PairVerificationResult
verifyPair (const VerificationView& target,
            const VerificationView& source,
            const Eigen::Matrix4d& target_from_source,
            const PairVerificationSettings& settings)
{
  PairVerificationResult r;
  if (!target_from_source.allFinite())
    return r;
  r.source_in_target =
      target.scan().verify (source.points(), source.normals(), target_from_source);
  r.target_in_source =
      source.scan().verify (target.points(),
                            target.normals(),
                            Eigen::Isometry3d (target_from_source).inverse().matrix());
  const auto& a = r.source_in_target;
  const auto& b = r.target_in_source;
  r.consistent_fraction = std::min (a.visible_fraction, b.visible_fraction);
  r.overlap_fraction = std::max (a.model_fraction, b.model_fraction);
  r.accepted = a.inliers + a.conflicts >= settings.min_tested_points &&
               b.inliers + b.conflicts >= settings.min_tested_points &&
               r.consistent_fraction >= settings.min_consistent_fraction &&
               r.overlap_fraction >= settings.min_overlap_fraction;
  return r;
}

} // namespace registration
} // namespace pcl_mchmm
