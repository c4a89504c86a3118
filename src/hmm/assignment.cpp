#include <pcl_mchmm/hmm/assignment.h>

#include <algorithm>
#include <limits>

namespace pcl_mchmm {
namespace hmm {

double
solveAssignment (const Eigen::MatrixXd& cost, std::vector<int>& assignment)
{
  assignment.clear();
  const int n = static_cast<int> (cost.rows());
  const int m = static_cast<int> (cost.cols());
  if (n == 0)
    return 0.0;
  if (n > m || !cost.allFinite())
    return std::numeric_limits<double>::infinity();
  const double inf = std::numeric_limits<double>::infinity();
  // Shortest augmenting paths with row potentials u and column potentials v (1-based,
  // column 0 is the virtual source). p[j] = row matched to column j.
  std::vector<double> u (n + 1, 0.0), v (m + 1, 0.0), min_v (m + 1);
  std::vector<int> p (m + 1, 0), way (m + 1, 0);
  std::vector<char> used (m + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill (min_v.begin(), min_v.end(), inf);
    std::fill (used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j])
          continue;
        const double reduced = cost (i0 - 1, j - 1) - u[i0] - v[j];
        if (reduced < min_v[j]) {
          min_v[j] = reduced;
          way[j] = j0;
        }
        if (min_v[j] < delta) {
          delta = min_v[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        }
        else
          min_v[j] -= delta;
      }
      j0 = j1;
    }
    while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    }
    while (j0 != 0);
  }
  assignment.assign (n, -1);
  for (int j = 1; j <= m; ++j)
    if (p[j] != 0)
      assignment[p[j] - 1] = j - 1;
  double total = 0.0;
  for (int i = 0; i < n; ++i)
    total += cost (i, assignment[i]);
  return total;
}

} // namespace hmm
} // namespace pcl_mchmm
