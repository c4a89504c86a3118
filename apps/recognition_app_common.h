#pragma once

// Shared by mchmm_recognize and mchmm_eval_recognition: command-line settings of the
// recognizer, model library loading (scaled to a physical size, with a descriptor
// cache) and scene loading (faces oriented towards the scanner at the origin).

#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/recognition/recognition_by_fitting.h>
#include <pcl_mchmm/recognition/scene_generator.h>

#include <pcl/console/print.h>

#include "app_common.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace apps {

/** The recognizer's flags, shared by mchmm_recognize and mchmm_eval_recognition, bound
 * to `s` (its values are the defaults --help shows), `model_size` (bounding-box
 * diagonal every model is scaled to; 0 keeps the models' own size) and `cache_dir` (the
 * model descriptor cache). */
inline void
addRecognitionOptions (CommandLine& cli,
                       recognition::RecognitionSettings& s,
                       double& model_size,
                       std::string& cache_dir)
{
  // A descriptor preset brings its observations and smoothing; recognition keeps its
  // own curvature radius and HMM training (RecognitionSettings::defaultDescriptor).
  addPresetOptions (cli, s.descriptor.observations.rows, [&s] (const auto& preset) {
    s.descriptor.observations = preset.observations;
    s.descriptor.smoothing_scale = preset.smoothing_scale;
  });
  addRingOptions (cli, s.descriptor.rings);
  auto lever_ratio = std::make_shared<double> (0.0);
  po::options_description g ("Recognition", 100, 50);
  g.add_options() (
      "model-size",
      bound (model_size, "MM"),
      "bounding-box diagonal every model is scaled to (0 = the models' own size, e.g. "
      "UWA files in metres); mchmm_make_scenes places models at the same size by "
      "default") ("cache", bound (cache_dir, "DIR"), "model descriptor cache") (
      "support-radius", bound (s.support_radius, "R"), "shared d_K in scene units") (
      "model-keypoints", bound (s.model_keypoints, "N"), "keypoints per model") (
      "scene-keypoints", bound (s.scene_keypoints, "N"), "cap on scene keypoints") (
      "scene-threshold",
      bound (s.scene_saliency_threshold, "T"),
      "scene saliency threshold tau") (
      "prefilter",
      bound (s.score.prefilter_top_k, "K"),
      "exact JR only for the K best model-only matches") (
      "verify-fraction",
      bound (s.verification.min_visible_fraction, "F"),
      "min inliers/(inliers+conflicts)") (
      "model-fraction",
      bound (s.verification.min_model_fraction, "F"),
      "min inliers/model samples") (
      "model-spacing",
      bound (s.model_keypoint_spacing, "F"),
      "model keypoints on a voxel grid of F d_K (0 = saliency keypoints)") (
      "model-max-edge",
      bound (s.model_max_edge_ratio, "F"),
      "MC-HMM models described with no edge over F d_K (0 = the mesh as loaded)") (
      "scene-spacing",
      bound (s.scene_keypoint_spacing, "F"),
      "scene keypoints on a voxel grid of F d_K (0 = saliency keypoints)") (
      "curvature-ratio",
      bound (s.descriptor.curvature_radius_ratio, "F"),
      "quadric-fit radius, F d_K") (
      "plane-distance",
      bound (s.support_plane_distance_ratio, "F"),
      "drop scene keypoints within F d_K of the support plane (0 keeps them)") (
      "assignment-quantile",
      bound (s.assignment_quantile, "Q"),
      "dummy-cost quantile of the one-to-one assignment") (
      "matches-per-keypoint",
      bound (s.matches_per_scene_keypoint, "K"),
      "MC-HMM: K best model keypoints per scene keypoint instead of the one-to-one "
      "assignment (0 = assignment)") (
      "ransac-threshold",
      bound (s.ransac.inlier_threshold, "D"),
      "RANSAC inlier threshold in scene units (<= 0: 0.5 d_K)") (
      "ransac-min-inliers",
      bound (s.ransac.min_inliers, "N"),
      "fewest RANSAC inliers of a pose") ("ransac-normal-lever",
                                          bound (*lever_ratio, "F"),
                                          "keypoint normals join RANSAC's final pose "
                                          "fit, each like a point pair F d_K from "
                                          "the centroid (0 = points only)") (
      "hough-threshold", bound (s.hough_threshold, "V"), "Hough grouping votes") (
      "icp-iterations", bound (s.icp_iterations, "I"), "ICP iterations") (
      "icp-check",
      bound (s.icp_check_iteration, "I"),
      "ICP early exit: after I iterations (0 = off) a pose whose visible fraction is "
      "below --icp-min-visible stops there") (
      "icp-min-visible",
      bound (s.icp_min_visible_fraction, "F"),
      "visible fraction of the ICP early exit") (
      "baseline-scene-sampling",
      bound (s.baseline.scene_sampling_ratio, "F"),
      "PCL baselines: scene keypoints on a voxel grid of F d_K") (
      "baseline-model-sampling",
      bound (s.baseline.model_sampling_ratio, "F"),
      "PCL baselines: model keypoints on a voxel grid of F d_K") (
      "baseline-normal-radius",
      bound (s.baseline.normal_radius_ratio, "F"),
      "PCL baselines: PCA normals over F d_K") (
      "baseline-max-distance",
      bound (s.baseline.max_squared_distance, "D"),
      "PCL baselines: squared-L2 cut of a nearest-neighbour match (inf = none)") (
      "baseline-gc-size",
      bound (s.baseline.gc_size_ratio, "F"),
      "PCL baselines: GC consensus size, F d_K") ("baseline-gc-threshold",
                                                  bound (s.baseline.gc_threshold, "N"),
                                                  "PCL baselines: GC cluster size") (
      "baseline-hypotheses",
      bound (s.baseline.hypotheses_per_model, "N"),
      "PCL baselines: GC clusters per model that go to ICP + verification") (
      "shot-radius",
      bound (s.baseline.shot_radius_ratio, "F"),
      "SHOT support radius, F d_K") ("rops-radius",
                                     bound (s.baseline.rops_radius_ratio, "F"),
                                     "RoPS support radius, F d_K") (
      "fpfh-radius",
      bound (s.baseline.fpfh_radius_ratio, "F"),
      "FPFH support radius, F d_K") ("prerejective-iterations",
                                     bound (s.baseline.prerejective_iterations, "N"),
                                     "SampleConsensusPrerejective iterations") (
      "prerejective-randomness",
      bound (s.baseline.prerejective_randomness, "K"),
      "SampleConsensusPrerejective: k nearest features per sample") (
      "prerejective-inclusion",
      bound (s.baseline.prerejective_inclusion_fraction, "F"),
      "SampleConsensusPrerejective: fraction of model keypoints that must be inliers") (
      "hmm-tolerance",
      bound (s.descriptor.hmm.tolerance, "E"),
      "EM stops below a gain of E nats per observation") (
      "kmeans-restarts",
      bound (s.descriptor.hmm.kmeans_restarts, "K"),
      "k-means runs of the EM initialisation");
  cli.addGroup (g);
  cli.addThreads (s.num_threads);
  cli.addCheck ([&s, lever_ratio] (const po::variables_map& vm) {
    if (vm.count ("ransac-normal-lever"))
      s.ransac.normal_lever = *lever_ratio * s.support_radius;
    std::string error;
    return s.baseline.validate (&error) ? std::string() : error;
  });
}

