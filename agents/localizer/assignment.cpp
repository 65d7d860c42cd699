#include "assignment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace coop::localizer {

std::vector<int> solve_assignment(const Eigen::MatrixXd& cost, double unassigned_cost) {
  if (!std::isfinite(unassigned_cost)) {
    throw std::invalid_argument("solve_assignment: unassigned_cost must be finite");
  }
  const int n = static_cast<int>(cost.rows());
  const int m_real = static_cast<int>(cost.cols());
  std::vector<int> result(static_cast<std::size_t>(n), -1);
  if (n == 0 || m_real == 0) {
    return result;
  }
  // n dummy columns at unassigned_cost make the problem square-or-wide and always feasible. A
  // real cell at or above unassigned_cost is clamped just above it: a row using it could move
  // to a free dummy for less, so the optimum never does.
  const int m = m_real + n;
  const double blocked = unassigned_cost + 1.0;
  auto a = [&](int i, int j) {
    if (j >= m_real) {
      return unassigned_cost;
    }
    const double c = cost(i, j);
    return std::isfinite(c) && c < unassigned_cost ? c : blocked;
  };

  constexpr double kInf = std::numeric_limits<double>::infinity();
  // 1-based arrays: p[j] = row matched to column j (0 = none), way[j] = previous column on the
  // augmenting path; u, v = row and column potentials.
  std::vector<double> u(static_cast<std::size_t>(n) + 1, 0.0);
  std::vector<double> v(static_cast<std::size_t>(m) + 1, 0.0);
  std::vector<int> p(static_cast<std::size_t>(m) + 1, 0);
  std::vector<int> way(static_cast<std::size_t>(m) + 1, 0);
  std::vector<double> minv(static_cast<std::size_t>(m) + 1);
  std::vector<char> used(static_cast<std::size_t>(m) + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), kInf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = kInf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) {
          continue;
        }
        const double cur = a(i0 - 1, j - 1) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  for (int j = 1; j <= m_real; ++j) {
    const int i = p[j] - 1;
    if (i >= 0 && a(i, j - 1) < unassigned_cost) {
      result[static_cast<std::size_t>(i)] = j - 1;
    }
  }
  return result;
}

double assignment_cost(const Eigen::MatrixXd& cost, const std::vector<int>& assignment,
                       double unassigned_cost) {
  double total = 0.0;
  for (std::size_t i = 0; i < assignment.size(); ++i) {
    total +=
        assignment[i] < 0 ? unassigned_cost : cost(static_cast<Eigen::Index>(i), assignment[i]);
  }
  return total;
}

}  // namespace coop::localizer
