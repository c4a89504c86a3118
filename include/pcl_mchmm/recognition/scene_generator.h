#pragma once

/** \file scene_generator.h
 * \brief UWA-like cluttered scenes with exact ground truth (GitHub issue #7).
 *
 * Mian's UWA scenes are not available, so the recognition benchmark renders its own:
 * 4-5 library models, each scaled to a physical size, are placed on a support plane in
 * random non-intersecting poses, close to and in front of one another; a virtual range
 * scanner (z-buffer rasterisation, pinhole camera) renders the scene, adds depth noise,
 * and the ground truth (pose, occlusion, clutter) is read from the same z-buffer.
 *
 * Frames and units: millimetres. The *scene frame is the camera frame* (as a real
 * scanner outputs its points): camera at the origin, x right, y down, z forward
 * (optical axis), pixel (u, v) centred at image coordinates (u, v). The support plane
 * has its own frame (table top z = 0, z up), placed by `plane_to_scene`.
 *
 * Pure Eigen (pcl_mchmm_core). Triangulating the range image and writing PLY/JSON is
 * the app's job (apps/mchmm_make_scenes.cpp, through pcl_mchmm/io/mesh_io.h).
 */

#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace recognition {

/// The physical size (bounding-box diagonal, mm) of every model, in generated scenes
/// and in the recognizer's library, unless set otherwise (both sides must agree).
constexpr double kDefaultModelDiagonal = 275.0;

/** \brief Pinhole intrinsics in pixels: u = fx x / z + cx, v = fy y / z + cy (pixel
 * centres at integers). */
struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 1200.0;
  double fy = 1200.0;
  double cx = 319.5;
  double cy = 239.5;

  /** \brief Square pixels, principal point at the image centre. */
  static CameraIntrinsics
  fromFocalLength (int width, int height, double focal_length_px);
  /** \brief Horizontal field of view in degrees. */
  double
  horizontalFovDegrees () const;
};

/** \brief How models are oriented before they are dropped onto the plane. */
enum class RotationMode {
  /// Uniform on SO(3) (Shoemake's quaternion method): arbitrary resting orientations;
  /// independent of the
  /// library's "up" conventions.
  Uniform,
  /// `up_axis` of the model turned to the plane normal, then a random yaw and a random
  /// tilt up to
  /// `max_tilt_deg`.
  UprightYaw
};

/** \brief Every setting of the generator (one struct per stage). Lengths in mm, angles
 * in degrees. */
struct SceneSettings {
  // --- Scene content
  // ----------------------------------------------------------------------------------
  /// Fewest models per scene (default 4). Models are drawn from the library without
  /// replacement (each object at most once per scene, as in UWA); a smaller library
  /// gives all its models.
  int min_models = 4;
  /// Most models per scene (default 5).
  int max_models = 5;
  /// Each model is scaled so that the diagonal of its own axis-aligned bounding box is
  /// uniform in [min_diagonal, max_diagonal] (mm). Default 275 for both: a model has
  /// one physical size, the kDefaultModelDiagonal the recognizer scales its library to,
  /// so the documented generate-then-recognise commands agree (UWA's objects span
  /// 150-400 mm; a range is for studies of scale, with a library scaled to match).
  double min_diagonal = kDefaultModelDiagonal;
  double max_diagonal = kDefaultModelDiagonal;
  /// Orientation sampling (default Uniform).
  RotationMode rotation_mode = RotationMode::Uniform;
  /// Model "up" axis for UprightYaw (default +y, the usual graphics convention).
  Eigen::Vector3d up_axis = Eigen::Vector3d::UnitY();
  /// Largest tilt away from upright for UprightYaw (default 25 degrees).
  double max_tilt_deg = 25.0;

