#include <pcl_mchmm/features/baseline_estimation.h>
#include <pcl_mchmm/features/impl/baseline_estimation.hpp>

#include <pcl/impl/instantiate.hpp>

PCL_INSTANTIATE_PRODUCT (
    GeodesicSpinImageEstimation,
    ((pcl::PointXYZ) (pcl::PointNormal)) ((pcl_mchmm::GeodesicSpinImageSignature)))
PCL_INSTANTIATE_PRODUCT (
    ExponentialMapEstimation,
    ((pcl::PointXYZ) (pcl::PointNormal)) ((pcl_mchmm::ExponentialMapSignature)))
