#include <pcl_mchmm/recognition/scene_generator.h>
#include <pcl_mchmm/recognition/scene_verifier.h>
#include <pcl_mchmm/registration/rigid_ransac.h>
#include <pcl_mchmm/search/serial_kdtree.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "cloud_conversion.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl_mchmm {
namespace recognition {

namespace {

bool
fail (std::string* error, const std::string& message)
{
  if (error)
    *error = message;
  return false;
}

Eigen::Vector3d
apply (const Eigen::Matrix4d& T, const Eigen::Vector3d& p)
{
  return T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
}

using detail::toCloud;

/** Rigid motion (proper rotation) from paired points; false when degenerate. */
bool
kabsch (const std::vector<Eigen::Vector3d>& a,
        const std::vector<Eigen::Vector3d>& b,
        Eigen::Matrix4d& T)
{
  Eigen::Matrix3Xd src (3, a.size()), tgt (3, b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    src.col (i) = a[i];
    tgt.col (i) = b[i];
  }
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  if (!registration::estimateRigidKabsch (src, tgt, R, t))
    return false;
  T.setIdentity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = t;
  return true;
}

} // namespace

// --- SceneVerifier -------------------------------------------------------------------

struct SceneVerifier::Impl {
  std::shared_ptr<const mesh::TriangleMesh> scene;
  VerificationSettings settings;
  // Millions of single queries per scene: a tree without FLANN's per-query OpenMP
  // region.
  search::SerialKdTree<pcl::PointXYZ> tree;
  std::vector<Eigen::Vector3d> normals; // oriented towards the viewpoint
  // Depth map on an angular grid: (u, v) = tangent coordinates / depth along `axis`.
  Eigen::Vector3d axis, e1, e2;
  double cell = 1.0, u0 = 0.0, v0 = 0.0;
  int nu = 0, nv = 0;
  std::vector<float> depth; // min depth per cell, +inf when empty

  bool
  project (const Eigen::Vector3d& p, int& iu, int& iv, double& z) const
  {
    const Eigen::Vector3d d = p - settings.viewpoint;
    z = d.dot (axis);
    if (!(z > 0.0))
      return false;
    iu = static_cast<int> (std::floor ((d.dot (e1) / z - u0) / cell));
    iv = static_cast<int> (std::floor ((d.dot (e2) / z - v0) / cell));
    return iu >= 0 && iv >= 0 && iu < nu && iv < nv;
  }
  /** Scene depth seen at the cell of p (own cell, else the 3x3 minimum); +inf = none.
   */
  double
  sceneDepth (int iu, int iv) const
  {
    const float own = depth[static_cast<std::size_t> (iv) * nu + iu];
    if (std::isfinite (own))
      return own;
    float best = std::numeric_limits<float>::infinity();
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du) {
        const int a = iu + du, b = iv + dv;
        if (a >= 0 && b >= 0 && a < nu && b < nv)
          best = std::min (best, depth[static_cast<std::size_t> (b) * nu + a]);
      }
    return best;
  }
  bool
  facing (const Eigen::Vector3d& p, const Eigen::Vector3d& n, double min_cos) const
  {
    const Eigen::Vector3d to_sensor = (settings.viewpoint - p).normalized();
    return n.dot (to_sensor) > min_cos;
  }
};

SceneVerifier::SceneVerifier() : impl_ (new Impl) {}
SceneVerifier::~SceneVerifier() = default;

