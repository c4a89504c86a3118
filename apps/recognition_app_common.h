#pragma once

// Shared by mchmm_recognize and mchmm_eval_recognition: command-line settings of the
// recognizer, model library loading (scaled to a physical size, with a descriptor
// cache) and scene loading (faces oriented towards the scanner at the origin).

#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/recognition/recognition_by_fitting.h>

#include <pcl/console/parse.h>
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

inline std::string
recognitionHelp ()
{
  const recognition::RecognitionSettings d;
  std::ostringstream s;
  s << "  --model-size MM        bounding-box diagonal every model is scaled to "
       "(default 275; the\n"
       "                         generated benchmark scenes use --size-range 275,275)\n"
       "  --support-radius R     shared d_K in scene units (default "
    << d.support_radius << ")\n"
    << "  --model-keypoints N    (default " << d.model_keypoints
    << ")  --scene-keypoints N (default " << d.scene_keypoints << ")\n"
    << "  --prefilter K          exact JR only for the K best model-only matches "
       "(default "
    << d.score.prefilter_top_k << ")\n"
    << "  --verify-fraction F    min inliers/(inliers+conflicts) (default "
    << d.verification.min_visible_fraction << ")\n"
    << "  --model-fraction F     min inliers/model samples (default "
    << d.verification.min_model_fraction << ")\n"
    << "  --model-spacing F      model keypoints on a voxel grid of F d_K (default "
    << d.model_keypoint_spacing << "; 0 = saliency keypoints)\n"
    << "  --model-max-edge F     MC-HMM models described with no edge over F d_K "
       "(default "
    << d.model_max_edge_ratio << "; 0 = the mesh as loaded)\n"
    << "  --scene-spacing F      scene keypoints on a voxel grid of F d_K (default "
    << d.scene_keypoint_spacing << "; 0 = saliency keypoints)\n"
    << "  --curvature-ratio F    quadric-fit radius, F d_K (default "
    << d.descriptor.curvature_radius_ratio << ")\n"
    << "  --plane-distance F     drop scene keypoints within F d_K of the support "
       "plane "
       "(default "
    << d.support_plane_distance_ratio << "; 0 keeps them)\n"
    << "  --shot-max-distance D  SHOT baseline: squared-L2 cut of a match (default "
    << d.shot_max_distance << ")\n"
    << "  --shot-radius R        SHOT baseline support radius (default 1.5 d_K)\n"
    << "  --matches-per-keypoint K  MC-HMM: K best model keypoints per scene keypoint "
       "instead\n"
       "                         of the one-to-one assignment (default "
    << d.matches_per_scene_keypoint << ")\n"
    << "  --hough-threshold V    Hough grouping votes (default " << d.hough_threshold
    << ")\n"
    << "  --cache DIR            model descriptor cache (default "
       "/tmp/mchmm_model_cache)\n"
    << "  --ransac-min-inliers N  fewest RANSAC inliers of a pose (default "
    << d.ransac.min_inliers << ")\n"
    << "  --ransac-normal-lever F  keypoint normals join RANSAC's final pose fit, each "
       "like a point\n                         pair F d_K from the centroid (default 0 "
       "= points only)\n"
    << "  --icp-check I          ICP early exit: after I iterations (default "
    << d.icp_check_iteration << "; 0 = off) a pose whose visible fraction is\n"
    << "                         below --icp-min-visible (default "
    << d.icp_min_visible_fraction << ") stops there\n"
    << "  --preset NAME          MC-HMM observations and smoothing of a descriptor "
       "preset: default, paper or v1\n"
    << "                         (recognition keeps its own curvature radius and HMM "
       "training)\n"
    << "  --observations LIST    MC-HMM observation rows (default "
    << geodesic::toString (d.descriptor.observations.rows) << ")\n"
    << "  --hmm-tolerance E      EM stops below a gain of E nats per observation "
       "(default "
    << d.descriptor.hmm.tolerance << ")\n"
    << "  --kmeans-restarts K    k-means runs of the EM initialisation (default "
    << d.descriptor.hmm.kmeans_restarts << ")\n"
    << "  --threads N            (default " << d.num_threads << ")\n";
  return s.str();
}

