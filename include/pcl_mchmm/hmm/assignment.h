#pragma once

/** \file assignment.h
 * \brief Minimum-cost assignment (Hungarian / Kuhn-Munkres with potentials, O(n² m)),
 * used to match the states of two HMMs. Deterministic: ties are resolved by the lowest
 * column index.
 */

#include <Eigen/Core>

#include <vector>

namespace pcl_mchmm {
namespace hmm {

/** \brief Solves min Σ_i cost(i, assignment[i]) over injective maps rows -> columns.
 *
 * \param[in] cost n x m matrix with n <= m and finite entries.
 * \param[out] assignment size n, the column of each row.
 * \return the minimum total cost, or +infinity (and an empty assignment) when n > m or
 * a cost is not finite. An empty matrix gives 0. */
double
solveAssignment (const Eigen::MatrixXd& cost, std::vector<int>& assignment);

} // namespace hmm
} // namespace pcl_mchmm
