#include <pcl_mchmm/registration/correspondence_rejection_one_to_one_assignment.h>

#include <algorithm>
#include <cmath>

namespace pcl_mchmm {
namespace registration {

CorrespondenceRejectorOneToOneAssignment::CorrespondenceRejectorOneToOneAssignment (
    const AssignmentSettings& settings)
: settings_ (settings)
{
  rejection_name_ = "CorrespondenceRejectorOneToOneAssignment";
}

void
CorrespondenceRejectorOneToOneAssignment::getRemainingCorrespondences (
    const pcl::Correspondences& original_correspondences,
    pcl::Correspondences& remaining_correspondences)
{
  remaining_correspondences.clear();
  dummy_cost_ = std::numeric_limits<double>::quiet_NaN();
  total_cost_ = std::numeric_limits<double>::quiet_NaN();

  // Compact row / column numbering: sorted distinct indices (deterministic).
  std::vector<pcl::index_t> rows, cols;
  std::size_t ignored = 0;
  auto usable = [] (const pcl::Correspondence& c) {
    return c.index_query >= 0 && c.index_match >= 0 && !std::isnan (c.distance) &&
           c.distance != -std::numeric_limits<float>::infinity();
  };
  for (const auto& c : original_correspondences) {
    if (!usable (c)) {
      ++ignored;
      continue;
    }
    rows.push_back (c.index_query);
    cols.push_back (c.index_match);
  }
  if (ignored > 0)
    PCL_WARN ("[pcl_mchmm::%s::getRemainingCorrespondences] ignored %zu "
              "correspondences with a "
              "negative index or a NaN / -inf distance.\n",
              getClassName().c_str(),
              ignored);
  std::sort (rows.begin(), rows.end());
  rows.erase (std::unique (rows.begin(), rows.end()), rows.end());
  std::sort (cols.begin(), cols.end());
  cols.erase (std::unique (cols.begin(), cols.end()), cols.end());
  const auto rank = [] (const std::vector<pcl::index_t>& v, pcl::index_t x) {
    return static_cast<int> (std::lower_bound (v.begin(), v.end(), x) - v.begin());
  };

  const int M = static_cast<int> (rows.size()), N = static_cast<int> (cols.size());
  Eigen::MatrixXd cost =
      Eigen::MatrixXd::Constant (M, N, std::numeric_limits<double>::infinity());
  Eigen::MatrixXi which =
      Eigen::MatrixXi::Constant (M, N, -1); // correspondence behind each entry
  for (std::size_t k = 0; k < original_correspondences.size(); ++k) {
    const auto& c = original_correspondences[k];
    if (!usable (c))
      continue;
    const int i = rank (rows, c.index_query), j = rank (cols, c.index_match);
    if (which (i, j) < 0 || c.distance < cost (i, j)) {
      cost (i, j) = c.distance;
      which (i, j) = static_cast<int> (k);
    }
  }

  std::vector<int> row_to_col;
  std::string error;
  if (!solveAssignment (cost, row_to_col, &total_cost_, settings_, &error)) {
    PCL_ERROR ("[pcl_mchmm::%s::getRemainingCorrespondences] %s; returning no "
               "correspondences.\n",
               getClassName().c_str(),
               error.c_str());
    return;
  }
  if (!(settings_.dummy_quantile < 0.0))
    dummy_cost_ = assignmentDummyCost (cost, settings_.dummy_quantile);

  for (int i = 0; i < M; ++i)
    if (row_to_col[i] >= 0)
      remaining_correspondences.push_back (
          original_correspondences[which (i, row_to_col[i])]);
  std::sort (remaining_correspondences.begin(),
             remaining_correspondences.end(),
             [] (const pcl::Correspondence& a, const pcl::Correspondence& b) {
               if (a.distance != b.distance)
                 return a.distance < b.distance;
               if (a.index_query != b.index_query)
                 return a.index_query < b.index_query;
               return a.index_match < b.index_match;
             });
}

} // namespace registration
} // namespace pcl_mchmm