  // --- Placement
  // ----------------------------------------------------------------------------------------
  /// Probability that a new model is slid, from the camera's side, into contact with a
  /// random placed model, i.e. put in front of it (default 0.6). This is what produces
  /// the 80-95 % occlusions.
  double front_probability = 0.6;
  /// Probability that a new model is slid into contact with a random placed model from
  /// a random direction, leaning on / touching it (default 0.3). Otherwise the model is
  /// dropped at a random free spot of the cluster disc.
  double lean_probability = 0.3;
  /// Radius of the disc around the plane centre where free models are dropped (default
  /// 200 mm).
  double cluster_radius = 200.0;
  /// Random placements tried per model before the whole scene is restarted (default
  /// 60).
  int placement_attempts = 60;
  /// Scene restarts before generation gives up with an error (default 20).
  int scene_restarts = 20;
  /// A scene in which some model is hidden more than this is restarted (default 0.98):
  /// every placed object is at least partly in the scan, as in UWA, where each listed
  /// object can be seen.
  double max_occlusion = 0.98;
  /// Voxel size of the non-intersection test (default 4 mm). Each model's surface and
  /// interior are voxelised conservatively (every voxel the surface touches is
  /// occupied); two models never share a voxel, so they never intersect, and their gap
  /// is at most about two voxels when they touch.
  double collision_voxel = 4.0;
  /// Side of the square support plane ("table"), centred below the scene centre
  /// (default 900 mm).
  double plane_size = 900.0;
  /// Whether the support plane is rendered (default true: it is part of the scene, as a
  /// table is).
  bool render_plane = true;
  /// Every model must project inside the image with this margin, so occlusion is never
  /// caused by the image border (default 8 pixels).
  int image_margin_px = 8;

  // --- Scanner
  // ------------------------------------------------------------------------------------------
  /// Image size (default 640 x 480, the Minolta Vivid 910 of UWA).
  int width = 640;
  int height = 480;
  /// Focal length in pixels (default 1200: a 30 x 23 degree field of view, a Vivid
  /// "middle" lens).
  double focal_length_px = 1200.0;
  /// Distance from the camera to the aim point above the plane centre (default 1400 mm:
  /// a 750 mm wide view there, about 1.2 mm between neighbouring range points).
  double standoff = 1400.0;
  /// Camera elevation above the table plane (default 15 degrees: low, so front models
  /// hide rear ones; with the defaults, 50 scenes of the 5-model library span 55-95 %
  /// occlusion, a fifth of them above 84 %).
  double elevation_deg = 15.0;
  /// Height of the aim point above the plane (default 100 mm).
  double aim_height = 100.0;
  /// Gaussian depth noise along each ray, standard deviation (default 0.3 mm,
  /// scanner-like). 0 = none.
  double noise_sigma = 0.3;
  /// Surfaces seen at a larger incidence angle (between the ray and the normal) give no
  /// return, as on a real triangulation scanner (default 80 degrees; 90 disables the
  /// cut). Their area does not count as visible.
  double max_incidence_deg = 80.0;
  /// Closest depth rendered (default 10 mm). Triangles crossing it are dropped, not
  /// clipped (the scanner looks at scenes metres away, so this never matters in
  /// generated scenes).
  double near_plane = 10.0;

  /// Master seed (default 1). Scene i uses its own stream derived from (seed, i), so
  /// each scene can be regenerated alone and the output does not depend on the order or
  /// number of scenes generated.
  std::uint64_t seed = 1;

  /** \brief The camera these settings describe. */
  CameraIntrinsics
  camera () const
  {
    return CameraIntrinsics::fromFocalLength (width, height, focal_length_px);
  }
  /** \brief Checks the ranges; false with a message in `error`. */
  bool
  validate (std::string* error = nullptr) const;
};

/** \brief Ground truth of one placed model. */
struct PlacedModel {
  /// Library name (file stem).
  std::string name;
  /// Index in the generator's library (-1 for renderScene inputs without a library).
  int library_index = -1;
  /// Rigid model-to-scene pose applied to the *scaled* model: p_scene = R (scale *
  /// p_model) + t.
  Eigen::Matrix4d model_to_scene = Eigen::Matrix4d::Identity();
  /// Uniform scale applied to the model file's coordinates (mm per model unit).
  double scale = 1.0;
  /// 1 - visible_area / total_area, in [0, 1].
  double occlusion = 1.0;
  /// Model surface area present in the range image (mm^2), from the z-buffer (see
  /// renderScene).
  double visible_area = 0.0;
  /// Area of the scaled model (mm^2).
  double total_area = 0.0;
  /// Mian's per-model clutter: 1 - visible_area / visible scene area.
  double clutter = 1.0;
  /// Range points (pixels with a return) on this model.
  int visible_points = 0;
  /// How it was placed: "free", "lean", "front" or "given" (renderScene input).
  std::string placement = "given";

