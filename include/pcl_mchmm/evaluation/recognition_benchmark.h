#pragma once

/** \file recognition_benchmark.h
 * \brief The recognition-rate benchmark of mchmm_eval_recognition (issues #7 and
 * #17): one recognition method (descriptor + grouping) run over generated scenes with
 * exact ground truth (recognition/scene_truth.h), scored per instance, binned by
 * occlusion, and summarised. Several methods are run scene by scene, interleaved, so
 * that they see the same machine load (it drifts by 10-20% over a 50-scene run here).
 *
 * Correct = right model, rotation error < 7.5 deg, translation error < 10% of its
 * bounding-box diagonal. A reported model absent from the scene or in a wrong pose is
 * a false positive.
 *
 * Research harness, not public API: these headers are not installed.
 */

#include <pcl_mchmm/recognition/recognition_by_fitting.h>
#include <pcl_mchmm/recognition/scene_truth.h>

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <nlohmann/json.hpp>

#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace evaluation {

/** \brief One ground-truth instance as scored. */
struct ScoredInstance {
  std::string scene, name;
  double occlusion = 1.0;
  bool correct = false;
  /// Pose error of the reported instance of this model (degrees, scene units); -1 when
  /// the model was not reported.
  double rot_err = -1.0, trans_err = -1.0;
  /// The instance's bounding-box diagonal (scene units).
  double diag = 0.0;
};

/** \brief Stage-by-stage account of one ground-truth instance, after
 * RecognitionByFitting::setScene and before recognize():
 *  - keypoints: scene keypoints on the instance (a model keypoint, posed by the truth,
 *    within the RANSAC inlier threshold: a correct pair exists) out of the model
 *    keypoints visible in the scene (posed within d_K / 4 of a scene vertex);
 *  - signatures: for each such scene keypoint, the rank of its best correct model
 *    keypoint in its cost column (rank 0: the descriptor alone finds a correct pair;
 *    costs outside the pre-filter's top k are +inf, so rank >= k = filtered out);
 *  - matching: geometrically correct pairs among the correspondences given to the
 *    grouping;
 *  - verification: whether the true pose itself is accepted (before / after ICP).
 * \param[in] scene_tree the scene's vertices
 * \param[in] model index of the instance's model in `rec`
 * \param[in] model_to_scene the true pose */
nlohmann::json
diagnoseInstance (const recognition::RecognitionByFitting& rec,
                  const pcl::KdTreeFLANN<pcl::PointXYZ>& scene_tree,
                  int model,
                  const Eigen::Matrix4d& model_to_scene);

/** \brief One method (descriptor + grouping) over the scenes, one scene at a time. */
class RecognitionMethodRun {
public:
  /** \param[in] diagnose run diagnoseInstance on every ground-truth instance (its time
   * is not counted as the method's) */
  RecognitionMethodRun (recognition::DescriptorType descriptor,
                        recognition::GroupingType grouping,
                        const recognition::RecognitionSettings& settings,
                        bool diagnose);

  /// The recognizer, to load the model library into before the first scene.
  recognition::RecognitionByFitting&
  recognizer ()
  {
    return rec_;
  }

  /// "descriptor+grouping", e.g. "mchmm+fitting".
  const std::string&
  label () const
  {
    return label_;
  }

  /** \brief Recognises one scene and scores it against `truth`.
   * \param[in] load_seconds the scene's load time (only reported)
   * \param[in] log per-scene results and diagnoses (null: none)
   * \return false with `error` ("NAME: reason") when the recognizer fails */
  bool
  runScene (const std::string& name,
            const recognition::SceneTruth& truth,
            const std::shared_ptr<const mesh::TriangleMesh>& scene,
            double load_seconds,
            std::string* error = nullptr,
            std::ostream* log = nullptr);

  /// Wall time of recognize() over the scenes so far (seconds).
  double
  seconds () const
  {
    return seconds_;
  }

  /// The instances scored so far, in scene order.
  const std::vector<ScoredInstance>&
  instances () const
  {
    return instances_;
  }

  /** \brief The summary JSON over the scenes run so far: rates per 5% occlusion bin
   * (55-95%), at <= 84%, 84-92% and overall, false positives, timings, per scene.
   * \param[in] model_size the library's model diagonal (reported)
   * \param[out] curve_x, curve_y the rate curve (occlusion bin centre in %, rate in %)
   * over the non-empty bins
   * \param[in] log the one-line summary (null: none) */
  nlohmann::json
  finish (double model_size,
          std::vector<double>& curve_x,
          std::vector<double>& curve_y,
          std::ostream* log = nullptr) const;

private:
  bool diagnose_;
  std::string label_;
  recognition::RecognitionByFitting rec_;
  std::vector<ScoredInstance> instances_;
  int false_positives_ = 0;
  double seconds_ = 0.0;
  recognition::RecognitionTimings sum_;
  nlohmann::json per_scene_ = nlohmann::json::array();
};

} // namespace evaluation
} // namespace pcl_mchmm
