// The two point types the library searches (clouds of positions, ICP targets with
// normals): the only translation unit that compiles FLANN's search for them.
#include <pcl_mchmm/search/impl/serial_kdtree.hpp>

namespace pcl_mchmm {
namespace search {

template class SerialKdTree<pcl::PointXYZ>;
template class SerialKdTree<pcl::PointNormal>;

} // namespace search
} // namespace pcl_mchmm