/** Loads a scene mesh; faces are oriented towards `viewpoint` (the scanner). A point
 * cloud without faces is triangulated with `cloud` (io::triangulatePointCloud). */
inline std::shared_ptr<mesh::TriangleMesh>
loadScene (const std::string& path,
           const Eigen::Vector3d& viewpoint,
           std::string& error,
           const io::PointCloudSettings& cloud = io::PointCloudSettings())
{
  pcl::PolygonMesh pm;
  io::MeshSource source;
  std::string note;
  if (!io::loadPolygonMesh (path, pm, &error, &source, {}, cloud, &note))
    return nullptr;
  if (source == io::MeshSource::PointCloud)
    std::cerr << path << ": " << note << "\n";
  mesh::MeshBuildSettings bs;
  bs.orient_outward = false;
  bs.viewpoint = viewpoint;
  auto m = std::make_shared<mesh::TriangleMesh>();
  if (!io::toTriangleMesh (pm, *m, bs, &error))
    return nullptr;
  return m;
}

/** Loads a model file scaled so that its bounding-box diagonal is `size` (size <= 0: as
 * is). `scale` receives the factor. */
inline std::shared_ptr<mesh::TriangleMesh>
loadScaledModel (const std::string& path,
                 double size,
                 double& scale,
                 std::string& error)
{
  mesh::TriangleMesh raw;
  if (!io::loadTriangleMesh (path, raw, &error))
    return nullptr;
  scale = size > 0.0 ? size / raw.boundingBoxDiagonal() : 1.0;
  std::vector<Eigen::Vector3d> v = raw.vertices();
  for (auto& p : v)
    p *= scale;
  auto m = std::make_shared<mesh::TriangleMesh>();
  if (!m->build (v, raw.faces(), mesh::MeshBuildSettings(), &error))
    return nullptr;
  return m;
}

