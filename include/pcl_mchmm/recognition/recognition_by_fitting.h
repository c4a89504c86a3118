#pragma once

/** \file recognition_by_fitting.h
 * \brief Cluttered-scene object recognition (GitHub issues #7, #17, method.md §9.3):
 * Mian's "recognition by fitting" loop on MC-HMM correspondences, plus PCL's SHOT + GC,
 * RoPS + GC and FPFH + SampleConsensusPrerejective pipelines as baselines
 * (BaselineSettings), sharing one ICP and one verification stage so the comparison is
 * fair.
 *
 * Units: whatever the meshes use (the generated scenes and the apps use mm). The
 * support radius d_K is one metric length shared by the models and the scene
 * (method.md §0): supports are only comparable when they cover the same physical area.
 *
 * Loop (per scene):
 *   active scene keypoints = all; remaining models = library
 *   repeat:
 *     for each remaining model: candidate poses (MC-HMM: cost matrix -> one-to-one
 *       assignment -> rigid RANSAC; or GC / Hough clusters) -> ICP on the dense
 * surfaces
 *       -> verification (SceneVerifier)
 *     report the verified hypothesis that explains most scene points; remove the scene
 *     region it covers (vertices and keypoints); drop the model
 *   until no hypothesis verifies
 */

#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/features/mchmm_signature.h>
#include <pcl_mchmm/hmm/score_matrix.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>
#include <pcl_mchmm/recognition/scene_verifier.h>
#include <pcl_mchmm/registration/rigid_ransac.h>

#include <pcl/correspondence.h>

#include <Eigen/Core>

#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace pcl_mchmm {
namespace recognition {

/** \brief Which local descriptor produces the model-scene correspondences. */
enum class DescriptorType {
  MCHMM, ///< MC-HMM on saliency keypoints, JR distance (the paper's)
  SHOT,  ///< PCL's SHOT352 on uniformly sampled keypoints (baseline)
  RoPS,  ///< PCL's RoPS (135 floats) on the triangles (baseline)
  FPFH   ///< PCL's FPFH33 (baseline)
};

/** \brief How correspondences become pose hypotheses. */
enum class GroupingType {
  Fitting,     ///< one-to-one assignment + rigid RANSAC (method.md §7.3): one pose per
               ///< model
  GC,          ///< pcl::GeometricConsistencyGrouping: one pose per cluster
  Hough,       ///< pcl::Hough3DGrouping with BOARD frames: one pose per cluster
  Prerejective ///< pcl::SampleConsensusPrerejective per model (FPFH or SHOT
               ///< features): one pose per model
};

/** \brief "mchmm", "shot", "rops" or "fpfh". */
bool
parseDescriptorType (const std::string& name, DescriptorType& type);
bool
parseGroupingType (const std::string& name, GroupingType& type);
std::string
toString (DescriptorType type);
std::string
toString (GroupingType type);
/** \brief The grouping each descriptor's pipeline uses unless told otherwise: fitting
 * for MC-HMM, GC for SHOT and RoPS, prerejective for FPFH. */
GroupingType
defaultGrouping (DescriptorType type);

/** \brief Settings of the PCL baseline pipelines (SHOT / RoPS + GC, FPFH +
 * SampleConsensusPrerejective), as an experienced PCL user would configure them for
 * range scans (issue #17): lengths are fractions of d_K (20 mm in the benchmark, so
 * 0.3 = 6 mm). Chosen on the first 10 seed-1 scenes, then fixed (docs/results.md). */
struct BaselineSettings {
  /// Keypoints: every point of a voxel grid of this pitch, on the scene (default 0.3)
  /// and on the model (default 0.2): the model side is sampled more densely, so that a
  /// scene keypoint has a model keypoint close to the same surface spot.
  double scene_sampling_ratio = 0.3;
  double model_sampling_ratio = 0.2;
  /// Model support surface: SHOT and FPFH resample the model uniformly at this pitch
  /// (default 0.06 = 1.2 mm, the generated scans' pixel footprint), since they count
  /// points and a mesh's vertex density is not a scan's; RoPS, which projects the
  /// vertices, describes a copy split to edges no longer than it. <= 0 keeps the mesh.
  double surface_spacing_ratio = 0.06;
  /// Normals by PCA over this radius (default 0.3), oriented to the scanner on the
  /// scene and outward on the model: 1-ring normals of a noisy scan tilt by ~20 deg.
  double normal_radius_ratio = 0.3;
  /// Descriptor support radii (defaults: SHOT 1.5, RoPS 1.5, FPFH 1.0).
  double shot_radius_ratio = 1.5;
  double rops_radius_ratio = 1.5;
  double fpfh_radius_ratio = 1.0;
  /// The support plane (RecognitionSettings::support_plane_distance_ratio) is removed
  /// from the scene before normals, keypoints and descriptors (default true), as the
  /// PCL pipelines do: the table is no model surface.
  bool remove_support_plane = true;
  /// Matching: each scene keypoint's nearest model descriptor (squared L2), kept when
  /// below this (default +inf: no cut; GC and verification decide). PCL's tutorial
  /// value 0.25 was tuned for other data and left 0.05 of the instances.
  double max_squared_distance = std::numeric_limits<double>::infinity();
  /// GC: consensus size (default 0.3) and threshold (default 4), and at most this many
  /// clusters per model go to ICP + verification, largest first (default 16).
  double gc_size_ratio = 0.3;
  int gc_threshold = 4;
  int hypotheses_per_model = 16;
  /// SampleConsensusPrerejective: iterations (default 20000), k nearest features a
  /// sample draws from (default 3), edge-length similarity (default 0.9), inlier
  /// distance (default 0.5) and the fraction of the model's keypoints that must be
  /// inliers (default 0.05: an instance at 84% occlusion shows ~16% of its surface).
  int prerejective_iterations = 20000;
  int prerejective_randomness = 3;
  double prerejective_similarity = 0.9;
  double prerejective_inlier_ratio = 0.5;
  double prerejective_inclusion_fraction = 0.05;

