#include "assignment.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

namespace coop::localizer {
namespace {

/// Exhaustive optimum: every injective partial map rows -> columns.
double brute_force(const Eigen::MatrixXd& cost, double unassigned, int row,
                   std::vector<char>& used) {
  if (row == cost.rows()) {
    return 0.0;
  }
  double best = unassigned + brute_force(cost, unassigned, row + 1, used);
  for (int j = 0; j < cost.cols(); ++j) {
    if (!used[static_cast<std::size_t>(j)] && cost(row, j) < unassigned) {
      used[static_cast<std::size_t>(j)] = 1;
      best = std::min(best, cost(row, j) + brute_force(cost, unassigned, row + 1, used));
      used[static_cast<std::size_t>(j)] = 0;
    }
  }
  return best;
}

void expect_valid(const Eigen::MatrixXd& cost, const std::vector<int>& a, double unassigned) {
  ASSERT_EQ(a.size(), static_cast<std::size_t>(cost.rows()));
  std::vector<int> cols;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] >= 0) {
      ASSERT_LT(a[i], cost.cols());
      EXPECT_LT(cost(static_cast<Eigen::Index>(i), a[i]), unassigned) << "gated cell used";
      cols.push_back(a[i]);
    }
  }
  std::sort(cols.begin(), cols.end());
  EXPECT_EQ(std::adjacent_find(cols.begin(), cols.end()), cols.end()) << "column used twice";
}

TEST(Assignment, MatchesBruteForceOnRandomMatrices) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  std::uniform_int_distribution<int> size(0, 6);
  for (int trial = 0; trial < 400; ++trial) {
    const int n = size(rng);
    const int m = size(rng);
    Eigen::MatrixXd cost(n, m);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < m; ++j) {
        cost(i, j) = u(rng);
      }
    }
    const double unassigned = 6.0;
    const std::vector<int> a = solve_assignment(cost, unassigned);
    expect_valid(cost, a, unassigned);
    std::vector<char> used(static_cast<std::size_t>(m), 0);
    EXPECT_NEAR(assignment_cost(cost, a, unassigned), brute_force(cost, unassigned, 0, used), 1e-9)
        << "trial " << trial << " (" << n << "x" << m << ")";
  }
}

TEST(Assignment, PrefersTheGlobalOptimumToGreedy) {
  // Greedy takes (0,0) = 1 and then pays 10 for (1,1); the optimum is 2 + 2.
  Eigen::MatrixXd cost(2, 2);
  cost << 1.0, 2.0, 2.0, 10.0;
  const std::vector<int> a = solve_assignment(cost, 100.0);
  EXPECT_EQ(a, (std::vector<int>{1, 0}));
}

TEST(Assignment, GatedCellsAndNonFiniteCostsAreNeverUsed) {
  Eigen::MatrixXd cost(3, 2);
  const double inf = std::numeric_limits<double>::infinity();
  cost << 5.0, inf, std::numeric_limits<double>::quiet_NaN(), 1.0, 4.0, 4.5;
  const std::vector<int> a = solve_assignment(cost, 4.2);
  EXPECT_EQ(a, (std::vector<int>{-1, 1, 0}));
}

TEST(Assignment, EmptyProblems) {
  EXPECT_TRUE(solve_assignment(Eigen::MatrixXd(0, 3), 1.0).empty());
  EXPECT_EQ(solve_assignment(Eigen::MatrixXd(2, 0), 1.0), (std::vector<int>{-1, -1}));
}

TEST(Assignment, RefusesANonFiniteUnassignedCost) {
  EXPECT_THROW(
      solve_assignment(Eigen::MatrixXd::Zero(1, 1), std::numeric_limits<double>::infinity()),
      std::invalid_argument);
}

}  // namespace
}  // namespace coop::localizer
