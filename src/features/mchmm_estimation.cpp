#include <pcl_mchmm/features/impl/mchmm_estimation.hpp>
#include <pcl_mchmm/features/mchmm_estimation.h>

#include <pcl/impl/instantiate.hpp>

PCL_INSTANTIATE_PRODUCT (MCHMMEstimation,
                         ((pcl::PointXYZ) (pcl::PointNormal) (pcl::PointXYZRGB)) (
                             (pcl_mchmm::MCHMMSignature)))
