#pragma once

/** \file pair_verification.h
 * \brief Does a pairwise pose explain the overlap? (issue #18 item 2)
 *
 * The a-contrario RANSAC test only asks whether the keypoint inliers could be chance;
 * on partial views with few keypoints, 5-6 chance inliers passed it (poses 13-171
 * degrees off). A pose that is right must also make the *surfaces* agree, as seen by
 * both scanners: posed into view A's frame, the points of view B that A's scanner
 * should see (facing it, not at a grazing angle) either lie on A's scan, are hidden
 * behind it, or fall outside what A scanned; a point that A's scanner saw *through* (A
 * measured a surface behind it: a free-space violation) contradicts the pose. The same
 * test runs from B's side with the inverse pose. This is recognition's SceneVerifier
 * (recognition/scene_verifier.h) with each view as the scene in turn.
 *
 * Lengths in mesh units; every view in its own (scanner) frame.
 */

#include <pcl_mchmm/mesh/triangle_mesh.h>
#include <pcl_mchmm/recognition/scene_verifier.h>

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace registration {

/** \brief Settings of pair verification. */
struct PairVerificationSettings {
  /// How each view acts as the scene (SceneVerifier): `distance` tau_v (default 0 = 3
  /// mean edge lengths of that view), normal agreement, grazing cut-off. Its viewpoint
  /// is replaced by each view's own; its acceptance fields are not used (see below).
  recognition::VerificationSettings scan;
  /// Points drawn from each view (evenly over its vertex list; default 3000).
  int samples = 3000;
  /// Accept only when, in both directions, on-surface points / (on-surface + free-space
  /// violations) reaches this (default 0.9, unitless). Measured on the 45 bunny pairs
  /// (full-resolution scans, test_pair_verification with PCL_MCHMM_ALL_BUNNY_PAIRS=1):
  /// at the true poses the lowest was 0.958 over the pairs with any contact; with the
  /// true pose rotated by 30 degrees about the target's centre the highest was 0.77
  /// (pairs with >= 3% overlap), by 180 degrees 0.25.
  double min_consistent_fraction = 0.9;
  /// ... and at least this fraction of the points of one of the two views lies on the
  /// other's surface (default 0.03). Not a test of correctness by itself (a 30 degree
  /// pose put up to 34% of a bunny view on the other's surface): it keeps pairs that
  /// barely touch, whose ratio above rests on too little surface, out of the graph.
  double min_overlap_fraction = 0.03;
  /// ... and at least this many points take part in the consistency ratio of each
  /// direction (default 30): a fraction of a handful of points means nothing.
  int min_tested_points = 30;
};

/** \brief One view ready for pair verification: its scan indexed from its scanner
 * position, and a sample of its points with sensor-facing normals. */
class VerificationView {
public:
  /** \brief Indexes `view` (its own frame) seen from `viewpoint` (same frame).
   * \return false with a message on an empty or degenerate mesh, a viewpoint
   * behind every point, or samples < 10. */
  bool
  setView (std::shared_ptr<const mesh::TriangleMesh> view,
           const Eigen::Vector3d& viewpoint,
           const PairVerificationSettings& settings,
           std::string* error = nullptr);

  const recognition::SceneVerifier&
  scan () const
  {
    return scan_;
  }
  const std::vector<Eigen::Vector3d>&
  points () const
  {
    return points_;
  }
  const std::vector<Eigen::Vector3d>&
  normals () const
  {
    return normals_;
  }

private:
  recognition::SceneVerifier scan_;
  std::vector<Eigen::Vector3d> points_, normals_;
};

/** \brief Outcome of verifyPair. */
struct PairVerificationResult {
  bool accepted = false;
  /// The source's points posed into the target's scan, and the target's points posed
  /// (inverse motion) into the source's scan.
  recognition::VerificationResult source_in_target, target_in_source;
  /// min over both directions of inliers / (inliers + conflicts).
  double consistent_fraction = 0.0;
  /// max over both directions of inliers / samples.
  double overlap_fraction = 0.0;
};

/** \brief Checks target_from_source in both directions (see the file comment).
 * Thread-safe for concurrent calls on the same views. */
PairVerificationResult
verifyPair (const VerificationView& target,
            const VerificationView& source,
            const Eigen::Matrix4d& target_from_source,
            const PairVerificationSettings& settings);

} // namespace registration
} // namespace pcl_mchmm
