#include <pcl_mchmm/features/pcl_descriptors.h>

#include <pcl/common/io.h>
#include <pcl/features/fpfh_omp.h>
#include <pcl/features/rops_estimation.h>
#include <pcl/features/shot_omp.h>
#include <pcl/features/spin_image.h>
#include <pcl/search/kdtree.h>
#include <pcl/point_types.h>

#include <cmath>
#include <limits>

namespace pcl_mchmm {
namespace features {

std::string
toString (PCLDescriptorType type)
{
  switch (type) {
  case PCLDescriptorType::SHOT:
    return "shot";
  case PCLDescriptorType::FPFH:
    return "fpfh";
  case PCLDescriptorType::SpinImage:
    return "spin";
  case PCLDescriptorType::RoPS:
    return "rops";
  }
  return "unknown";
}

namespace {

template <typename Descriptor, typename Accessor>
void
copyRows (const pcl::PointCloud<Descriptor>& cloud,
          int size,
          Accessor data,
          Eigen::MatrixXf& out,
          std::vector<char>& valid)
{
  out.setZero (static_cast<Eigen::Index> (cloud.size()), size);
  valid.assign (cloud.size(), 0);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float* d = data (cloud[i]);
    bool finite = true;
    for (int k = 0; k < size; ++k)
      finite = finite && std::isfinite (d[k]);
    if (!finite)
      continue;
    for (int k = 0; k < size; ++k)
      out (static_cast<Eigen::Index> (i), k) = d[k];
    valid[i] = 1;
  }
}

} // namespace

bool
computePCLDescriptors (PCLDescriptorType type,
                       const mesh::TriangleMesh& mesh,
                       const std::vector<int>& vertices,
                       double support_radius,
                       int threads,
                       Eigen::MatrixXf& out,
                       std::vector<char>& valid,
                       std::string* error)
{
  DescriptorSurface surface;
  surface.points = mesh.vertices();
  surface.normals = mesh.vertexNormals();
  surface.triangles = mesh.faces();
  return computePCLDescriptors (
      type, surface, vertices, support_radius, threads, out, valid, error);
}

bool
computePCLDescriptors (PCLDescriptorType type,
                       const DescriptorSurface& input,
                       const std::vector<int>& vertices,
                       double support_radius,
                       int threads,
                       Eigen::MatrixXf& out,
                       std::vector<char>& valid,
                       std::string* error)
{
  out.resize (0, 0);
  valid.clear();
  auto fail = [&] (const std::string& why) {
    if (error)
      *error = why;
    return false;
  };
  const int n = static_cast<int> (input.points.size());
  if (n == 0)
    return fail ("the surface is empty");
  if (input.normals.size() != input.points.size())
    return fail ("the surface has " + std::to_string (input.normals.size()) +
                 " normals for " + std::to_string (n) + " points");
  if (type == PCLDescriptorType::RoPS && input.triangles.empty())
    return fail ("RoPS needs the surface's triangles");
  for (const auto& t : input.triangles)
    if (t.minCoeff() < 0 || t.maxCoeff() >= n)
      return fail ("a triangle indexes a point out of range");
  if (!(support_radius > 0.0) || !std::isfinite (support_radius))
    return fail ("the support radius must be a positive finite length");
  for (int v : vertices)
    if (v < 0 || v >= n)
      return fail ("vertex " + std::to_string (v) + " out of range");

  auto surface = pcl::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  surface->resize (n);
  for (int v = 0; v < n; ++v) {
    auto& p = (*surface)[v];
    p.getVector3fMap() = input.points[v].cast<float>();
    p.getNormalVector3fMap() = input.normals[v].cast<float>();
    p.curvature = 0.f;
  }
  auto keypoints = pcl::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  for (int v : vertices)
    keypoints->push_back ((*surface)[v]);
  auto tree = pcl::make_shared<pcl::search::KdTree<pcl::PointNormal>>();
  const int nthreads = std::max (1, threads);

  switch (type) {
  case PCLDescriptorType::SHOT: {
    pcl::SHOTEstimationOMP<pcl::PointNormal, pcl::PointNormal, pcl::SHOT352> shot;
    shot.setNumberOfThreads (nthreads);
    shot.setSearchMethod (tree);
    shot.setSearchSurface (surface);
    shot.setInputNormals (surface);
    shot.setInputCloud (keypoints);
    shot.setRadiusSearch (support_radius);
    shot.setLRFRadius (support_radius);
    pcl::PointCloud<pcl::SHOT352> d;
    shot.compute (d);
    copyRows (
        d, 352, [] (const pcl::SHOT352& s) { return s.descriptor; }, out, valid);
    break;
  }
  case PCLDescriptorType::FPFH: {
    pcl::FPFHEstimationOMP<pcl::PointNormal, pcl::PointNormal, pcl::FPFHSignature33>
        fpfh;
    fpfh.setNumberOfThreads (nthreads);
    fpfh.setSearchMethod (tree);
    fpfh.setSearchSurface (surface);
    fpfh.setInputNormals (surface);
    fpfh.setInputCloud (keypoints);
    fpfh.setRadiusSearch (support_radius);
    pcl::PointCloud<pcl::FPFHSignature33> d;
    fpfh.compute (d);
    copyRows (
        d, 33, [] (const pcl::FPFHSignature33& s) { return s.histogram; }, out, valid);
    break;
  }
  case PCLDescriptorType::SpinImage: {
    pcl::SpinImageEstimation<pcl::PointNormal, pcl::PointNormal, pcl::Histogram<153>>
        spin;
    spin.setSearchMethod (tree);
    spin.setSearchSurface (surface);
    // PCL's spin image indexes its normals by the INPUT cloud (the keypoints' own
    // normals are the image axes; neighbour normals are only read for a support angle,
    // which is off).
    spin.setInputNormals (keypoints);
    spin.setInputCloud (keypoints);
    spin.setRadiusSearch (support_radius);
    pcl::PointCloud<pcl::Histogram<153>> d;
    spin.compute (d);
    copyRows (
        d, 153, [] (const pcl::Histogram<153>& s) { return s.histogram; }, out, valid);
    break;
  }
  case PCLDescriptorType::RoPS: {
    auto xyz = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    pcl::copyPointCloud (*surface, *xyz);
    auto kp = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    pcl::copyPointCloud (*keypoints, *kp);
    std::vector<pcl::Vertices> triangles (input.triangles.size());
    for (std::size_t f = 0; f < triangles.size(); ++f) {
      const Eigen::Vector3i& t = input.triangles[f];
      triangles[f].vertices = {t[0], t[1], t[2]};
    }
    pcl::ROPSEstimation<pcl::PointXYZ, pcl::Histogram<135>> rops;
    rops.setSearchMethod (pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
    rops.setSearchSurface (xyz);
    rops.setInputCloud (kp);
    rops.setTriangles (triangles);
    rops.setRadiusSearch (support_radius);
    rops.setSupportRadius (static_cast<float> (support_radius));
    rops.setNumberOfPartitionBins (5);
    rops.setNumberOfRotations (3);
    pcl::PointCloud<pcl::Histogram<135>> d;
    rops.compute (d);
    copyRows (
        d, 135, [] (const pcl::Histogram<135>& s) { return s.histogram; }, out, valid);
    break;
  }
  }
  if (out.rows() != static_cast<Eigen::Index> (vertices.size()))
    return fail ("PCL " + toString (type) + " returned " + std::to_string (out.rows()) +
                 " descriptors for " + std::to_string (vertices.size()) + " keypoints");
  return true;
}

Eigen::MatrixXd
euclideanCostMatrix (const Eigen::MatrixXf& a,
                     const std::vector<char>& valid_a,
                     const Eigen::MatrixXf& b,
                     const std::vector<char>& valid_b)
{
  Eigen::MatrixXd cost (a.rows(), b.rows());
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    for (Eigen::Index j = 0; j < b.rows(); ++j)
      cost (i, j) = valid_a[i] && valid_b[j] && a.cols() == b.cols()
                        ? (a.row (i).cast<double>() - b.row (j).cast<double>()).norm()
                        : std::numeric_limits<double>::infinity();
  return cost;
}

} // namespace features
} // namespace pcl_mchmm
