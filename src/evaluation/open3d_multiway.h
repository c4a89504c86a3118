#pragma once
/** \file open3d_multiway.h
 * \brief The "open3d" method of the multi-view benchmark, in a translation unit of its
 * own (compiled only with PCL_MCHMM_HAVE_OPEN3D), so that Open3D's headers stay out of
 * the rest of the harness. Private to the evaluation library.
 */
#include <pcl_mchmm/evaluation/multiview_registration.h>

#include <ostream>
#include <string>

namespace pcl_mchmm {
namespace evaluation {

/** \brief Registers the loaded views with Open3D's pipeline (Open3DMultiwaySettings):
 * fills the records (RANSAC pose as `t`, ICP pose as `t_icp`), the graph (spanning-tree
 * edges, pruned loop closures as Contradicted) and the poses before and after the
 * pose-graph optimisation, for evaluateMultiview.
 * \return false with `error` on invalid settings */
bool
registerMultiviewOpen3D (MultiviewData& data,
                         MultiviewRun& run,
                         std::string* error,
                         std::ostream* log);

} // namespace evaluation
} // namespace pcl_mchmm
