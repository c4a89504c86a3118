#pragma once

/** \file scene_verifier.h
 * \brief Visibility-aware verification of a rigid pose of one surface against a range
 * scan (a "scene" seen from a known sensor position): how many of the posed points that
 * the sensor should see lie on the scan, and how many it contradicts (free-space
 * violations: the sensor saw through them, i.e. measured a surface behind them).
 *
 * Shared by recognition (a model hypothesis against a cluttered scene,
 * RecognitionByFitting) and multi-view registration (one view against another view's
 * scan, registration/pair_verification.h), so both reject chance poses by the same
 * reasoning. Lengths in mesh units.
 */

#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace recognition {

/** \brief Settings of the verification stage (SceneVerifier). Lengths in mesh units. */
struct VerificationSettings {
  /// tau_v: a predicted-visible model point "lies on the scene" when a scene vertex is
  /// within this distance (default 0 = 3 x the scene's mean edge length).
  double distance = 0.0;
  /// ... and their normals agree within this angle (default 60 degrees).
  double max_normal_angle_deg = 60.0;
  /// Model points seen at a larger incidence angle are not predicted visible (the
  /// scanner gives no return there; default 75 degrees).
  double max_incidence_deg = 75.0;
  /// Sensor position in the scene frame (default the origin: a scan is in its camera
  /// frame).
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();
  /// Accept when inliers / (inliers + conflicts) >= this (default 0.92, unitless).
  /// Conflicts are predicted-visible model points in front of which the scanner saw
  /// nothing, i.e. where it saw *through* the hypothesised surface. On the 50 generated
  /// benchmark scenes (seed 1) every correct report had >= 0.945 and every false
  /// positive <= 0.902 (at the former default 0.75: 5 false positives).
  double min_visible_fraction = 0.92;
  /// Accept only when the inliers are at least this fraction of all sampled model
  /// points (default 0.04: an object 92 % occluded still shows ~8 % of its surface).
  double min_model_fraction = 0.04;
  /// Model points sampled for ICP and verification (default 3000).
  int model_samples = 3000;
};

/** \brief Verification outcome of one pose. */
struct VerificationResult {
  bool accepted = false;
  int inliers = 0;   ///< predicted-visible model points on the scene surface
  int conflicts = 0; ///< predicted-visible model points the scan contradicts
  int occluded = 0;  ///< predicted-visible points behind the scene surface
  int samples = 0;   ///< model points tested
  int explained = 0; ///< distinct active scene vertices within tau_v of an inlier
  double visible_fraction = 0.0; ///< inliers / (inliers + conflicts)
  double model_fraction = 0.0;   ///< inliers / samples
};

/** \brief Verifies and refines rigid model hypotheses against one scene surface: a k-d
 * tree over the scene vertices and a depth map around the viewpoint (angular grid) for
 * the occlusion reasoning. Scene vertices can be deactivated (segmented away). */
class SceneVerifier {
public:
  SceneVerifier();
  ~SceneVerifier();
  SceneVerifier (const SceneVerifier&) = delete;
  SceneVerifier&
  operator= (const SceneVerifier&) = delete;

  /** \brief Indexes the scene. \return false with a message on an empty mesh. */
  bool
  setScene (std::shared_ptr<const mesh::TriangleMesh> scene,
            const VerificationSettings& settings,
            std::string* error = nullptr);
  double
  distance () const
  {
    return tau_;
  }

  /** \brief Point-to-point ICP of `points` (model frame; normals for the visibility
   * test) onto the active scene, starting at `pose`; the gate shrinks from
   * `start_gate` to 1.5 tau_v over `iterations` iterations. Only predicted-visible
   * points take part. Early exit (off when `check_iteration` <= 0): after that many
   * iterations, a pose whose visible fraction (VerificationResult::visible_fraction)
   * is below `min_visible_fraction` is returned as it is, since it is headed for
   * rejection. \return the refined pose (the input when too few pairs remain). */
  Eigen::Matrix4d
  icp (const std::vector<Eigen::Vector3d>& points,
       const std::vector<Eigen::Vector3d>& normals,
       const Eigen::Matrix4d& pose,
       double start_gate,
       int iterations,
       int check_iteration = 0,
       double min_visible_fraction = 0.0) const;

  /** \brief Scores a pose (see VerificationResult). `explained_vertices` (optional)
   * receives the active scene vertices the inliers cover. */
  VerificationResult
  verify (const std::vector<Eigen::Vector3d>& points,
          const std::vector<Eigen::Vector3d>& normals,
          const Eigen::Matrix4d& pose,
          std::vector<int>* explained_vertices = nullptr) const;

  /** \brief Deactivates the scene vertices within `radius` of the posed points; returns
   * how many were newly deactivated. */
  int
  removeRegion (const std::vector<Eigen::Vector3d>& points,
                const Eigen::Matrix4d& pose,
                double radius);
  bool
  isActive (int vertex) const
  {
    return active_[vertex] != 0;
  }

private:
  /// verify(); `explain` false skips the coverage of the scene (the radius searches
  /// that fill `explained`), which the ICP early exit does not need.
  VerificationResult
  score (const std::vector<Eigen::Vector3d>& points,
         const std::vector<Eigen::Vector3d>& normals,
         const Eigen::Matrix4d& pose,
         bool explain,
         std::vector<int>* explained_vertices) const;

  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<char> active_;
  double tau_ = 0.0;
};

} // namespace recognition
} // namespace pcl_mchmm
