#pragma once

#include <pcl_mchmm/geodesic/rings.h>
#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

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

} // namespace features
} // namespace pcl_mchmm
