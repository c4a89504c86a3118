#include <pcl_mchmm/registration/assignment.h>

#include <algorithm>
#include <cmath>
#include <limits>

/* Why not Boost's `maximum_weighted_matching`
 * (boost/graph/maximum_weighted_matching.hpp, Boost 1.74)? It was checked first, and
 * rejected:
 *  - it is Edmonds' blossom algorithm for *general* graphs, so it is not the bipartite
 * assignment we need, and it is known to be wrong in the Boost version installed here:
 * it returns a non-optimal matching on a small bipartite graph (boostorg/graph#306),
 * gives wrong answers / fails assertions / segfaults / never terminates on some graphs
 * (#399, #199, #223); it was only rewritten after Boost 1.86;
 *  - with floating-point weights it initialises its duals with
 * numeric_limits<double>::min() (the smallest *positive* double, not the lowest), which
 * only works for integer weights;
 *  - it allocates a |V| x |V| table of edge descriptors per call.
 * An exact O(K^3) Hungarian / Jonker-Volgenant shortest-augmenting-path solver on a
 * dense K x K matrix is ~50 lines, exact for real costs, and tested against brute
 * force.
 */

namespace pcl_mchmm {
namespace registration {

namespace {

bool
fail (std::string* error, const std::string& message)
{
  if (error != nullptr)
    *error = message;
  return false;
}

/** Minimum-cost perfect matching on a dense K x K row-major matrix `a` of finite costs
 * (the classic shortest-augmenting-path Hungarian method with row/column potentials u,
 * v: each of the K phases adds one row and grows a Dijkstra tree on reduced costs until
 * it reaches a free column). O(K^3). Returns row -> column. Deterministic: ties go to
 * the lowest column index. */
std::vector<int>
hungarianSquare (const std::vector<double>& a, int K)
{
  const double inf = std::numeric_limits<double>::infinity();
  // 1-based internally; column 0 is the virtual root of each phase.
  std::vector<double> u (K + 1, 0.0), v (K + 1, 0.0), min_slack (K + 1);
  std::vector<int> row_of_col (K + 1, 0), prev_col (K + 1, 0);
  std::vector<char> used (K + 1);
  for (int i = 1; i <= K; ++i) {
    row_of_col[0] = i;
    int col = 0;
    std::fill (min_slack.begin(), min_slack.end(), inf);
    std::fill (used.begin(), used.end(), 0);
    do {
      used[col] = 1;
      const int row = row_of_col[col];
      const double* a_row = a.data() + static_cast<std::size_t> (row - 1) * K;
      double delta = inf;
      int next_col = 0;
      for (int j = 1; j <= K; ++j) {
        if (used[j])
          continue;
        const double reduced = a_row[j - 1] - u[row] - v[j];
        if (reduced < min_slack[j]) {
          min_slack[j] = reduced;
          prev_col[j] = col;
        }
        if (min_slack[j] < delta) {
          delta = min_slack[j];
          next_col = j;
        }
      }
      for (int j = 0; j <= K; ++j) {
        if (used[j]) {
          u[row_of_col[j]] += delta;
          v[j] -= delta;
        }
        else
          min_slack[j] -= delta;
      }
      col = next_col;
    }
    while (row_of_col[col] != 0);
    // Augment along the alternating path back to the root.
    do {
      const int p = prev_col[col];
      row_of_col[col] = row_of_col[p];
      col = p;
    }
    while (col != 0);
  }
  std::vector<int> col_of_row (K, -1);
  for (int j = 1; j <= K; ++j)
    col_of_row[row_of_col[j] - 1] = j - 1;
  return col_of_row;
}

} // namespace

double
assignmentDummyCost (const Eigen::MatrixXd& cost, double quantile)
{
  if (!(quantile >= 0.0 && quantile <= 1.0))
    return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> finite;
  finite.reserve (static_cast<std::size_t> (cost.size()));
  for (Eigen::Index k = 0; k < cost.size(); ++k)
    if (std::isfinite (cost.data()[k]))
      finite.push_back (cost.data()[k]);
  if (finite.empty())
    return std::numeric_limits<double>::infinity();
  std::sort (finite.begin(), finite.end());
  const double pos = quantile * static_cast<double> (finite.size() - 1);
  const std::size_t lo = static_cast<std::size_t> (std::floor (pos));
  const std::size_t hi = std::min (lo + 1, finite.size() - 1);
  const double frac = pos - static_cast<double> (lo);
  return finite[lo] + frac * (finite[hi] - finite[lo]);
}

bool
solveAssignment (const Eigen::MatrixXd& cost,
                 std::vector<int>& row_to_col,
                 double* total,
                 const AssignmentSettings& settings,
                 std::string* error)
{
  const int M = static_cast<int> (cost.rows());
  const int N = static_cast<int> (cost.cols());
  row_to_col.assign (M, -1);
  if (total != nullptr)
    *total = std::numeric_limits<double>::quiet_NaN();

  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (Eigen::Index k = 0; k < cost.size(); ++k) {
    const double c = cost.data()[k];
    if (std::isnan (c))
      return fail (error, "solveAssignment: the cost matrix contains NaN");
    if (c == -std::numeric_limits<double>::infinity())
      return fail (error, "solveAssignment: the cost matrix contains -inf");
    if (std::isfinite (c)) {
      lo = std::min (lo, c);
      hi = std::max (hi, c);
    }
  }
  const bool use_dummies = !(settings.dummy_quantile < 0.0);
  if (use_dummies && !(settings.dummy_quantile <= 1.0))
    return fail (
        error, "solveAssignment: dummy_quantile must be in [0, 1] (or < 0 to disable)");

  const bool any_finite = lo <= hi;
  const double c0 =
      use_dummies ? assignmentDummyCost (cost, settings.dummy_quantile) : 0.0;
  if (M == 0 || N == 0 || !any_finite) {
    // Nothing can be matched (and c_0 is undefined without finite costs).
    if (total != nullptr)
      *total = 0.0;
    return true;
  }

  /* Reduction to one K x K perfect matching, K = max(M, N), instead of the textbook
   * (M+N)^2 padding:
   *  - with dummies, the objective equals c_0 (M + N) / 2 + sum_{matched} (cost - c_0),
   * i.e. only pairs with cost < c_0 can help. Entry (i, j) becomes min(cost, c_0) and
   * padding entries c_0; any perfect matching of that matrix, after dropping pairs with
   * cost > c_0, is a partial matching with the same value of sum (min(cost, c_0) -
   * c_0), and any partial matching completes to a perfect one that is no worse (its
   *    unmatched real rows can take unmatched real columns at a gain <= 0), so the
   * optima coincide (pairs with cost == c_0 change nothing; they are kept);
   *  - without dummies, forbidden entries cost BIG > K * (hi - lo), so one more
   * forbidden pair always costs more than any saving on the finite ones: the number of
   * finite pairs is maximised first. */
  const int K = std::max (M, N);
  std::vector<double> a (static_cast<std::size_t> (K) * K);
  const double big = (hi - lo + 1.0) * (K + 1.0);
  for (int i = 0; i < K; ++i)
    for (int j = 0; j < K; ++j) {
      double& e = a[static_cast<std::size_t> (i) * K + j];
      if (i >= M || j >= N)
        e = use_dummies ? c0 : 0.0;
      else {
        const double c = cost (i, j);
        if (use_dummies)
          e = std::min (c, c0);
        else
          e = std::isfinite (c) ? c - lo : big;
      }
    }
  const std::vector<int> col_of_row = hungarianSquare (a, K);

  double sum = 0.0;
  int matched = 0;
  for (int i = 0; i < M; ++i) {
    const int j = col_of_row[i];
    if (j >= N)
      continue;
    const double c = cost (i, j);
    if (!std::isfinite (c) || (use_dummies && c > c0))
      continue;
    row_to_col[i] = j;
    sum += c;
    ++matched;
  }
  if (total != nullptr)
    *total = use_dummies ? sum + 0.5 * c0 * (M + N - 2 * matched) : sum;
  return true;
}

} // namespace registration
} // namespace pcl_mchmm