bool
SceneVerifier::setScene (std::shared_ptr<const mesh::TriangleMesh> scene,
                         const VerificationSettings& settings,
                         std::string* error)
{
  if (!scene || scene->empty())
    return fail (error, "SceneVerifier: the scene mesh is empty");
  Impl& m = *impl_;
  m.scene = scene;
  m.settings = settings;
  const double mr = scene->meanEdgeLength();
  tau_ = settings.distance > 0.0 ? settings.distance : 3.0 * mr;
  if (!(tau_ > 0.0) || !std::isfinite (tau_))
    return fail (error, "SceneVerifier: degenerate scene (zero mean edge length)");
  const auto& V = scene->vertices();
  m.tree.setInputCloud (toCloud (V));
  const auto& N = scene->vertexNormals();
  m.normals.resize (V.size());
  Eigen::Vector3d mean_dir = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < V.size(); ++i) {
    Eigen::Vector3d n = N[i];
    if (n.dot (settings.viewpoint - V[i]) < 0.0)
      n = -n;
    m.normals[i] = n;
    mean_dir += (V[i] - settings.viewpoint).normalized();
  }
  m.axis = mean_dir.normalized();
  m.e1 = m.axis.unitOrthogonal();
  m.e2 = m.axis.cross (m.e1);
  // Cell size: 1.5 mean edges at the median depth, so each cell of the surface holds a
  // point.
  std::vector<double> zs (V.size());
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  for (std::size_t i = 0; i < V.size(); ++i) {
    const Eigen::Vector3d d = V[i] - settings.viewpoint;
    zs[i] = d.dot (m.axis);
    if (zs[i] > 0.0) {
      umin = std::min (umin, d.dot (m.e1) / zs[i]);
      umax = std::max (umax, d.dot (m.e1) / zs[i]);
      vmin = std::min (vmin, d.dot (m.e2) / zs[i]);
      vmax = std::max (vmax, d.dot (m.e2) / zs[i]);
    }
  }
  std::vector<double> sorted = zs;
  std::nth_element (sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double zmed = sorted[sorted.size() / 2];
  if (!(zmed > 0.0))
    return fail (error, "SceneVerifier: the scene is not in front of the viewpoint");
  m.cell = 1.5 * mr / zmed;
  const double margin = 0.25 * std::max (umax - umin, vmax - vmin);
  m.u0 = umin - margin;
  m.v0 = vmin - margin;
  m.nu = std::min (8192, static_cast<int> ((umax - umin + 2 * margin) / m.cell) + 1);
  m.nv = std::min (8192, static_cast<int> ((vmax - vmin + 2 * margin) / m.cell) + 1);
  m.cell = std::max (
      m.cell, std::max (umax - umin + 2 * margin, vmax - vmin + 2 * margin) / 8191.0);
  m.depth.assign (static_cast<std::size_t> (m.nu) * m.nv,
                  std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < V.size(); ++i) {
    int iu, iv;
    double z;
    if (m.project (V[i], iu, iv, z)) {
      float& d = m.depth[static_cast<std::size_t> (iv) * m.nu + iu];
      d = std::min (d, static_cast<float> (z));
    }
  }
  active_.assign (V.size(), 1);
  return true;
}

Eigen::Matrix4d
SceneVerifier::icp (const std::vector<Eigen::Vector3d>& points,
                    const std::vector<Eigen::Vector3d>& normals,
                    const Eigen::Matrix4d& pose,
                    double start_gate,
                    int iterations,
                    int check_iteration,
                    double min_visible_fraction) const
{
  const Impl& m = *impl_;
  Eigen::Matrix4d T = pose;
  if (!m.scene || iterations <= 0)
    return T;
  const double end_gate = 1.5 * tau_;
  start_gate = std::max (start_gate, end_gate);
  const double min_cos = std::cos (m.settings.max_incidence_deg * M_PI / 180.0);
  std::vector<int> idx (1);
  std::vector<float> d2 (1);
  std::vector<Eigen::Vector3d> a, b;
  for (int it = 0; it < iterations; ++it) {
    if (it == check_iteration && check_iteration > 0 &&
        score (points, normals, T, false, nullptr).visible_fraction <
            min_visible_fraction)
      break;
    const double f = iterations > 1 ? static_cast<double> (it) / (iterations - 1) : 1.0;
    const double gate = start_gate * std::pow (end_gate / start_gate, f);
    a.clear();
    b.clear();
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d p = apply (T, points[i]);
      const Eigen::Vector3d n = R * normals[i];
      if (!m.facing (p, n, min_cos))
        continue;
      pcl::PointXYZ q;
      q.getVector3fMap() = p.cast<float>();
      // The nearest neighbour within the gate, not the nearest one: a bounded search
      // prunes every branch beyond the gate, and on a wrong pose most samples are far
      // from the scene (the accepted pairs are the same).
      if (m.tree.radiusSearch (q, gate, idx, d2, 1) < 1 || !active_[idx[0]])
        continue;
      if (n.dot (m.normals[idx[0]]) < 0.5)
        continue;
      a.push_back (p);
      b.push_back (m.scene->vertex (idx[0]));
    }
    if (a.size() < 10)
      break;
    Eigen::Matrix4d dT;
    if (!kabsch (a, b, dT))
      break;
    T = dT * T;
    if ((dT - Eigen::Matrix4d::Identity()).norm() < 1e-7)
      break;
  }
  return T;
}

