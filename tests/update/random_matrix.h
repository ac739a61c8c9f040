// Shared helper of the update tests: a matrix of independent standard normal entries.
#pragma once

#include <random>

#include <Eigen/Core>

namespace tdvio {
namespace testing {

/// rows x cols, entries N(0, 1) drawn row by row from *rng.
inline Eigen::MatrixXd RandomMatrix(int rows, int cols, std::mt19937* rng) {
  std::normal_distribution<double> nd(0.0, 1.0);
  Eigen::MatrixXd M(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) M(i, j) = nd(*rng);
  return M;
}

}  // namespace testing
}  // namespace tdvio