  /// \return false with a message naming the field when a setting is out of range.
  bool
  validate (std::string* error = nullptr) const;
};

/** \brief Every setting of RecognitionByFitting (defaults tuned on the generated
 * UWA-like scenes, mm). */
struct RecognitionSettings {
  /// d_K, shared by the models and the scene, mesh units (default 20 mm; REQUIRED > 0).
  double support_radius = 20.0;
  /// MC-HMM descriptor settings (support_radius is overwritten by the one above). The
  /// detector's size reference descriptor.saliency.diagonal (<= 0, the default, means
  /// 20 d_K, i.e. d_K = 5% of it as in the paper) is used for the models and the scene
  /// alike, so the saliency filter scales are the same metric lengths on both.
  /// A shorter HMM training than the descriptor's (defaultDescriptor): EM stops at a
  /// gain below 1e-4 nats per observation instead of 1e-6, from the best of 3 k-means
  /// runs instead of 10: 26 instead of 53 EM iterations on average and half the HMM
  /// CPU time over 137 keypoints of the generated scene_002 (bench_recognition,
  /// BM_SceneHmmTraining). On the 50 seed-1 scenes: describing 3.34 -> 2.60 s per
  /// scene, 5 scenes changed, 2 instances more and both false positives gone; on the 12
  /// seed-2 scenes the same rates (3 scenes changed) and no false positive.
  /// The quadric-fit radius of the curvature (shape index, saliency; SHOT's normals
  /// too) is descriptor.curvature_radius_ratio = 0.4 d_K: one metric length for models
  /// and scene. The descriptor's 4 mean edge lengths gave 13.6 mm on the coarse dino
  /// model (3.4 mm edges) and 4.8 mm on the 1.2 mm scans, so the same surface had
  /// different shape indices.
  features::MCHMMSettings descriptor = defaultDescriptor();
  /// Model keypoints: every vertex of a voxel grid of this pitch, as a fraction of d_K
  /// (default 0.5). The saliency detector does not repeat between a full model and a
  /// cluttered partial scan: with saliency keypoints on both sides (`--model-spacing 0
  /// --scene-spacing 0 --scene-keypoints 150 --diagnose`, generated scene_000) only 0,
  /// 1, 4 and 8 of the 40 scene keypoints had a model keypoint of their instance within
  /// 0.5 d_K. So the model side is dense and described offline: any scene keypoint on a
  /// model then has a model keypoint within ~0.4 pitch. <= 0 uses the saliency
  /// detector with `model_keypoints`.
  double model_keypoint_spacing = 0.5;
  /// MC-HMM library models are described on a copy whose triangles are split until no
  /// edge exceeds this fraction of d_K (default 0.1, 2 mm at d_K 20 mm; <= 0 keeps the
  /// mesh). The scans sample a model's surface every ~1.2 mm, but the coarse library
  /// meshes have 2.5-3.9 mm mean edges (up to 28 mm on homer), so the quadric fits and
  /// rings of a model vertex saw a few corners of flat facets where the scene's saw
  /// a dense sampling of them. The split keeps the surface (edge midpoints only) and
  /// the ground truth. Over the 50 seed-1 scenes: 4 more instances (7 gained, 3 lost)
  /// and one false positive more; on the 12 seed-2 scenes one false positive fewer.
  /// The model's ICP / verification samples come from the split mesh too. Meant with
  /// the metric curvature radius (descriptor.curvature_radius_ratio > 0): a per-mesh
  /// radius would shrink with the edges.
  double model_max_edge_ratio = 0.1;
  /// Scene keypoints: a voxel grid of this pitch (fraction of d_K, default 0.6) off
  /// the support plane and away from depth-jump borders. The saliency detector left
  /// only ~40 scene keypoints off the plane on generated scene_000 (257 maxima, most on
  /// the table and its borders), 1-21 per object. On the first 10 benchmark scenes a
  /// 0.75 grid recognised 33 of the 39 instances at <= 84% occlusion, 0.6 35 of 39 (at
  /// ~1.5x the keypoints and time). <= 0 uses the saliency keypoints.
  double scene_keypoint_spacing = 0.6;
  /// Keypoints per model when model_keypoint_spacing <= 0 (default 100); at most this
  /// many per scene (default 400).
  int model_keypoints = 100;
  int scene_keypoints = 400;
  /// Saliency threshold tau on the scene (default 0.05; lower than the models' 0.15,
  /// since the clutter's strongest peaks set the scale of the scene map).
  double scene_saliency_threshold = 0.05;
  /// Scene keypoints within this distance (fraction of d_K, default 0.25) of the
  /// dominant plane (pcl::SACSegmentation, when it holds > 20% of the scene) are not
  /// used: the support table is no library object, and on generated scene_000 about
  /// 100 of the 147 saliency keypoints lay on it or on its depth-jump borders. 0 keeps
  /// them.
  double support_plane_distance_ratio = 0.25;
  /// Scene detector NMS radius and border margin, as fractions of d_K (defaults 0.25
  /// and 0.25, against the models' 0.5 and 0.5). A range scan is cut by depth jumps
  /// everywhere, and the margin and the NMS (whose competitors include the border
  /// vertices) thin the keypoints near every silhouette; denser scene keypoints raise
  /// the chance that one lands on each model keypoint. Measured on the unit test's
  /// two-sphere scan (d_K 15): 6 scene keypoints at 0.5 / 0.5, 8 at 0.25 / 0.25, 10 at
  /// 0.25 / 0.1 - a small effect; keypoint repeatability remains the weak stage.
  double scene_nms_radius_ratio = 0.25;
  double scene_border_margin_ratio = 0.25;
  /// MC-HMM matching score. prefilter_top_k (default 20; 0 = exact JR for every pair)
  /// keeps, per scene keypoint, only the model keypoints with the lowest model-only
  /// dissimilarity (hmm::modelDissimilarity) for the exact JR. Measured on generated
  /// scene_000 with dense models: the best correct model keypoint was within the KL top
  /// 20 for as many scene keypoints as within the exact JR top 20 (50-100% per
  /// instance), at 1/25 of the cost (exact: ~125 s for 5 models x ~550 keypoints x 147
  /// scene keypoints on 2 cores).
  hmm::ScoreMatrixSettings score = defaultScore();
  /// MC-HMM correspondences: > 0 takes the k best model keypoints of every scene
  /// keypoint instead of the one-to-one assignment (default 0 = assignment). First 10
  /// benchmark scenes: k = 2 recognised as many instances (33 of 39) with one false
  /// positive more; on 4 hard scenes (scene_002, 003, 009, 014) k = 1 / 2 / 3 gave 9 /
  /// 12 / 10 of 16 against the assignment's 10.
  int matches_per_scene_keypoint = 0;
  /// Dummy-cost quantile of the one-to-one assignment (default 0.5).
  double assignment_quantile = 0.5;
  /// RANSAC (inlier_threshold <= 0 means 0.5 d_K). The a-contrario test is off by
  /// default (max_false_alarms = +inf): with 4-16 right pairs among ~110 it rejected
  /// true poses, and here the verification stage, not the keypoint consensus, decides.
  /// `ransac.normal_lever` > 0 puts the keypoint normals into the final pose fit (off
  /// by default). At d_K it changed 4 of the 50 seed-1 scenes (+3 / -1 instances, the
  /// one false positive gone) and 1 of the 12 seed-2 scenes (-1 instance in the 84-92%
  /// band): a wash, so it was not made the default. A pose needs 3 inliers, not the
  /// registration default 4: most misses have <= 3 right pairs after the assignment,
  /// and verification rejects the extra clutter poses. 50 seed-1 scenes (with the
  /// shorter HMM training): 3 instances more (197 -> 200 of 221), no false positive, 3
  /// scenes changed and ICP + verification not slower; the 12 seed-2 scenes unchanged.
  registration::RigidRANSACSettings ransac = defaultRansac();
  /// GC grouping of MC-HMM correspondences: consensus size (<= 0 means the RANSAC
  /// inlier threshold) and threshold (default 4); the baselines use BaselineSettings.
  double gc_size = 0.0;
  int gc_threshold = 4;
  /// Hough grouping: bin size (<= 0 means d_K) and threshold (default 4); BOARD frames
  /// on the keypoints with radius d_K.
  double hough_bin = 0.0;
  double hough_threshold = 4.0;
  /// MC-HMM hypotheses per model per round (GC / Hough clusters, largest first;
  /// sequential RANSAC poses for fitting; default 5).
  int max_hypotheses_per_model = 5;
  /// The PCL baselines' own pipeline settings.
  BaselineSettings baseline;
  /// ICP iterations (default 25) and start gate (<= 0 means d_K).
  int icp_iterations = 25;
  double icp_start_gate = 0.0;
  /// ICP early exit (SceneVerifier::icp): after `icp_check_iteration` iterations
  /// (default 10; <= 0 runs every pose to the end), a pose with a visible fraction
  /// below `icp_min_visible_fraction` (default 0.4) stops there and goes to
  /// verification as it is. Most RANSAC poses are wrong and fail verification; on the
  /// first 12 seed-1 scenes the 87 finally accepted poses all had >= 0.517 at iteration
  /// 10, the 582 rejected a median of 0.398: half of them stop, which saves ~1/4 of the
  /// ICP. With the split library models (first 20 scenes): accepted >= 0.415, 41% of
  /// the rejected stop, and no early exit gives the same recognitions.
  int icp_check_iteration = 10;
  double icp_min_visible_fraction = 0.4;
  VerificationSettings verification;
  /// Scene region removed around a recognised model (<= 0 means 2 tau_v).
  double segmentation_radius = 0.0;
  /// (Scene keypoints whose vertex falls in a removed region are dropped with it.)
  /// OpenMP threads for description, matching and the per-model loop (default 2;
  /// results do not depend on it).
  int num_threads = 2;