  /** \brief model_to_scene * diag(scale, scale, scale, 1): maps the model file's
   * vertices directly. */
  Eigen::Matrix4d
  similarity () const;
};

/** \brief A rendered scene: the organized range image and its ground truth. */
struct GeneratedScene {
  CameraIntrinsics camera;
  /// Row-major (index v * width + u) range points in the scene (camera) frame, mm; NaN
  /// where there is no return (background, grazing surfaces).
  std::vector<Eigen::Vector3d> points;
  /// Per pixel: index into `models` of the surface the point lies on, -1 for the plane
  /// or no return.
  std::vector<int> model_ids;
  /// Per pixel: face of that model (in the model's own face indexing), -1 otherwise.
  std::vector<int> face_ids;
  /// Noise-free z (depth along the optical axis) of the z-buffer winner, +infinity
  /// where nothing was hit (kept even where a grazing angle suppressed the return).
  std::vector<double> depth;
  std::vector<PlacedModel> models;
  /// Pose of the support plane (its frame: table top z = 0, z up) in the scene frame.
  Eigen::Matrix4d plane_to_scene = Eigen::Matrix4d::Identity();
  bool has_plane = false;
  /// Area of all surface present in the range image, models and plane (mm^2).
  double scene_area = 0.0;
  /// Scene clutter: 1 - (sum of visible model area) / scene_area (method.md 9.3, summed
  /// over the models).
  double clutter = 0.0;
  /// Pixels with a return.
  int valid_points = 0;
  /// The seed the scene was generated from (for the record).
  std::uint64_t seed = 0;
};

/** \brief A z-buffer rasteriser of triangle meshes for a pinhole camera (the virtual
 * range scanner).
 *
 * Pixel (u, v) samples the ray through image point (u, v) (its centre). A triangle
 * covers the pixel when the centre is inside its projection (edge functions; points
 * exactly on an edge follow a top-left rule, so two triangles sharing an edge never
 * both claim a pixel). Depth is the exact z of the ray-plane intersection, so a plane
 * gives the analytic depth at every pixel. Triangles are two-sided (open meshes show
 * their inside). Ties in depth keep the first drawn triangle, so the result is
 * deterministic.
 */
class VirtualRangeScanner {
public:
  explicit VirtualRangeScanner (const CameraIntrinsics& camera,
                                double near_plane = 10.0);

  /** \brief Empties the buffers. */
  void
  clear ();

  /** \brief Rasterises triangles given in the camera frame. `object_id` (>= 0) is
   * stored per won pixel along with the face index. Triangles with a corner nearer than
   * the near plane are skipped. */
  void
  addMesh (const std::vector<Eigen::Vector3d>& camera_vertices,
           const std::vector<Eigen::Vector3i>& faces,
           int object_id);

  const CameraIntrinsics&
  camera () const
  {
    return camera_;
  }
  /// z of the nearest surface per pixel, +infinity where none.
  const std::vector<double>&
  depth () const
  {
    return depth_;
  }
  /// Object id of the winner per pixel, -1 where none.
  const std::vector<int>&
  objectIds () const
  {
    return object_ids_;
  }
  /// Face index (within its mesh) of the winner per pixel, -1 where none.
  const std::vector<int>&
  faceIds () const
  {
    return face_ids_;
  }

  /** \brief The ray through pixel centre (u, v), scaled to z = 1. */
  Eigen::Vector3d
  ray (int u, int v) const;

