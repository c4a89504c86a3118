#pragma once

// The synthetic recognition scene shared by test_recognition and test_evaluation: two
// moved bumpy spheres (25 bumps each) rendered by the virtual scanner (partial, noisy
// views, poses pose_a and pose_b) and a third library model that is absent, with the
// settings that keep their description fast.
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/recognition/recognition_by_fitting.h>
#include <pcl_mchmm/recognition/scene_generator.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <memory>
#include <vector>

namespace pcl_mchmm {
namespace recognition_test {

using namespace pcl_mchmm::recognition;

inline Eigen::Matrix4d
pose (double ax, double ay, double az, double angle_deg, const Eigen::Vector3d& t)
{
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd (angle_deg * M_PI / 180.0,
                         Eigen::Vector3d (ax, ay, az).normalized())
          .toRotationMatrix();
  T.topRightCorner<3, 1>() = t;
  return T;
}

struct Fixture {
  std::vector<std::shared_ptr<mesh::TriangleMesh>> models;
  std::shared_ptr<mesh::TriangleMesh> scene;
  Eigen::Matrix4d pose_a, pose_b;
};

inline const Fixture&
fixture ()
{
  static Fixture f = [] {
    Fixture f;
    for (std::uint64_t seed : {11, 22, 33})
      f.models.push_back (std::make_shared<mesh::TriangleMesh> (
          mesh::makeBumpySphere (40.0, 5, 25, 0.15, seed)));
    f.pose_a = pose (1, 2, 0.5, 50, Eigen::Vector3d (-50, 0, 600));
    f.pose_b = pose (-1, 0.3, 1, 120, Eigen::Vector3d (55, 10, 620));
    std::vector<SceneObject> objects (2);
    objects[0].name = "a";
    objects[0].mesh = f.models[0].get();
    objects[0].model_to_scene = f.pose_a;
    objects[1].name = "b";
    objects[1].mesh = f.models[1].get();
    objects[1].model_to_scene = f.pose_b;
    SceneSettings s;
    s.width = 320;
    s.height = 240;
    s.focal_length_px = 800.0; // 0.75 mm per pixel at 600 mm: a 240 x 180 mm view
    s.noise_sigma = 0.05;
    GeneratedScene g;
    std::string error;
    if (!renderScene (objects, s, nullptr, 7, g, &error))
      ADD_FAILURE() << error;
    pcl::PointCloud<pcl::PointXYZ> cloud (g.camera.width, g.camera.height);
    for (std::size_t p = 0; p < cloud.size(); ++p)
      cloud[p].getVector3fMap() = g.points[p].cast<float>();
    io::RangeScanSettings range;
    range.viewpoint = Eigen::Vector3d::Zero();
    pcl::PolygonMesh pm;
    if (!io::triangulateOrganizedCloud (cloud, pm, range, &error))
      ADD_FAILURE() << error;
    mesh::MeshBuildSettings bs;
    bs.orient_outward = false;
    bs.viewpoint = Eigen::Vector3d::Zero();
    f.scene = std::make_shared<mesh::TriangleMesh>();
    if (!io::toTriangleMesh (pm, *f.scene, bs, &error))
      ADD_FAILURE() << error;
    return f;
  }();
  return f;
}

inline RecognitionSettings
testSettings ()
{
  RecognitionSettings s;
  // d_K = 10 mm on spheres of 40 mm radius: a bbox diagonal of ~14 d_K, like the
  // benchmark's 275 mm models at 20 mm. 25 bumps and an NMS radius of d_K / 4 on the
  // models too: a sphere shows about half its surface, and with 10 bumps, d_K = 15 and
  // the default NMS only 5-9 model keypoints per sphere were visible and 0-5 of them
  // had a scene keypoint within d_K / 4 (too few for RANSAC's a-contrario test).
  s.support_radius = 10.0;
  // Saliency keypoints on both sides (the benchmark defaults use dense grids, tested
  // below): a few dozen keypoints keep this test's description fast.
  s.model_keypoint_spacing = 0.0;
  s.scene_keypoint_spacing = 0.0;
  s.model_keypoints = 80;
  s.descriptor.curvature_radius_ratio =
      0.0; // the descriptor's 4 mean edge lengths per mesh
  s.descriptor.saliency.nms_radius_ratio = 0.25;
  s.scene_keypoints = 150;
  s.scene_saliency_threshold = 0.0;
  // Each sphere gets 5-6 true pairs among 25-40 assignment pairs: with the default
  // Hough threshold of 4 votes (interpolated, so fractional) no cluster survives; 2
  // does and verification removes the rest (3 at a bin of d_K / 2 also fails; 3 at 2
  // d_K finds the spheres but 3-3.7 degrees off).
  s.hough_threshold = 2.0;
  s.descriptor.hmm.max_iterations = 30;
  s.score.prefilter_top_k = 0; // exact JR for every pair (small sets)
  // The spheres' 1.4 mm edges are close to the scan's 0.75 mm pixels, and the curvature
  // radius here is per mesh (4 mean edges), so the models are described as meshed; the
  // split is tested on its own below.
  s.model_max_edge_ratio = 0.0;
  s.num_threads = 2;
  return s;
}

/// The fixture's settings for the PCL baselines: coarser samplings than the
/// benchmark's, so that RoPS on the split spheres stays fast.
inline RecognitionSettings
baselineTestSettings ()
{
  RecognitionSettings s = testSettings();
  s.baseline.scene_sampling_ratio = 0.5;
  s.baseline.model_sampling_ratio = 0.4;
  s.baseline.surface_spacing_ratio = 0.15;
  s.baseline.hypotheses_per_model = 4;
  s.baseline.prerejective_iterations = 5000;
  return s;
}

} // namespace recognition_test
} // namespace pcl_mchmm