  static features::MCHMMSettings
  defaultDescriptor ()
  {
    // The first wave's observations on the scans themselves: the v2 default set
    // ([si, slope, rslope, nd] on a smoothed copy) recognised 0.897 instead of 0.931 at
    // <= 84% occlusion on the first 15 seed-1 scenes, with 2 false positives instead of
    // 0 (mchmm_eval_recognition --max-scenes 15 --no-baseline, --preset default against
    // the defaults); the final v2 (pdir in place of rslope) 0.914 with 4 false
    // positives. So recognition keeps v1.
    features::MCHMMSettings s = features::MCHMMSettings::v1();
    s.hmm.tolerance = 1e-4;
    s.hmm.kmeans_restarts = 3;
    s.curvature_radius_ratio = 0.4;
    return s;
  }
  static registration::RigidRANSACSettings
  defaultRansac ()
  {
    registration::RigidRANSACSettings s;
    s.max_false_alarms = std::numeric_limits<double>::infinity();
    s.min_inliers = 3;
    return s;
  }
  static hmm::ScoreMatrixSettings
  defaultScore ()
  {
    hmm::ScoreMatrixSettings s;
    s.prefilter_top_k = 20;
    return s;
  }
};

/** \brief One library model: its mesh (at physical scale), keypoints and descriptors.
 */
struct LibraryModel {
  std::string name;
  std::shared_ptr<const mesh::TriangleMesh> mesh;
  std::vector<Eigen::Vector3d> keypoints, keypoint_normals;
  /// The mesh vertex of each keypoint; -1 for SHOT's and FPFH's resampled points.
  std::vector<int> keypoint_vertices;
  std::vector<features::KeypointDescription> mchmm; ///< one per keypoint (MC-HMM)
  /// PCL baselines: one row per keypoint (352 SHOT, 135 RoPS or 33 FPFH floats).
  Eigen::MatrixXf histograms;
  std::vector<Eigen::Vector3d> samples, sample_normals; ///< for ICP and verification
  /// MC-HMM: the JR self terms L̄_ii, one per keypoint, with the tr(A^T) normalisation
  /// flag they were computed with.
  std::vector<double> self_terms;
  bool self_terms_normalized = true;
};

/** \brief A recognised (or tested) model instance. */
struct RecognitionHypothesis {
  int model = -1;
  std::string name;
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity(); ///< model -> scene
  /// The grouping's pose before ICP (RANSAC / cluster).
  Eigen::Matrix4d initial_pose = Eigen::Matrix4d::Identity();
  int correspondences = 0; ///< candidate pairs given to the grouping
  int pose_inliers = 0;    ///< RANSAC inliers or cluster size
  VerificationResult verification;
  int round = 0; ///< loop iteration that reported it
};

/** \brief Wall-clock seconds per stage (summed over calls). */
struct RecognitionTimings {
  double scene_setup = 0.0; ///< curvature + saliency / sampling + normals
  double scene_describe = 0.0;
  double matching = 0.0;   ///< cost matrices / feature matching
  double hypotheses = 0.0; ///< assignment + RANSAC / grouping
  double icp_verify = 0.0;
  double
  total () const
  {
    return scene_setup + scene_describe + matching + hypotheses + icp_verify;
  }
};

/** \brief Recognition by fitting (Mian et al. 2006) with MC-HMM correspondences, or
 * one of the PCL baseline pipelines (setDescriptor, setGrouping).
 *
 * Usage: setSettings; addModel (describes the full mesh, or loadModel from a cache
 * written by saveModel); setScene; recognize. Deterministic for a given input whatever
 * the thread count.
 */
class RecognitionByFitting {
public:
  RecognitionByFitting();
  ~RecognitionByFitting();

