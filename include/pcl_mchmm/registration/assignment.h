#pragma once

/** \file assignment.h
 * \brief Optimal one-to-one assignment (Hungarian / Jonker-Volgenant shortest
 * augmenting path) with "dummy" rows and columns for keypoints that should stay
 * unmatched (method.md §7.2).
 *
 * Eigen only (no PCL), usable on its own; CorrespondenceRejectorOneToOneAssignment
 * wraps it for PCL.
 */

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl_mchmm {
namespace registration {

/** \brief Settings of solveAssignment. */
struct AssignmentSettings {
  /// Cost c_0 of leaving a keypoint unmatched, as a quantile of the finite entries of
  /// the cost matrix (default 0.5 = the median, method.md §7.2; unitless, in [0, 1],
  /// linear interpolation between order statistics). A pair (i, j) can only be part of
  /// the solution when cost(i, j) <= c_0: every row and every column left unmatched is
  /// charged c_0 / 2, so a matched pair replaces a charge of c_0. Hence a row whose
  /// every cost is > c_0 always stays unmatched (pairs at exactly c_0 change nothing
  /// and are kept when the solver's tie-breaking picks them). A negative value disables
  /// the dummies: the solution then has as many pairs with a finite cost as possible
  /// (min(M, N) when nothing is forbidden), and among those the lowest total cost.
  double dummy_quantile = 0.5;
};

/** \brief c_0 = the `quantile`-quantile of the finite entries of `cost` (linear
 * interpolation, "type 7"). \return +inf when `cost` has no finite entry; NaN when
 * `quantile` is outside [0, 1] or is NaN. */
double
assignmentDummyCost (const Eigen::MatrixXd& cost, double quantile);

/** \brief Exact minimum-cost one-to-one assignment of the rows of `cost` (M x N, any M,
 * N >= 0) to its columns.
 *
 * Entries equal to +inf are forbidden pairs (never returned). NaN and -inf entries are
 * errors. Objective: with dummies (settings.dummy_quantile in [0, 1]), total =
 * sum_{matched (i,j)} cost(i,j) + c_0 / 2 * (unmatched rows + unmatched columns);
 * without dummies (dummy_quantile < 0), first the number of finite pairs is maximised,
 * then total = sum_{matched (i,j)} cost(i,j). An empty matrix, or one without finite
 * entries, gives no pairs and total = 0. Ties between optimal solutions are broken
 * deterministically (same input => same output).
 *
 * \param[in]  cost        M x N cost matrix (lower = better; any sign).
 * \param[out] row_to_col  size M; the column of each row, or -1 when the row is
 * unmatched. \param[out] total       optional: the objective above. \param[in] settings
 * dummy cost. \param[out] error       optional: why it failed. \return false
 * (row_to_col all -1, total NaN) on NaN / -inf entries or an invalid quantile.
 *
 * Complexity, K = max(M, N): with dummies and fewer than K^2 / 8 pairs cheaper than
 * c_0 (e.g. a pre-filtered shortlist), successive shortest paths on those pairs only,
 * O(M E log E) worst case for E such pairs and typically far less; otherwise O(K^3)
 * time and O(K^2) memory (a dense Hungarian).
 */
bool
solveAssignment (const Eigen::MatrixXd& cost,
                 std::vector<int>& row_to_col,
                 double* total = nullptr,
                 const AssignmentSettings& settings = AssignmentSettings(),
                 std::string* error = nullptr);

/// Largest K accepted by solveSmallAssignment.
constexpr int kMaxSmallAssignment = 8;

/** \brief Minimum-cost perfect matching of a small dense K x K row-major matrix of
 * finite costs, 1 <= K <= kMaxSmallAssignment, without heap allocation (the Hungarian
 * method of solveAssignment without dummies). The HMM state matching of the model-only
 * pre-filter (hmm::modelDissimilarity) runs it twice per keypoint pair, millions of
 * times per scene. \return false (col_of_row untouched) when K is out of range. */
bool
solveSmallAssignment (const double* cost, int K, int* col_of_row);

} // namespace registration
} // namespace pcl_mchmm
