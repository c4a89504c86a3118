#include <pcl_mchmm/registration/assignment.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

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
 * Shortest-augmenting-path solvers (a dense O(K^3) Hungarian, and a sparse one for the
 * dummy formulation) are short, exact for real costs, and tested against brute force.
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
 * it reaches a free column). O(K^3). Writes row -> column into col_of_row. The caller
 * owns the work arrays (K + 1 entries each), so that small problems need no heap.
 * Deterministic: ties go to the lowest column index. */
void
hungarianSquare (const double* a,
                 int K,
                 double* u,
                 double* v,
                 double* min_slack,
                 int* row_of_col,
                 int* prev_col,
                 char* used,
                 int* col_of_row)
{
  const double inf = std::numeric_limits<double>::infinity();
  // 1-based internally; column 0 is the virtual root of each phase.
  std::fill (u, u + K + 1, 0.0);
  std::fill (v, v + K + 1, 0.0);
  std::fill (row_of_col, row_of_col + K + 1, 0);
  std::fill (prev_col, prev_col + K + 1, 0);
  for (int i = 1; i <= K; ++i) {
    row_of_col[0] = i;
    int col = 0;
    std::fill (min_slack, min_slack + K + 1, inf);
    std::fill (used, used + K + 1, 0);
    do {
      used[col] = 1;
      const int row = row_of_col[col];
      const double* a_row = a + static_cast<std::size_t> (row - 1) * K;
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
  for (int j = 1; j <= K; ++j)
    col_of_row[row_of_col[j] - 1] = j - 1;
}

std::vector<int>
hungarianSquare (const std::vector<double>& a, int K)
{
  std::vector<double> u (K + 1), v (K + 1), min_slack (K + 1);
  std::vector<int> row_of_col (K + 1), prev_col (K + 1), col_of_row (K, -1);
  std::vector<char> used (K + 1);
  hungarianSquare (a.data(),
                   K,
                   u.data(),
                   v.data(),
                   min_slack.data(),
                   row_of_col.data(),
                   prev_col.data(),
                   used.data(),
                   col_of_row.data());
  return col_of_row;
}

/** Minimum of sum_{matched} gain over partial matchings, where row i may take column j
 * at gain cost(i, j) - c0 < 0 (only those pairs are edges) or stay unmatched at 0.
 * Successive shortest augmenting paths on the sparse edge lists: row i also owns a
 * private zero-cost "unmatched" column N + i, so every phase ends, and Dijkstra (a
 * binary heap ordered by (distance, column)) only visits the columns reachable through
 * edges. Column potentials v keep the reduced costs c_ik - v_k - (c_ij - v_j) of the
 * matched rows i -> j non-negative. With ~20 candidates per column of a 700 x 400
 * matrix this is ~100x faster than the dense K^3 method, which pays for every +inf
 * entry. */
std::vector<int>
sparseAssignmentWithDummies (const Eigen::MatrixXd& cost, double c0)
{
  const int M = static_cast<int> (cost.rows());
  const int N = static_cast<int> (cost.cols());
  const double inf = std::numeric_limits<double>::infinity();
  // Edge lists per row: real columns with cost < c0 (gain < 0), then the private dummy.
  std::vector<int> first (M + 1, 0), column;
  std::vector<double> weight;
  for (int i = 0; i < M; ++i) {
    for (int j = 0; j < N; ++j)
      if (cost (i, j) < c0) {
        column.push_back (j);
        weight.push_back (cost (i, j) - c0);
      }
    column.push_back (N + i);
    weight.push_back (0.0);
    first[i + 1] = static_cast<int> (column.size());
  }
  const int C = N + M;
  std::vector<double> v (C, 0.0), dist (C, inf);
  std::vector<int> row_of_col (C, -1), col_of_row (M, -1), pred_row (C, -1);
  // pred_weight[k]: gain of the edge pred_row[k] -> k; matched_weight[i]: of i's match.
  std::vector<double> pred_weight (C, 0.0), matched_weight (M, 0.0);
  std::vector<char> done (C, 0);
  std::vector<int> touched, finished;
  using Entry = std::pair<double, int>; // (distance, column): ties by column index
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;
  for (int s = 0; s < M; ++s) {
    touched.clear();
    finished.clear();
    auto relax = [&] (int row, double base) {
      for (int e = first[row]; e < first[row + 1]; ++e) {
        const int k = column[e];
        // A finished column keeps its label: round-off can make a reduced cost
        // slightly negative, and relabelling it would break the predecessor tree.
        if (done[k])
          continue;
        const double d = base + weight[e] - v[k];
        if (d < dist[k]) {
          if (dist[k] == inf)
            touched.push_back (k);
          dist[k] = d;
          pred_row[k] = row;
          pred_weight[k] = weight[e];
          heap.emplace (d, k);
        }
      }
    };
    relax (s, 0.0);
    int sink = -1;
    double sink_dist = 0.0;
    while (!heap.empty()) {
      const auto [d, k] = heap.top();
      heap.pop();
      if (done[k] || d > dist[k])
        continue;
      done[k] = 1;
      finished.push_back (k);
      const int i = row_of_col[k];
      if (i < 0) {
        sink = k;
        sink_dist = d;
        break;
      }
      // Row i is matched to k: moving it to another column k' costs the difference of
      // the reduced costs, so the base is the path length minus the matched edge's.
      relax (i, d - (matched_weight[i] - v[k]));
    }
    while (!heap.empty())
      heap.pop();
    // The private dummy is always reachable, so a sink exists.
    for (int k : finished)
      v[k] += dist[k] - sink_dist;
    for (int k = sink; k >= 0;) {
      const int i = pred_row[k];
      const int next = col_of_row[i];
      col_of_row[i] = k;
      row_of_col[k] = i;
      matched_weight[i] = pred_weight[k];
      if (i == s)
        break;
      k = next;
    }
    for (int k : touched) {
      dist[k] = inf;
      done[k] = 0;
    }
  }
  for (int i = 0; i < M; ++i)
    if (col_of_row[i] >= N)
      col_of_row[i] = -1;
  return col_of_row;
}

} // namespace

bool
solveSmallAssignment (const double* cost, int K, int* col_of_row)
{
  if (K < 1 || K > kMaxSmallAssignment)
    return false;
  double u[kMaxSmallAssignment + 1], v[kMaxSmallAssignment + 1],
      min_slack[kMaxSmallAssignment + 1];
  int row_of_col[kMaxSmallAssignment + 1], prev_col[kMaxSmallAssignment + 1];
  char used[kMaxSmallAssignment + 1];
  hungarianSquare (cost, K, u, v, min_slack, row_of_col, prev_col, used, col_of_row);
  return true;
}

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

  // The pairs that can be part of a solution with dummies: those cheaper than c_0.
  const int K = std::max (M, N);
  Eigen::Index useful = 0;
  if (use_dummies)
    useful = (cost.array() < c0).count();
  std::vector<int> col_of_row;
  if (use_dummies && 8 * useful < static_cast<Eigen::Index> (K) * K) {
    // Few useful pairs (e.g. a pre-filtered shortlist): the sparse solver never looks
    // at the rest (`bench_registration BM_AssignmentRecognitionShape`: 732 x 400 with
    // 20 finite costs per column, ~3.5 ms against ~250 ms for the dense method).
    col_of_row = sparseAssignmentWithDummies (cost, c0);
  }
  else {
    /* One K x K perfect matching, K = max(M, N), instead of the textbook (M+N)^2
     * padding:
     *  - with dummies, the objective equals c_0 (M + N) / 2 + sum_{matched} (cost -
     * c_0), i.e. only pairs with cost < c_0 can help. Entry (i, j) becomes min(cost,
     * c_0) and padding entries c_0; any perfect matching of that matrix, after dropping
     * pairs with cost > c_0, is a partial matching with the same value of sum
     * (min(cost, c_0) - c_0), and any partial matching completes to a perfect one that
     * is no worse, so the optima coincide (pairs with cost == c_0 change nothing);
     *  - without dummies, forbidden entries cost BIG > K * (hi - lo), so one more
     * forbidden pair always costs more than any saving on the finite ones: the number
     * of finite pairs is maximised first. */
    std::vector<double> a (static_cast<std::size_t> (K) * K);
    const double big = (hi - lo + 1.0) * (K + 1.0);
    for (int i = 0; i < K; ++i)
      for (int j = 0; j < K; ++j) {
        double& e = a[static_cast<std::size_t> (i) * K + j];
        if (i >= M || j >= N)
          e = use_dummies ? c0 : 0.0;
        else if (use_dummies)
          e = std::min (cost (i, j), c0);
        else
          e = std::isfinite (cost (i, j)) ? cost (i, j) - lo : big;
      }
    col_of_row = hungarianSquare (a, K);
  }

  double sum = 0.0;
  int matched = 0;
  for (int i = 0; i < M; ++i) {
    const int j = col_of_row[i];
    if (j < 0 || j >= N)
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
