#include <pcl_mchmm/mesh/primitives.h>
#include <pcl_mchmm/recognition/scene_generator.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

namespace pcl_mchmm {
namespace recognition {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool
fail (std::string* error, const std::string& message)
{
  if (error != nullptr)
    *error = message;
  return false;
}

/** Edge function of the directed edge p -> q at point x (twice the signed area of (p,
 * q, x)). It is computed from the lexicographically smaller endpoint, so the two
 * triangles sharing an edge get exactly opposite values and the top-left tie rule can
 * never count a pixel twice or drop it. */
double
edgeFunction (const Eigen::Vector2d& p,
              const Eigen::Vector2d& q,
              const Eigen::Vector2d& x)
{
  const bool forward = p.x() < q.x() || (p.x() == q.x() && p.y() < q.y());
  const Eigen::Vector2d& a = forward ? p : q;
  const Eigen::Vector2d& b = forward ? q : p;
  const double e =
      (b.x() - a.x()) * (x.y() - a.y()) - (b.y() - a.y()) * (x.x() - a.x());
  return forward ? e : -e;
}

/** Tie rule for a point exactly on edge p -> q of a positively oriented triangle:
 * exactly one of the two directions of an edge owns its points. */
bool
ownsEdge (const Eigen::Vector2d& p, const Eigen::Vector2d& q)
{
  const double dx = q.x() - p.x(), dy = q.y() - p.y();
  return dy > 0.0 || (dy == 0.0 && dx < 0.0);
}

bool
inside (double w, bool owns)
{
  return w > 0.0 || (w == 0.0 && owns);
}

/** Uniform rotation (Shoemake 1992, "Uniform random rotations"). */
Eigen::Matrix3d
uniformRotation (mesh::SplitMix64& rng)
{
  const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  const double a = std::sqrt (1.0 - u1), b = std::sqrt (u1);
  const Eigen::Quaterniond q (b * std::cos (2.0 * kPi * u3),
                              a * std::sin (2.0 * kPi * u2),
                              a * std::cos (2.0 * kPi * u2),
                              b * std::sin (2.0 * kPi * u3));
  return q.normalized().toRotationMatrix();
}

Eigen::Matrix3d
uprightRotation (mesh::SplitMix64& rng, const Eigen::Vector3d& up, double max_tilt_deg)
{
  const Eigen::Matrix3d align =
      Eigen::Quaterniond::FromTwoVectors (up.normalized(), Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  const double yaw = 2.0 * kPi * rng.uniform();
  const double tilt_axis = 2.0 * kPi * rng.uniform();
  const double tilt = max_tilt_deg * kPi / 180.0 * rng.uniform();
  const Eigen::Vector3d axis (std::cos (tilt_axis), std::sin (tilt_axis), 0.0);
  return (Eigen::AngleAxisd (tilt, axis) *
          Eigen::AngleAxisd (yaw, Eigen::Vector3d::UnitZ()))
             .toRotationMatrix() *
         align;
}

/** Occupancy grid over the support plane (plane frame: x, y on the table, z up from the
 * table top). */
class OccupancyGrid {
public:
  OccupancyGrid (double voxel, double plane_size, double max_height) : voxel_ (voxel)
  {
    const int half = static_cast<int> (std::ceil (0.5 * plane_size / voxel));
    nx_ = ny_ = 2 * half;
    nz_ = static_cast<int> (std::ceil (max_height / voxel)) + 3;
    origin_x_ = origin_y_ = -half * voxel;
    cells_.assign (static_cast<std::size_t> (nx_) * ny_ * nz_, 0);
  }

  /** Voxels occupied by an object (surface and interior), at zero xy shift. */
  struct Footprint {
    std::vector<std::int64_t> cells; ///< linear indices into the grid at shift (0, 0)
    int x0 = 0, x1 = -1, y0 = 0,
        y1 = -1;        ///< range of x, y cell indices at shift (0, 0)
    bool valid = false; ///< false when the object is taller than the grid
  };

  /** Conservative voxelisation of triangles given in the plane frame: every voxel that
   * a triangle touches is marked (each point of a triangle lies within h of one of its
   * samples, and every voxel meeting the ball of radius h about a sample is marked),
   * then the inside is filled: voxels not reachable from outside without crossing the
   * surface. */
  Footprint
  voxelize (const std::vector<Eigen::Vector3d>& v,
            const std::vector<Eigen::Vector3i>& faces) const
  {
    Footprint fp;
    const double h = 0.5 * voxel_;
    Eigen::Vector3d lo = v.front(), hi = v.front();
    for (const auto& p : v) {
      lo = lo.cwiseMin (p);
      hi = hi.cwiseMax (p);
    }
    const int x0 = cellX (lo.x() - h) - 1, x1 = cellX (hi.x() + h) + 1;
    const int y0 = cellY (lo.y() - h) - 1, y1 = cellY (hi.y() + h) + 1;
    const int z0 = cellZ (lo.z() - h) - 1, z1 = cellZ (hi.z() + h) + 1;
    if (z1 - 1 >= nz_)
      return fp;
    const int lx = x1 - x0 + 1, ly = y1 - y0 + 1, lz = z1 - z0 + 1;
    std::vector<std::uint8_t> local (static_cast<std::size_t> (lx) * ly * lz, 0);
    auto lidx = [&] (int x, int y, int z) {
      return (static_cast<std::size_t> (z - z0) * ly + (y - y0)) * lx + (x - x0);
    };
    for (const auto& f : faces) {
      const Eigen::Vector3d& a = v[f[0]];
      const Eigen::Vector3d e1 = v[f[1]] - a, e2 = v[f[2]] - a;
      const double longest = std::max ({e1.norm(), e2.norm(), (e2 - e1).norm()});
      const int n = std::max (1, static_cast<int> (std::ceil (longest / h)));
      for (int i = 0; i <= n; ++i)
        for (int j = 0; i + j <= n; ++j) {
          const Eigen::Vector3d p = a + (static_cast<double> (i) / n) * e1 +
                                    (static_cast<double> (j) / n) * e2;
          const int ax = cellX (p.x() - h), bx = cellX (p.x() + h);
          const int ay = cellY (p.y() - h), by = cellY (p.y() + h);
          const int az = cellZ (p.z() - h), bz = cellZ (p.z() + h);
          for (int z = az; z <= bz; ++z)
            for (int y = ay; y <= by; ++y)
              for (int x = ax; x <= bx; ++x)
                local[lidx (x, y, z)] = 1;
        }
    }
    // Flood the outside (6-connected) from a padding corner.
    std::vector<std::size_t> stack{lidx (x0, y0, z0)};
    local[stack.back()] = 2;
    const std::size_t sx = 1, sy = static_cast<std::size_t> (lx),
                      sz = static_cast<std::size_t> (lx) * ly;
    while (!stack.empty()) {
      const std::size_t c = stack.back();
      stack.pop_back();
      const int x = static_cast<int> (c % sy), y = static_cast<int> (c / sy % ly),
                z = static_cast<int> (c / sz);
      auto visit = [&] (bool ok, std::size_t n) {
        if (ok && local[n] == 0) {
          local[n] = 2;
          stack.push_back (n);
        }
      };
      visit (x > 0, c - sx);
      visit (x + 1 < lx, c + sx);
      visit (y > 0, c - sy);
      visit (y + 1 < ly, c + sy);
      visit (z > 0, c - sz);
      visit (z + 1 < lz, c + sz);
    }
    fp.x0 = x0 + 1;
    fp.x1 = x1 - 1;
    fp.y0 = y0 + 1;
    fp.y1 = y1 - 1;
    for (int z = std::max (z0, 0); z <= z1; ++z)
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x)
          if (local[lidx (x, y, z)] != 2)
            fp.cells.push_back (linear (x, y, z));
    fp.valid = true;
    return fp;
  }

  /** True when the footprint shifted by (dx, dy) cells leaves the plane or meets an
   * occupied voxel. */
  bool
  collides (const Footprint& fp, int dx, int dy) const
  {
    if (!fp.valid || fp.x0 + dx < 0 || fp.x1 + dx >= nx_ || fp.y0 + dy < 0 ||
        fp.y1 + dy >= ny_)
      return true;
    const std::int64_t offset = static_cast<std::int64_t> (dy) * nx_ + dx;
    for (const std::int64_t c : fp.cells)
      if (cells_[static_cast<std::size_t> (c + offset)] != 0)
        return true;
    return false;
  }

  void
  occupy (const Footprint& fp, int dx, int dy)
  {
    const std::int64_t offset = static_cast<std::int64_t> (dy) * nx_ + dx;
    for (const std::int64_t c : fp.cells)
      cells_[static_cast<std::size_t> (c + offset)] = 1;
  }

  void
  clear ()
  {
    std::fill (cells_.begin(), cells_.end(), 0);
  }

  double
  voxel () const
  {
    return voxel_;
  }

private:
  int
  cellX (double x) const
  {
    return static_cast<int> (std::floor ((x - origin_x_) / voxel_));
  }
  int
  cellY (double y) const
  {
    return static_cast<int> (std::floor ((y - origin_y_) / voxel_));
  }
  int
  cellZ (double z) const
  {
    return static_cast<int> (std::floor (z / voxel_));
  }
  std::int64_t
  linear (int x, int y, int z) const
  {
    return (static_cast<std::int64_t> (z) * ny_ + y) * nx_ + x;
  }

  double voxel_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  double origin_x_ = 0.0, origin_y_ = 0.0;
  std::vector<std::uint8_t> cells_;
};

} // namespace

bool
isRigid (const Eigen::Matrix4d& m, double tolerance)
{
  if (!m.allFinite())
    return false;
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  if (!((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <
        tolerance))
    return false;
  if (!(std::abs (r.determinant() - 1.0) < 3.0 * tolerance))
    return false;
  return m.row (3).isApprox (Eigen::RowVector4d (0, 0, 0, 1), 1e-12);
}

// === CameraIntrinsics
// ====================================================================================

CameraIntrinsics
CameraIntrinsics::fromFocalLength (int width, int height, double focal_length_px)
{
  CameraIntrinsics c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = focal_length_px;
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

double
CameraIntrinsics::horizontalFovDegrees() const
{
  return 2.0 * std::atan (0.5 * width / fx) * 180.0 / kPi;
}

bool
SceneSettings::validate (std::string* error) const
{
  std::ostringstream why;
  if (min_models < 1 || max_models < min_models)
    why << "models per scene must satisfy 1 <= min (" << min_models << ") <= max ("
        << max_models << "); ";
  if (!(min_diagonal > 0.0) || !(max_diagonal >= min_diagonal) ||
      !std::isfinite (max_diagonal))
    why << "size range must satisfy 0 < min <= max (got " << min_diagonal << ", "
        << max_diagonal << "); ";
  if (width < 2 || height < 2 || width > 16384 || height > 16384)
    why << "image size must be 2..16384 pixels (got " << width << "x" << height
        << "); ";
  if (!(focal_length_px > 0.0) || !std::isfinite (focal_length_px))
    why << "focal length must be > 0; ";
  if (!(standoff > near_plane) || !std::isfinite (standoff))
    why << "standoff must exceed the near plane; ";
  if (!(near_plane > 0.0))
    why << "near plane must be > 0; ";
  if (!(elevation_deg > 0.0 && elevation_deg < 90.0))
    why << "elevation must be in (0, 90) degrees; ";
  if (!(noise_sigma >= 0.0) || !std::isfinite (noise_sigma))
    why << "noise sigma must be >= 0; ";
  if (!(max_incidence_deg > 0.0 && max_incidence_deg <= 90.0))
    why << "max incidence must be in (0, 90] degrees; ";
  if (!(collision_voxel > 0.0) || !(plane_size > 0.0) || !std::isfinite (plane_size))
    why << "collision voxel and plane size must be > 0; ";
  if (plane_size / collision_voxel > 4096.0 || max_diagonal / collision_voxel > 4096.0)
    why << "collision voxel too small for the plane / model size; ";
  if (!(front_probability >= 0.0) || !(lean_probability >= 0.0) ||
      !(front_probability + lean_probability <= 1.0))
    why << "front and lean probabilities must be >= 0 and sum to <= 1; ";
  if (placement_attempts < 1 || scene_restarts < 1)
    why << "placement attempts and scene restarts must be >= 1; ";
  if (!(max_tilt_deg >= 0.0) || !(up_axis.norm() > 0.0))
    why << "max tilt must be >= 0 and the up axis non-zero; ";
  if (!(max_occlusion > 0.0 && max_occlusion <= 1.0))
    why << "max occlusion must be in (0, 1]; ";
  const std::string message = why.str();
  if (message.empty())
    return true;
  return fail (error,
               "invalid scene settings: " + message.substr (0, message.size() - 2));
}

Eigen::Matrix4d
PlacedModel::similarity() const
{
  Eigen::Matrix4d s = model_to_scene;
  s.topLeftCorner<3, 3>() *= scale;
  return s;
}

std::uint64_t
sceneSeed (std::uint64_t seed, int index)
{
  mesh::SplitMix64 mix (
      seed ^ (0x9e3779b97f4a7c15ULL * (static_cast<std::uint64_t> (index) + 1ULL)));
  mix.next();
  return mix.next();
}

// === VirtualRangeScanner
// =================================================================================

VirtualRangeScanner::VirtualRangeScanner (const CameraIntrinsics& camera,
                                          double near_plane)
: camera_ (camera), near_plane_ (near_plane)
{
  clear();
}

void
VirtualRangeScanner::clear()
{
  const std::size_t n = static_cast<std::size_t> (std::max (camera_.width, 0)) *
                        static_cast<std::size_t> (std::max (camera_.height, 0));
  depth_.assign (n, kInf);
  object_ids_.assign (n, -1);
  face_ids_.assign (n, -1);
}

Eigen::Vector3d
VirtualRangeScanner::ray (int u, int v) const
{
  return Eigen::Vector3d (
      (u - camera_.cx) / camera_.fx, (v - camera_.cy) / camera_.fy, 1.0);
}

double
VirtualRangeScanner::pixelArea (
    int u, int v, double z, const Eigen::Vector3d& normal, double min_cosine) const
{
  const Eigen::Vector3d d = ray (u, v).normalized();
  const double cosine = std::max (std::abs (normal.dot (d)), min_cosine);
  return z * z / (camera_.fx * camera_.fy) * d.z() / cosine;
}

void
VirtualRangeScanner::addMesh (const std::vector<Eigen::Vector3d>& camera_vertices,
                              const std::vector<Eigen::Vector3i>& faces,
                              int object_id)
{
  const int w = camera_.width, h = camera_.height;
  const int nv = static_cast<int> (camera_vertices.size());
  std::vector<Eigen::Vector2d> image (camera_vertices.size());
  std::vector<char> usable (camera_vertices.size(), 0);
  for (int i = 0; i < nv; ++i) {
    const Eigen::Vector3d& p = camera_vertices[i];
    if (p.allFinite() && p.z() >= near_plane_) {
      usable[i] = 1;
      image[i] = Eigen::Vector2d (camera_.fx * p.x() / p.z() + camera_.cx,
                                  camera_.fy * p.y() / p.z() + camera_.cy);
    }
  }
  for (int f = 0; f < static_cast<int> (faces.size()); ++f) {
    const Eigen::Vector3i& t = faces[f];
    if ((t.array() < 0).any() || (t.array() >= nv).any())
      continue;
    if (!usable[t[0]] || !usable[t[1]] || !usable[t[2]])
      continue;
    Eigen::Vector2d p0 = image[t[0]], p1 = image[t[1]], p2 = image[t[2]];
    const double area = edgeFunction (p0, p1, p2);
    if (!(std::abs (area) > 1e-12))
      continue; // edge-on: no pixel centre strictly inside
    if (area < 0.0)
      std::swap (p1, p2);
    const Eigen::Vector3d& a = camera_vertices[t[0]];
    const Eigen::Vector3d n =
        (camera_vertices[t[1]] - a).cross (camera_vertices[t[2]] - a);
    const double na = n.dot (a);
    const double zmin =
        std::min ({a.z(), camera_vertices[t[1]].z(), camera_vertices[t[2]].z()});
    const double zmax =
        std::max ({a.z(), camera_vertices[t[1]].z(), camera_vertices[t[2]].z()});
    const int u0 = std::max (
        0, static_cast<int> (std::ceil (std::min ({p0.x(), p1.x(), p2.x()}))));
    const int u1 = std::min (
        w - 1, static_cast<int> (std::floor (std::max ({p0.x(), p1.x(), p2.x()}))));
    const int v0 = std::max (
        0, static_cast<int> (std::ceil (std::min ({p0.y(), p1.y(), p2.y()}))));
    const int v1 = std::min (
        h - 1, static_cast<int> (std::floor (std::max ({p0.y(), p1.y(), p2.y()}))));
    if (u0 > u1 || v0 > v1)
      continue;
    const bool own0 = ownsEdge (p1, p2), own1 = ownsEdge (p2, p0),
               own2 = ownsEdge (p0, p1);
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u) {
        const Eigen::Vector2d x (u, v);
        if (!inside (edgeFunction (p1, p2, x), own0) ||
            !inside (edgeFunction (p2, p0, x), own1) ||
            !inside (edgeFunction (p0, p1, x), own2))
          continue;
        // Exact depth: intersection of the pixel's ray with the triangle's plane (z of
        // ray(u, v) is 1).
        const double nd = n.dot (ray (u, v));
        if (nd == 0.0)
          continue;
        const double z = std::min (std::max (na / nd, zmin), zmax);
        const std::size_t pix = static_cast<std::size_t> (v) * w + u;
        if (z < depth_[pix]) {
          depth_[pix] = z;
          object_ids_[pix] = object_id;
          face_ids_[pix] = f;
        }
      }
  }
}

// === renderScene
// =========================================================================================

bool
renderScene (const std::vector<SceneObject>& objects,
             const SceneSettings& settings,
             const Eigen::Matrix4d* plane_to_scene,
             std::uint64_t noise_seed,
             GeneratedScene& scene,
             std::string* error)
{
  scene = GeneratedScene();
  if (!settings.validate (error))
    return false;
  for (std::size_t k = 0; k < objects.size(); ++k) {
    const SceneObject& o = objects[k];
    if (o.mesh == nullptr || o.mesh->empty())
      return fail (error,
                   "renderScene: object " + std::to_string (k) + " (" + o.name +
                       ") has no mesh");
    if (!(o.scale > 0.0) || !std::isfinite (o.scale))
      return fail (error,
                   "renderScene: object " + std::to_string (k) +
                       " has a non-positive scale");
    if (!isRigid (o.model_to_scene))
      return fail (error,
                   "renderScene: the pose of object " + std::to_string (k) +
                       " is not rigid");
  }
  if (plane_to_scene != nullptr && !isRigid (*plane_to_scene))
    return fail (error, "renderScene: the plane pose is not rigid");

  const CameraIntrinsics camera = settings.camera();
  VirtualRangeScanner scanner (camera, settings.near_plane);
  std::vector<Eigen::Matrix3d> rotations (objects.size());
  for (std::size_t k = 0; k < objects.size(); ++k) {
    const SceneObject& o = objects[k];
    rotations[k] = o.model_to_scene.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = o.model_to_scene.topRightCorner<3, 1>();
    std::vector<Eigen::Vector3d> v (o.mesh->vertices().size());
    for (std::size_t i = 0; i < v.size(); ++i)
      v[i] = rotations[k] * (o.scale * o.mesh->vertices()[i]) + t;
    scanner.addMesh (v, o.mesh->faces(), static_cast<int> (k));
  }
  const int plane_id = static_cast<int> (objects.size());
  Eigen::Vector3d plane_normal = Eigen::Vector3d::UnitZ();
  if (plane_to_scene != nullptr) {
    const double s = 0.5 * settings.plane_size;
    const Eigen::Matrix3d r = plane_to_scene->topLeftCorner<3, 3>();
    const Eigen::Vector3d t = plane_to_scene->topRightCorner<3, 1>();
    std::vector<Eigen::Vector3d> corners = {r * Eigen::Vector3d (-s, -s, 0) + t,
                                            r * Eigen::Vector3d (s, -s, 0) + t,
                                            r * Eigen::Vector3d (s, s, 0) + t,
                                            r * Eigen::Vector3d (-s, s, 0) + t};
    scanner.addMesh (
        corners, {Eigen::Vector3i (0, 1, 2), Eigen::Vector3i (0, 2, 3)}, plane_id);
    plane_normal = r.col (2);
    scene.plane_to_scene = *plane_to_scene;
    scene.has_plane = true;
  }

  const int w = camera.width, h = camera.height;
  const std::size_t n = static_cast<std::size_t> (w) * h;
  scene.camera = camera;
  scene.points.assign (n, Eigen::Vector3d (kNaN, kNaN, kNaN));
  scene.model_ids.assign (n, -1);
  scene.face_ids.assign (n, -1);
  scene.depth = scanner.depth();
  scene.seed = noise_seed;
  std::vector<double> visible (objects.size(), 0.0);
  std::vector<int> points (objects.size(), 0);
  // Returns need |cos(incidence)| >= this. Footprints are clamped at |cos| >= 0.01
  // (pixelArea) so that the 90-degree setting cannot divide by ~0; on a smooth
  // silhouette the clamp loses c/2 = 0.5 % of the visible area (the band |cos| < c
  // holds a fraction c of the visible surface and is estimated as c/2). With the
  // default 80-degree cut no returned pixel reaches the clamp.
  const double cos_cut = settings.max_incidence_deg >= 90.0
                             ? 0.0
                             : std::cos (settings.max_incidence_deg * kPi / 180.0);
  mesh::SplitMix64 noise (noise_seed);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::size_t pix = static_cast<std::size_t> (v) * w + u;
      const int id = scanner.objectIds()[pix];
      if (id < 0)
        continue;
      const int face = scanner.faceIds()[pix];
      const Eigen::Vector3d normal =
          id == plane_id
              ? plane_normal
              : Eigen::Vector3d (rotations[id] * objects[id].mesh->faceNormals()[face]);
      const Eigen::Vector3d ray = scanner.ray (u, v);
      const Eigen::Vector3d dir = ray.normalized();
      if (std::abs (normal.dot (dir)) < cos_cut)
        continue; // grazing: the scanner gets no return
      const double z = scanner.depth()[pix];
      double range = z * ray.norm();
      if (settings.noise_sigma > 0.0)
        range += settings.noise_sigma * noise.normal();
      scene.points[pix] = dir * range;
      ++scene.valid_points;
      const double area = scanner.pixelArea (u, v, z, normal, 0.01);
      scene.scene_area += area;
      if (id != plane_id) {
        scene.model_ids[pix] = id;
        scene.face_ids[pix] = face;
        visible[id] += area;
        ++points[id];
      }
    }

  double visible_sum = 0.0;
  for (std::size_t k = 0; k < objects.size(); ++k) {
    const SceneObject& o = objects[k];
    PlacedModel m;
    m.name = o.name;
    m.library_index = o.library_index;
    m.model_to_scene = o.model_to_scene;
    m.scale = o.scale;
    m.total_area = o.scale * o.scale * o.mesh->totalArea();
    m.visible_area = std::min (visible[k], m.total_area);
    m.occlusion = std::min (1.0, std::max (0.0, 1.0 - m.visible_area / m.total_area));
    m.visible_points = points[k];
    m.placement = o.placement;
    visible_sum += m.visible_area;
    scene.models.push_back (m);
  }
  for (auto& m : scene.models)
    m.clutter = scene.scene_area > 0.0 ? 1.0 - m.visible_area / scene.scene_area : 1.0;
  scene.clutter = scene.scene_area > 0.0
                      ? std::max (0.0, 1.0 - visible_sum / scene.scene_area)
                      : 0.0;
  return true;
}

// === SceneGenerator
// ======================================================================================

SceneGenerator::SceneGenerator (const SceneSettings& settings) : settings_ (settings) {}

bool
SceneGenerator::addModel (const std::string& name,
                          const mesh::TriangleMesh& mesh,
                          std::string* error)
{
  if (mesh.empty() || !(mesh.boundingBoxDiagonal() > 0.0) || !(mesh.totalArea() > 0.0))
    return fail (
        error, "SceneGenerator::addModel: model '" + name + "' is empty or degenerate");
  library_.push_back ({name, mesh});
  return true;
}

Eigen::Matrix4d
SceneGenerator::planeToScene() const
{
  // Camera in the plane frame: behind the scene (-y) and above it, looking at the aim
  // point.
  const double e = settings_.elevation_deg * kPi / 180.0;
  const Eigen::Vector3d aim (0.0, 0.0, settings_.aim_height);
  const Eigen::Vector3d position =
      aim + settings_.standoff * Eigen::Vector3d (0.0, -std::cos (e), std::sin (e));
  const Eigen::Vector3d z = (aim - position).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y = z.cross (x); // image "down" points down towards the table
  Eigen::Matrix4d camera_to_plane = Eigen::Matrix4d::Identity();
  camera_to_plane.block<3, 1> (0, 0) = x;
  camera_to_plane.block<3, 1> (0, 1) = y;
  camera_to_plane.block<3, 1> (0, 2) = z;
  camera_to_plane.block<3, 1> (0, 3) = position;
  Eigen::Matrix4d plane_to_camera = Eigen::Matrix4d::Identity();
  plane_to_camera.topLeftCorner<3, 3>() =
      camera_to_plane.topLeftCorner<3, 3>().transpose();
  plane_to_camera.topRightCorner<3, 1>() =
      -plane_to_camera.topLeftCorner<3, 3>() * position;
  return plane_to_camera;
}

bool
SceneGenerator::generate (int index, GeneratedScene& scene, std::string* error) const
{
  scene = GeneratedScene();
  if (!settings_.validate (error))
    return false;
  if (library_.empty())
    return fail (error, "SceneGenerator::generate: the model library is empty");
  if (index < 0)
    return fail (error, "SceneGenerator::generate: negative scene index");

  const std::uint64_t seed = sceneSeed (settings_.seed, index);
  mesh::SplitMix64 rng (seed);
  const Eigen::Matrix4d plane_to_scene = planeToScene();
  const Eigen::Matrix3d r_sp = plane_to_scene.topLeftCorner<3, 3>();
  const Eigen::Vector3d t_sp = plane_to_scene.topRightCorner<3, 1>();
  const Eigen::Vector3d camera_in_plane = -r_sp.transpose() * t_sp;
  const CameraIntrinsics camera = settings_.camera();
  const double s = settings_.collision_voxel;
  OccupancyGrid grid (s, settings_.plane_size, settings_.max_diagonal * 1.01 + 2.0 * s);

  struct Placement {
    int library_index;
    double scale;
    Eigen::Matrix3d rotation; // plane frame
    Eigen::Vector3d translation;
    Eigen::Vector2d centre; // of the xy bounding box, placed
    double radius;          // of the xy footprint about centre
    std::string kind;
  };

  std::string last_failure;
  for (int restart = 0; restart < settings_.scene_restarts; ++restart) {
    const int library_size = static_cast<int> (library_.size());
    int count = settings_.min_models +
                static_cast<int> (rng.uniform() *
                                  (settings_.max_models - settings_.min_models + 1));
    count = std::min ({count, settings_.max_models, library_size});
    // Partial Fisher-Yates: `count` distinct models.
    std::vector<int> order (library_size);
    for (int i = 0; i < library_size; ++i)
      order[i] = i;
    for (int i = 0; i < count; ++i) {
      const int j = i + static_cast<int> (rng.uniform() * (library_size - i));
      std::swap (order[i], order[std::min (j, library_size - 1)]);
    }
    grid.clear();
    std::vector<Placement> placed;
    bool complete = true;
    for (int k = 0; k < count && complete; ++k) {
      const LibraryModel& model = library_[order[k]];
      const double diagonal =
          settings_.min_diagonal +
          rng.uniform() * (settings_.max_diagonal - settings_.min_diagonal);
      const double scale = diagonal / model.mesh.boundingBoxDiagonal();
      bool done = false;
      for (int attempt = 0; attempt < settings_.placement_attempts && !done;
           ++attempt) {
        const Eigen::Matrix3d rotation =
            settings_.rotation_mode == RotationMode::Uniform
                ? uniformRotation (rng)
                : uprightRotation (rng, settings_.up_axis, settings_.max_tilt_deg);
        std::vector<Eigen::Vector3d> v (model.mesh.vertices().size());
        for (std::size_t i = 0; i < v.size(); ++i)
          v[i] = rotation * (scale * model.mesh.vertices()[i]);
        Eigen::Vector3d lo = v.front(), hi = v.front();
        for (const auto& p : v) {
          lo = lo.cwiseMin (p);
          hi = hi.cwiseMax (p);
        }
        for (auto& p : v)
          p.z() -= lo.z(); // rest on the table
        const Eigen::Vector2d centre = 0.5 * (lo + hi).head<2>();
        double radius = 0.0;
        for (const auto& p : v)
          radius = std::max (radius, (p.head<2>() - centre).norm());
        const OccupancyGrid::Footprint fp = grid.voxelize (v, model.mesh.faces());
        if (!fp.valid)
          continue;

        const double pick = rng.uniform();
        std::string kind = "free";
        if (!placed.empty() && pick < settings_.front_probability)
          kind = "front";
        else if (!placed.empty() &&
                 pick < settings_.front_probability + settings_.lean_probability)
          kind = "lean";

        auto shiftOf = [&] (const Eigen::Vector2d& where) {
          const Eigen::Vector2d d = (where - centre) / s;
          return Eigen::Vector2i (static_cast<int> (std::lround (d.x())),
                                  static_cast<int> (std::lround (d.y())));
        };
        Eigen::Vector2i shift;
        if (kind == "free") {
          const double a = 2.0 * kPi * rng.uniform();
          const double r = settings_.cluster_radius * std::sqrt (rng.uniform());
          // The first model goes a little behind the centre, leaving room in front of
          // it.
          const Eigen::Vector2d back (
              0.0, placed.empty() ? 0.25 * settings_.cluster_radius : 0.0);
          const double shrink = placed.empty() ? 0.5 : 1.0;
          shift = shiftOf (back +
                           shrink * r * Eigen::Vector2d (std::cos (a), std::sin (a)));
          if (grid.collides (fp, shift.x(), shift.y()))
            continue;
        }
        else {
          const Placement& target =
              placed[std::min (static_cast<std::size_t> (rng.uniform() * placed.size()),
                               placed.size() - 1)];
          Eigen::Vector2d dir;
          double lateral;
          if (kind == "front") {
            // From the camera towards the target (+-20 degrees), so the new model hides
            // part of it.
            dir = (target.centre - camera_in_plane.head<2>()).normalized();
            const double jitter = (rng.uniform() - 0.5) * 2.0 * 20.0 * kPi / 180.0;
            dir = Eigen::Rotation2Dd (jitter) * dir;
            lateral = (rng.uniform() - 0.5) * 1.0 * target.radius;
          }
          else {
            const double a = 2.0 * kPi * rng.uniform();
            dir = Eigen::Vector2d (std::cos (a), std::sin (a));
            lateral = (rng.uniform() - 0.5) * 1.0 * target.radius;
          }
          const Eigen::Vector2d perp (-dir.y(), dir.x());
          const Eigen::Vector2d end = target.centre + lateral * perp;
          const double distance = target.radius + radius + 2.0 * s;
          const Eigen::Vector2d start = end - distance * dir;
          const int steps = static_cast<int> (std::ceil (distance / (0.5 * s)));
          Eigen::Vector2i last = shiftOf (start);
          if (grid.collides (fp, last.x(), last.y()))
            continue;
          for (int i = 1; i <= steps; ++i) {
            const Eigen::Vector2i next = shiftOf (start + (distance * i / steps) * dir);
            if (next == last)
              continue;
            // Move one axis at a time so thin parts cannot pass through each other
            // diagonally.
            const Eigen::Vector2i corner (next.x(), last.y());
            if ((corner != next && grid.collides (fp, corner.x(), corner.y())) ||
                grid.collides (fp, next.x(), next.y()))
              break;
            last = next;
          }
          shift = last;
        }

        // The whole model must be in the image (occlusion never comes from the border).
        const Eigen::Vector3d t (shift.x() * s, shift.y() * s, -lo.z());
        bool in_view = true;
        const double margin = settings_.image_margin_px;
        for (std::size_t i = 0; i < v.size() && in_view; ++i) {
          const Eigen::Vector3d p =
              r_sp * (v[i] + Eigen::Vector3d (shift.x() * s, shift.y() * s, 0.0)) +
              t_sp;
          if (!(p.z() > settings_.near_plane)) {
            in_view = false;
            break;
          }
          const double pu = camera.fx * p.x() / p.z() + camera.cx;
          const double pv = camera.fy * p.y() / p.z() + camera.cy;
          in_view = pu >= margin && pu <= camera.width - 1 - margin && pv >= margin &&
                    pv <= camera.height - 1 - margin;
        }
        if (!in_view)
          continue;
        grid.occupy (fp, shift.x(), shift.y());
        placed.push_back ({order[k],
                           scale,
                           rotation,
                           t,
                           centre + Eigen::Vector2d (shift.x() * s, shift.y() * s),
                           radius,
                           kind});
        done = true;
      }
      if (!done) {
        complete = false;
        last_failure = "no free placement for model '" + model.name + "' after " +
                       std::to_string (settings_.placement_attempts) + " attempts";
      }
    }
    if (!complete)
      continue;

    std::vector<SceneObject> objects;
    for (const Placement& p : placed) {
      Eigen::Matrix4d model_to_plane = Eigen::Matrix4d::Identity();
      model_to_plane.topLeftCorner<3, 3>() = p.rotation;
      model_to_plane.topRightCorner<3, 1>() = p.translation;
      SceneObject o;
      o.name = library_[p.library_index].name;
      o.mesh = &library_[p.library_index].mesh;
      o.scale = p.scale;
      o.model_to_scene = plane_to_scene * model_to_plane;
      o.library_index = p.library_index;
      o.placement = p.kind;
      objects.push_back (o);
    }
    const std::uint64_t noise_seed = rng.next();
    if (!renderScene (objects,
                      settings_,
                      settings_.render_plane ? &plane_to_scene : nullptr,
                      noise_seed,
                      scene,
                      error))
      return false;
    scene.seed = seed;
    bool acceptable = true;
    for (const auto& m : scene.models)
      if (m.occlusion > settings_.max_occlusion) {
        acceptable = false;
        last_failure = "model '" + m.name + "' was hidden beyond max_occlusion";
      }
    if (acceptable)
      return true;
  }
  scene = GeneratedScene();
  return fail (error,
               "SceneGenerator::generate: scene " + std::to_string (index) +
                   " failed after " + std::to_string (settings_.scene_restarts) +
                   " restarts (" + last_failure + ")");
}

} // namespace recognition
} // namespace pcl_mchmm