inline recognition::RecognitionSettings
parseRecognitionSettings (int argc, char** argv)
{
  recognition::RecognitionSettings s;
  // A descriptor preset brings its observations and smoothing; recognition keeps its
  // own curvature radius and HMM training (RecognitionSettings::defaultDescriptor).
  features::MCHMMSettings preset = s.descriptor;
  apps::parsePresetFlags (argc, argv, preset);
  s.descriptor.observations = preset.observations;
  s.descriptor.smoothing_scale = preset.smoothing_scale;
  pcl::console::parse_argument (argc, argv, "--support-radius", s.support_radius);
  pcl::console::parse_argument (argc, argv, "--model-keypoints", s.model_keypoints);
  pcl::console::parse_argument (argc, argv, "--scene-keypoints", s.scene_keypoints);
  pcl::console::parse_argument (argc, argv, "--prefilter", s.score.prefilter_top_k);
  pcl::console::parse_argument (
      argc, argv, "--verify-fraction", s.verification.min_visible_fraction);
  pcl::console::parse_argument (
      argc, argv, "--model-fraction", s.verification.min_model_fraction);
  pcl::console::parse_argument (argc, argv, "--threads", s.num_threads);
  pcl::console::parse_argument (
      argc, argv, "--scene-threshold", s.scene_saliency_threshold);
  pcl::console::parse_argument (argc, argv, "--icp-iterations", s.icp_iterations);
  pcl::console::parse_argument (argc, argv, "--icp-check", s.icp_check_iteration);
  pcl::console::parse_argument (
      argc, argv, "--icp-min-visible", s.icp_min_visible_fraction);
  pcl::console::parse_argument (
      argc, argv, "--assignment-quantile", s.assignment_quantile);
  pcl::console::parse_argument (
      argc, argv, "--ransac-threshold", s.ransac.inlier_threshold);
  pcl::console::parse_argument (
      argc, argv, "--ransac-min-inliers", s.ransac.min_inliers);
  pcl::console::parse_argument (argc, argv, "--shot-max-distance", s.shot_max_distance);
  pcl::console::parse_argument (argc, argv, "--shot-radius", s.shot_radius);
  pcl::console::parse_argument (
      argc, argv, "--matches-per-keypoint", s.matches_per_scene_keypoint);
  pcl::console::parse_argument (
      argc, argv, "--model-spacing", s.model_keypoint_spacing);
  pcl::console::parse_argument (argc, argv, "--model-max-edge", s.model_max_edge_ratio);
  pcl::console::parse_argument (
      argc, argv, "--scene-spacing", s.scene_keypoint_spacing);
  pcl::console::parse_argument (
      argc, argv, "--curvature-ratio", s.descriptor.curvature_radius_ratio);
  pcl::console::parse_argument (
      argc, argv, "--plane-distance", s.support_plane_distance_ratio);
  pcl::console::parse_argument (argc, argv, "--hough-threshold", s.hough_threshold);
  pcl::console::parse_argument (
      argc, argv, "--hmm-tolerance", s.descriptor.hmm.tolerance);
  pcl::console::parse_argument (
      argc, argv, "--kmeans-restarts", s.descriptor.hmm.kmeans_restarts);
  double lever_ratio = 0.0;
  if (pcl::console::parse_argument (argc, argv, "--ransac-normal-lever", lever_ratio) >=
      0)
    s.ransac.normal_lever = lever_ratio * s.support_radius;
  s.num_threads = std::max (1, s.num_threads);
  return s;
}

/** A file path as given, or a bare name looked up in the data folder. */
inline std::string
resolveModelPath (const std::string& name)
{
  if (fileExists (name))
    return name;
  for (const std::string& c : {"models/" + name + ".off",
                               "models/" + name + ".ply",
                               "uwa/" + name + ".ply",
                               "uwa/" + name + ".pcd"}) {
    const std::string p = dataPath (c);
    if (fileExists (p))
      return p;
  }
  return "";
}

/** Loads a scene mesh; faces are oriented towards `viewpoint` (the scanner). */
inline std::shared_ptr<mesh::TriangleMesh>
loadScene (const std::string& path,
           const Eigen::Vector3d& viewpoint,
           std::string& error)
{
  pcl::PolygonMesh pm;
  if (!io::loadPolygonMesh (path, pm, &error))
    return nullptr;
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
