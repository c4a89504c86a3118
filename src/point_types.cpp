// The one translation unit that instantiates PCL's templates for pcl_mchmm's point
// types: the correspondence estimator base and the sample-consensus classes new a k-d
// tree over their feature type, and libpcl_* has none for a new type (pcl_notes §2.4).
#include <pcl_mchmm/point_types.h>

#include <pcl/impl/pcl_base.hpp>
#include <pcl/kdtree/impl/kdtree_flann.hpp>
#include <pcl/search/impl/kdtree.hpp>
#include <pcl/search/impl/search.hpp>

template class pcl::PCLBase<pcl_mchmm::MCHMMSignature>;
template class pcl::search::Search<pcl_mchmm::MCHMMSignature>;
template class pcl::search::KdTree<pcl_mchmm::MCHMMSignature>;
template class pcl::KdTreeFLANN<pcl_mchmm::MCHMMSignature>;

template class pcl::PCLBase<pcl_mchmm::GeodesicSpinImageSignature>;
template class pcl::search::Search<pcl_mchmm::GeodesicSpinImageSignature>;
template class pcl::search::KdTree<pcl_mchmm::GeodesicSpinImageSignature>;
template class pcl::KdTreeFLANN<pcl_mchmm::GeodesicSpinImageSignature>;
template class pcl::PCLBase<pcl_mchmm::ExponentialMapSignature>;
template class pcl::search::Search<pcl_mchmm::ExponentialMapSignature>;
template class pcl::search::KdTree<pcl_mchmm::ExponentialMapSignature>;
template class pcl::KdTreeFLANN<pcl_mchmm::ExponentialMapSignature>;
