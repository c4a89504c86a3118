#pragma once

#include <pcl_mchmm/geodesic/rings.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace features {

/** \brief The refined geodesic patch of one keypoint with everything the baselines
 * need: the FMM distance field (the very one the MC-HMM rings are cut from:
 * GeodesicRingExtractor::lastPatch), per patch vertex a unit normal (barycentric
 * interpolation of the original vertex normals) and a mixed Voronoi area (Meyer et al.
 * 2003, computed on the refined triangles), and the keypoint frame (e1, e2, n) of the
 * rings. */
struct GeodesicPatchField {
  const geodesic::RefinedPatch* patch =
      nullptr; ///< owned by the extractor, valid until its next compute
  std::vector<Eigen::Vector3d> normals; ///< per patch vertex (unit)
  std::vector<double> areas; ///< per patch vertex, mixed Voronoi (mesh units^2)
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(), e1 = Eigen::Vector3d::UnitX(),
                  e2 = Eigen::Vector3d::UnitY();
  double support_radius = 0.0; ///< d_K (mesh units)
};

/** \brief Computes the patch field of `vertex` with `extractor` (whose RingSettings fix
 * d_K and the refinement). The keypoint normal is `normal` (e.g. the mesh vertex
 * normal). \return false with `reason` when there is no distance field (bad vertex,
 * isolated vertex, no face). Invalid rings do not matter here: only the distance field
 * is used. */
bool
computeGeodesicPatchField (geodesic::GeodesicRingExtractor& extractor,
                           int vertex,
                           const Eigen::Vector3d& normal,
                           GeodesicPatchField& out,
                           std::string* reason = nullptr);

/** \brief Mixed Voronoi vertex areas (Meyer et al. 2003) of a triangle set: Voronoi
 * region for non-obtuse triangles, area/2 at an obtuse corner and area/4 at the other
 * two. Sums to the total area. */
void
mixedVoronoiAreas (const std::vector<Eigen::Vector3d>& vertices,
                   const std::vector<Eigen::Vector3i>& faces,
                   std::vector<double>& areas);

/** \brief The setMesh validation shared by the patch-field describers (GSI, EMD):
 * `d_k` = `support_radius` when > 0, else `support_ratio` x the bounding-box diagonal
 * of `mesh`. \return false with `error` on a null or empty mesh or a d_K that is not a
 * positive finite length (mesh units). */
bool
resolvePatchSupportRadius (const mesh::TriangleMesh* mesh,
                           double support_radius,
                           double support_ratio,
                           double& d_k,
                           std::string* error = nullptr);

/** \brief The per-keypoint loop shared by the patch-field describers: `out` gets one
 * `Description` (which has `int vertex` and `std::string reason`) per entry of
 * `vertices`; for each in-range vertex with a patch field (rings `ring_settings` with
 * d_K = `support_radius`, keypoint normal = the mesh vertex normal) calls
 * `describe_field (field, description)`. OpenMP over keypoints with one extractor per
 * thread; each description depends on its keypoint only, so the output does not depend
 * on `num_threads`. \return false (all descriptions default) when `mesh` is null. */
template <typename Description, typename DescribeField>
bool
describeKeypointPatches (const mesh::TriangleMesh* mesh,
                         const geodesic::RingSettings& ring_settings,
                         double support_radius,
                         int num_threads,
                         const std::vector<int>& vertices,
                         std::vector<Description>& out,
                         DescribeField describe_field)
{
  out.assign (vertices.size(), Description());
  if (!mesh)
    return false;
  geodesic::RingSettings rings = ring_settings;
  rings.support_radius = support_radius;
  const int n = static_cast<int> (vertices.size());
#pragma omp parallel num_threads(std::max(1, num_threads))
  {
    geodesic::GeodesicRingExtractor extractor (*mesh, rings);
    GeodesicPatchField field;
#pragma omp for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i) {
      Description& d = out[i];
      d.vertex = vertices[i];
      if (d.vertex < 0 || d.vertex >= mesh->numVertices()) {
        d.reason = "vertex out of range";
        continue;
      }
      if (!computeGeodesicPatchField (
              extractor, d.vertex, mesh->vertexNormals()[d.vertex], field, &d.reason))
        continue;
      describe_field (field, d);
    }
  }
  return true;
}

/** \brief What the patch-field describers (GSI, EMD) share: their settings (which
 * have support_radius, support_ratio, rings and num_threads), the mesh, the resolved
 * d_K, setMesh, and the per-keypoint loop bound to them. */
template <typename Settings>
class PatchFieldDescriber {
public:
  explicit PatchFieldDescriber (const Settings& settings) : settings_ (settings) {}

  /** \brief \return false with `error` on an empty mesh or a non-positive d_K. */
  bool
  setMesh (std::shared_ptr<const mesh::TriangleMesh> mesh, std::string* error = nullptr)
  {
    mesh_.reset();
    double d_k = 0.0;
    if (!resolvePatchSupportRadius (
            mesh.get(), settings_.support_radius, settings_.support_ratio, d_k, error))
      return false;
    support_radius_ = d_k;
    mesh_ = std::move (mesh);
    return true;
  }
  double
  supportRadius () const
  {
    return support_radius_;
  }
  const Settings&
  getSettings () const
  {
    return settings_;
  }

protected:
  /** describeKeypointPatches on this describer's mesh, rings, d_K and threads. */
  template <typename Description, typename DescribeField>
  bool
  describePatches (const std::vector<int>& vertices,
                   std::vector<Description>& out,
                   DescribeField describe_field) const
  {
    return describeKeypointPatches (mesh_.get(),
                                    settings_.rings,
                                    support_radius_,
                                    settings_.num_threads,
                                    vertices,
                                    out,
                                    describe_field);
  }

  Settings settings_;
  std::shared_ptr<const mesh::TriangleMesh> mesh_;
  double support_radius_ = 0.0;
};

} // namespace features
} // namespace pcl_mchmm
