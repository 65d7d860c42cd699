/// @file
/// Optimal one-to-one assignment of rows (tracks) to columns (detections) with a cost for
/// leaving a row unassigned: the Hungarian (Kuhn-Munkres) algorithm in its shortest augmenting
/// path form with potentials, O(n^2 (m + n)). Small N is the use case (tens of UGVs, up to 96
/// image points per frame). Eigen only.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace coop::localizer {

/// Minimises the sum of cost(i, assignment[i]) over the assigned rows plus `unassigned_cost`
/// for each unassigned row, each column used at most once. A cell whose cost is not finite or
/// not below `unassigned_cost` is never used (that is the gate). Returns, per row, the column
/// or -1. `cost` is rows x columns; either may be 0.
std::vector<int> solve_assignment(const Eigen::MatrixXd& cost, double unassigned_cost);

/// Total cost of an assignment as solve_assignment() counts it (for tests and diagnostics).
double assignment_cost(const Eigen::MatrixXd& cost, const std::vector<int>& assignment,
                       double unassigned_cost);

}  // namespace coop::localizer
