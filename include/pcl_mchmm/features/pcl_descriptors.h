#pragma once

/** \file pcl_descriptors.h
 * \brief PCL's own descriptors (SHOT, FPFH, spin images, RoPS) at given vertices of a
 * mesh, with the same support radius as MC-HMM and normals from the mesh, for the
 * comparison of method.md §8 / issue #5.
 */

#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl_mchmm {
namespace features {

/** \brief Which PCL descriptor. */
enum class PCLDescriptorType {
  SHOT, ///< pcl::SHOTEstimationOMP<PointNormal, PointNormal, SHOT352> (352 floats; LRF
        ///< radius = d_K)
  FPFH, ///< pcl::FPFHEstimationOMP<PointNormal, PointNormal, FPFHSignature33> (33
        ///< floats)
  SpinImage, ///< pcl::SpinImageEstimation<PointNormal, PointNormal, Histogram<153>>
             ///< (PCL defaults: width 8, no support angle, (alpha, beta)
             ///< images, not radial ones)
  RoPS       ///< pcl::ROPSEstimation<PointXYZ, Histogram<135>> (5 partition bins, 3
             ///< rotations, the mesh's triangles)
};

/** \brief "shot", "fpfh", "spin", "rops". */
std::string
toString (PCLDescriptorType type);

/** \brief A support surface for PCL's descriptors: points with consistently oriented
 * unit normals, and (RoPS only) the triangles over them, as indices into `points`. */
struct DescriptorSurface {
  std::vector<Eigen::Vector3d> points, normals;
  std::vector<Eigen::Vector3i> triangles;
};

/** \brief Descriptors at `keypoints` (indices into surface.points), computed over the
 * whole surface, with the surface's normals. Row i of `out` describes keypoints[i];
 * `valid[i]` = 0 when PCL returned a non-finite descriptor (e.g. SHOT's LRF failed).
 * `threads` applies to SHOT and FPFH (the others are single-threaded in PCL). \return
 * false with `error` on an empty surface, mismatched normals, an index out of range, a
 * RoPS surface without triangles or a non-positive radius. */
bool
computePCLDescriptors (PCLDescriptorType type,
                       const DescriptorSurface& surface,
                       const std::vector<int>& keypoints,
                       double support_radius,
                       int threads,
                       Eigen::MatrixXf& out,
                       std::vector<char>& valid,
                       std::string* error = nullptr);

/** \brief Descriptors at `vertices` of `mesh`, computed on the whole mesh as the search
 * surface, with the mesh's vertex normals (consistently oriented, not PCL's
 * viewpoint-flipped estimates). Row i of `out` describes vertices[i]; `valid[i]` = 0
 * when PCL returned a non-finite descriptor (e.g. SHOT's LRF failed). `threads` applies
 * to SHOT and FPFH (the others are single-threaded in PCL). \return false with `error`
 * on an empty mesh, a vertex out of range or a non-positive radius. */
bool
computePCLDescriptors (PCLDescriptorType type,
                       const mesh::TriangleMesh& mesh,
                       const std::vector<int>& vertices,
                       double support_radius,
                       int threads,
                       Eigen::MatrixXf& out,
                       std::vector<char>& valid,
                       std::string* error = nullptr);

/** \brief Euclidean distance between every row of `a` and every row of `b` (lower =
 * better); +inf for an invalid row. */
Eigen::MatrixXd
euclideanCostMatrix (const Eigen::MatrixXf& a,
                     const std::vector<char>& valid_a,
                     const Eigen::MatrixXf& b,
                     const std::vector<char>& valid_b);

} // namespace features
} // namespace pcl_mchmm
