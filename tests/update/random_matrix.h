// Shared helper of the update tests: a matrix of independent standard normal entries.
#pragma once

#include <Eigen/Core>

#include "sim/random.h"

namespace tdvio {
namespace testing {

/// rows x cols, entries N(0, 1) drawn row by row from *rng.
inline Eigen::MatrixXd RandomMatrix(int rows, int cols, sim::SimRng* rng) {
  Eigen::MatrixXd M(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) M(i, j) = rng->Normal();
  return M;
}

}  // namespace testing
}  // namespace tdvio