/** "K keypoints, S samples, V vertices" of the last model added to `rec` (the mesh it
 * was described on, and its ICP / verification samples). */
inline std::string
modelSummary (const recognition::RecognitionByFitting& rec)
{
  const recognition::LibraryModel& m = rec.model (rec.numModels() - 1);
  return std::to_string (m.keypoints.size()) + " keypoints, " +
         std::to_string (m.samples.size()) + " samples, " +
         std::to_string (m.mesh->numVertices()) + " vertices";
}

/** Adds every model to `rec`, from the cache when it holds them, describing (and
 * caching) otherwise. */
inline bool
loadLibrary (recognition::RecognitionByFitting& rec,
             const std::vector<std::string>& names,
             double size,
             const std::string& cache_dir,
             std::vector<double>* scales = nullptr)
{
  std::error_code ec;
  std::filesystem::create_directories (cache_dir, ec);
  for (const auto& name : names) {
    const std::string path = resolveModelPath (name);
    if (path.empty()) {
      pcl::console::print_error ("error: model '%s' not found\n", name.c_str());
      return false;
    }
    std::string error;
    double scale = 1.0;
    auto mesh = loadScaledModel (path, size, scale, error);
    if (!mesh) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return false;
    }
    if (scales)
      scales->push_back (scale);
    const std::string stem = std::filesystem::path (path).stem().string();
    char tag[256];
    std::snprintf (tag,
                   sizeof (tag),
                   "%s_%s_size%.6g_r%.6g_k%d.pcd",
                   stem.c_str(),
                   recognition::toString (rec.getDescriptor()).c_str(),
                   size,
                   rec.getSettings().support_radius,
                   rec.getSettings().model_keypoints);
    const std::string cache = cache_dir + "/" + tag;
    if (rec.loadModel (stem, mesh, cache, &error)) {
      std::cerr << "model " << stem << ": " << modelSummary (rec) << " (cache " << cache
                << ")\n";
      continue;
    }
    if (!rec.addModel (stem, mesh, &error)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return false;
    }
    if (!rec.saveModel (rec.numModels() - 1, cache, &error))
      pcl::console::print_warn ("warning: %s\n", error.c_str());
    std::cerr << "model " << stem << ": " << modelSummary (rec)
              << " (described, cached to " << cache << ")\n";
  }
  return true;
}

} // namespace apps
} // namespace pcl_mchmm