  void
  setSettings (const RecognitionSettings& settings)
  {
    settings_ = settings;
  }
  const RecognitionSettings&
  getSettings () const
  {
    return settings_;
  }
  void
  setDescriptor (DescriptorType type)
  {
    descriptor_ = type;
  }
  DescriptorType
  getDescriptor () const
  {
    return descriptor_;
  }
  void
  setGrouping (GroupingType type)
  {
    grouping_ = type;
  }
  GroupingType
  getGrouping () const
  {
    return grouping_;
  }

  /** \brief Adds a model at its physical scale (same units as the scenes) and describes
   * it with the current descriptor. \return false with a message on failure. */
  bool
  addModel (const std::string& name,
            std::shared_ptr<const mesh::TriangleMesh> mesh,
            std::string* error = nullptr);
  /** \brief Saves model `index`'s keypoints and descriptors (binary PCD) to `path`. */
  bool
  saveModel (int index, const std::string& path, std::string* error = nullptr) const;
  /** \brief Adds a model from a file written by saveModel with the same descriptor and
   * support radius; false (nothing added) when the file is missing, of another
   * descriptor or radius, or of another mesh size. */
  bool
  loadModel (const std::string& name,
             std::shared_ptr<const mesh::TriangleMesh> mesh,
             const std::string& path,
             std::string* error = nullptr);
  int
  numModels () const
  {
    return static_cast<int> (models_.size());
  }
  const LibraryModel&
  model (int index) const
  {
    return models_[index];
  }