  /** \brief Surface area seen by pixel (u, v) on a surface at depth z with unit normal
   * n: the pixel's footprint z^2 / (fx fy) on the plane z = const, projected along the
   * ray onto the surface, z^2 / (fx fy) * |d_z| / |n . d| for the unit ray d.
   * `min_cosine` (> 0) clamps |n . d| so grazing pixels cannot blow up (at the cost of
   * a bias: on a smooth silhouette, min_cosine / 2 of the visible area is lost). */
  double
  pixelArea (int u,
             int v,
             double z,
             const Eigen::Vector3d& normal,
             double min_cosine = 0.05) const;

private:
  CameraIntrinsics camera_;
  double near_plane_;
  std::vector<double> depth_;
  std::vector<int> object_ids_;
  std::vector<int> face_ids_;
};

/** \brief Whether `m` is a finite rigid transform: orthonormal rotation part with
 * determinant +1 (within `tolerance`, default 1e-6, on every entry of R^T R - I, and
 * 3 x tolerance on the determinant) and a last row of (0, 0, 0, 1). Poses estimated in
 * float (PCL's grouping and registration) need ~1e-3. */
bool
isRigid (const Eigen::Matrix4d& m, double tolerance = 1e-6);

/** \brief One object for renderScene: a model (in its own units), its scale and its
 * rigid pose. */
struct SceneObject {
  std::string name;
  const mesh::TriangleMesh* mesh = nullptr;
  double scale = 1.0;
  /// Rigid pose of the scaled model in the scene frame.
  Eigen::Matrix4d model_to_scene = Eigen::Matrix4d::Identity();
  int library_index = -1;
  std::string placement = "given";
};

/** \brief Renders objects (and, when `plane_to_scene` is given, the support plane of
 * side settings.plane_size) with the scanner of `settings`, adds the depth noise
 * (stream `noise_seed`) and computes the ground truth.
 *
 * Visible area: every pixel with a return adds, to the model that won it, the area of
 * its back-projection onto the winning face (VirtualRangeScanner::pixelArea with the
 * face's normal). Pixel centres sample the image uniformly, so the sum is an unbiased
 * estimate of the visible surface area whatever the mesh resolution (a face smaller
 * than a pixel wins a pixel with probability proportional to its projected area), and
 * it counts exactly what the scan contains: no more (hidden and back faces never win),
 * no less. The pixel's own noise is ignored; grazing pixels beyond max_incidence_deg
 * give no return and no area. \return false with a message on bad input (null mesh,
 * non-rigid pose, invalid settings).
 */
bool
renderScene (const std::vector<SceneObject>& objects,
             const SceneSettings& settings,
             const Eigen::Matrix4d* plane_to_scene,
             std::uint64_t noise_seed,
             GeneratedScene& scene,
             std::string* error = nullptr);

/** \brief The random scene generator: a model library plus SceneSettings. */
class SceneGenerator {
public:
  explicit SceneGenerator (const SceneSettings& settings = SceneSettings());

  /** \brief Adds a library model (any units; it is rescaled per placement).
   * \return false with a message when the mesh is empty or degenerate. */
  bool
  addModel (const std::string& name,
            const mesh::TriangleMesh& mesh,
            std::string* error = nullptr);

  int
  numModels () const
  {
    return static_cast<int> (library_.size());
  }
  const SceneSettings&
  settings () const
  {
    return settings_;
  }

  /** \brief Pose of the support plane in the scene (camera) frame: the camera looks at
   * the point aim_height above the plane centre from `standoff` away, `elevation_deg`
   * above the table. */
  Eigen::Matrix4d
  planeToScene () const;

  /** \brief Generates scene `index` from the stream (settings.seed, index):
   * deterministic, independent of other scenes. \return false with a message when the
   * settings are invalid, the library is empty, or no placement was found within the
   * attempts. */
  bool
  generate (int index, GeneratedScene& scene, std::string* error = nullptr) const;

private:
  struct LibraryModel {
    std::string name;
    mesh::TriangleMesh mesh;
  };
  SceneSettings settings_;
  std::vector<LibraryModel> library_;
};

/** \brief The stream seed of scene `index` under master seed `seed` (splitmix64
 * mixing). */
std::uint64_t
sceneSeed (std::uint64_t seed, int index);

} // namespace recognition
} // namespace pcl_mchmm