VerificationResult
SceneVerifier::verify (const std::vector<Eigen::Vector3d>& points,
                       const std::vector<Eigen::Vector3d>& normals,
                       const Eigen::Matrix4d& pose,
                       std::vector<int>* explained_vertices) const
{
  return score (points, normals, pose, true, explained_vertices);
}

VerificationResult
SceneVerifier::score (const std::vector<Eigen::Vector3d>& points,
                      const std::vector<Eigen::Vector3d>& normals,
                      const Eigen::Matrix4d& pose,
                      bool explain,
                      std::vector<int>* explained_vertices) const
{
  VerificationResult r;
  const Impl& m = *impl_;
  if (!m.scene || !isRigid (pose, 1e-3))
    return r;
  const double min_cos = std::cos (m.settings.max_incidence_deg * M_PI / 180.0);
  const double normal_cos = std::cos (m.settings.max_normal_angle_deg * M_PI / 180.0);
  const Eigen::Matrix3d R = pose.topLeftCorner<3, 3>();
  std::vector<int> idx (1), ridx;
  std::vector<float> d2 (1), rd2;
  std::vector<char> covered (explain ? m.scene->numVertices() : 0, 0);
  r.samples = static_cast<int> (points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d p = apply (pose, points[i]);
    const Eigen::Vector3d n = R * normals[i];
    if (!m.facing (p, n, min_cos))
      continue;
    pcl::PointXYZ q;
    q.getVector3fMap() = p.cast<float>();
    const bool near = m.tree.radiusSearch (q, tau_, idx, d2, 1) >= 1;
    if (near && n.dot (m.normals[idx[0]]) >= normal_cos) {
      if (!active_[idx[0]]) {
        ++r.occluded; // explained by an object found before
        continue;
      }
      ++r.inliers;
      if (explain && m.tree.radiusSearch (q, tau_, ridx, rd2) > 0)
        for (int v : ridx)
          if (active_[v])
            covered[v] = 1;
      continue;
    }
    int iu, iv;
    double z;
    if (!m.project (p, iu, iv, z))
      continue;
    const double zs = m.sceneDepth (iu, iv);
    if (!std::isfinite (zs))
      continue; // no return there: unknown (grazing, dark, outside the scan)
    if (zs < z - tau_)
      ++r.occluded;
    else
      ++r.conflicts;
  }
  for (std::size_t v = 0; v < covered.size(); ++v)
    if (covered[v]) {
      ++r.explained;
      if (explained_vertices != nullptr)
        explained_vertices->push_back (static_cast<int> (v));
    }
  r.visible_fraction = r.inliers + r.conflicts > 0
                           ? static_cast<double> (r.inliers) / (r.inliers + r.conflicts)
                           : 0.0;
  r.model_fraction = r.samples > 0 ? static_cast<double> (r.inliers) / r.samples : 0.0;
  r.accepted = r.visible_fraction >= m.settings.min_visible_fraction &&
               r.model_fraction >= m.settings.min_model_fraction;
  return r;
}

int
SceneVerifier::removeRegion (const std::vector<Eigen::Vector3d>& points,
                             const Eigen::Matrix4d& pose,
                             double radius)
{
  const Impl& m = *impl_;
  if (!m.scene)
    return 0;
  int removed = 0;
  std::vector<int> idx;
  std::vector<float> d2;
  for (const auto& p0 : points) {
    pcl::PointXYZ q;
    q.getVector3fMap() = apply (pose, p0).cast<float>();
    if (m.tree.radiusSearch (q, radius, idx, d2) > 0)
      for (int v : idx)
        if (active_[v]) {
          active_[v] = 0;
          ++removed;
        }
  }
  return removed;
}

} // namespace recognition
} // namespace pcl_mchmm