  /** \brief Prepares the scene: keypoints and descriptors, verifier index. */
  bool
  setScene (std::shared_ptr<const mesh::TriangleMesh> scene,
            std::string* error = nullptr);
  const std::vector<Eigen::Vector3d>&
  sceneKeypoints () const
  {
    return scene_keypoints_;
  }

  /** \brief Model-scene correspondences of model `index` with PCL's convention
   * (index_query = model keypoint, index_match = scene keypoint, distance = descriptor
   * distance, lower = better), one-to-one, on the active scene keypoints. For MC-HMM
   * these are the assignment pairs of the JR cost matrix. */
  bool
  correspondences (int index, pcl::Correspondences& out) const;

  /** \brief Verifies model `index` at `pose` (model -> scene) against the active scene,
   * without ICP; with `refine`, after the loop's ICP. Diagnostics: applied to the
   * ground-truth pose it tells whether the verifier would accept a perfect hypothesis.
   */
  VerificationResult
  verifyPose (int index, const Eigen::Matrix4d& pose, bool refine = false) const;

  /** \brief Runs the loop; `out` holds the recognised models in the order found. */
  bool
  recognize (std::vector<RecognitionHypothesis>& out, std::string* error = nullptr);

  /** \brief Descriptor cost matrix of model `index` (model keypoints x scene
   * keypoints, lower = better; +inf where not scored) of the current scene. */
  const Eigen::MatrixXd&
  costMatrix (int index) const
  {
    return cost_[index];
  }

  const RecognitionTimings&
  timings () const
  {
    return timings_;
  }

private:
  bool
  describeMesh (const mesh::TriangleMesh::ConstPtr& mesh,
                bool is_scene,
                std::vector<Eigen::Vector3d>& kp,
                std::vector<Eigen::Vector3d>& kn,
                std::vector<int>& kv,
                std::vector<features::KeypointDescription>& mchmm,
                Eigen::MatrixXf& histograms,
                std::string* error);
  /// The PCL baselines' keypoints and histograms (describeMesh's second half).
  bool
  describeBaseline (const mesh::TriangleMesh& mesh,
                    bool is_scene,
                    std::vector<Eigen::Vector3d>& kp,
                    std::vector<Eigen::Vector3d>& kn,
                    std::vector<int>& kv,
                    Eigen::MatrixXf& histograms,
                    std::string* error);
  /// FPFH / SHOT + SampleConsensusPrerejective: model `index`'s pose, if any.
  bool
  prerejectivePose (int index, Eigen::Matrix4d& pose, int& inliers) const;
  void
  hypothesesFor (int model, std::vector<RecognitionHypothesis>& out) const;
  double
  inlierThreshold () const;
  double
  icpStartGate () const;
  /// `pose` refined by the verifier's ICP on `model`'s samples (the ICP settings).
  Eigen::Matrix4d
  refinedPose (const LibraryModel& model, const Eigen::Matrix4d& pose) const;
  double
  saliencyDiagonal () const;
  /// The mesh a library model is described on: `mesh` split by model_max_edge_ratio
  /// for MC-HMM and by baseline.surface_spacing_ratio for RoPS, `mesh` itself for SHOT
  /// and FPFH (they resample the surface on their own).
  bool
  libraryMesh (const std::shared_ptr<const mesh::TriangleMesh>& mesh,
               std::shared_ptr<const mesh::TriangleMesh>& out,
               std::string* error) const;
  /// Samples the model for ICP / verification, caches its JR self terms, adds it.
  void
  addPreparedModel (LibraryModel&& m);
  /// The dominant (support) plane of the scene, (n, d) with n.p + d = 0; zero when
  /// support_plane_distance_ratio is 0 or no plane holds > 30% of the scene.
  Eigen::Vector4d
  supportPlane (const mesh::TriangleMesh& scene) const;
  /// At most scene_keypoints of `candidates`, skipping the dominant (support) plane and
  /// the vertices on or next to a mesh border.
  std::vector<int>
  selectSceneKeypoints (const mesh::TriangleMesh& scene,
                        const std::vector<int>& candidates) const;
  /// Settings a cached model description depends on (saveModel / loadModel).
  std::vector<std::pair<std::string, double>>
  cacheSettings (const mesh::TriangleMesh& mesh) const;

  RecognitionSettings settings_;
  DescriptorType descriptor_ = DescriptorType::MCHMM;
  GroupingType grouping_ = GroupingType::Fitting;
  std::vector<LibraryModel> models_;
  std::shared_ptr<const mesh::TriangleMesh> scene_;
  std::vector<Eigen::Vector3d> scene_keypoints_, scene_normals_;
  std::vector<int> scene_vertices_;
  std::vector<features::KeypointDescription> scene_mchmm_;
  Eigen::MatrixXf scene_histograms_;
  std::vector<char> scene_active_;
  std::vector<Eigen::MatrixXd> cost_; ///< per model: model keypoints x scene keypoints
  std::unique_ptr<SceneVerifier> verifier_;
  RecognitionTimings timings_;
};

/** \brief Pose error of an estimate against ground truth: rotation angle (degrees) and
 * translation distance. */
void
poseError (const Eigen::Matrix4d& estimate,
           const Eigen::Matrix4d& truth,
           double& rotation_deg,
           double& translation);

} // namespace recognition
} // namespace pcl_mchmm
