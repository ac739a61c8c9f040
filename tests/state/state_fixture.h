// Shared setup of the state tests: a random SPD matrix and a State (IMU, extrinsics, td) at a
// fixed, non-trivial estimate with a fully correlated random covariance.
#pragma once

#include <cstdint>
#include <memory>

#include <Eigen/Core>

#include "math/so3.h"
#include "state/state.h"
#include "state/state_helper.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace testing {

/// scale * (A A^T / n + 0.1 I) with A n x n standard normal (seeded): well conditioned SPD.
inline Eigen::MatrixXd RandomSpd(int n, uint64_t seed, double scale = 1e-2) {
  sim::SimRng rng = testing::TestRng(seed);
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = rng.Normal();
  return scale * (A * A.transpose() / n + 0.1 * Eigen::MatrixXd::Identity(n, n));
}

/// IMU state (at IMU time 1000 ns), extrinsics and td (22 error-state dims) with the 22 x 22
/// covariance RandomSpd(22, seed).
inline std::unique_ptr<State> MakeState(uint64_t seed = 3) {
  ImuStateValue x;
  x.q_G_I = so3::ExpQuat(Eigen::Vector3d(0.3, -0.2, 1.0));
  x.p_G_I = Eigen::Vector3d(1, 2, 3);
  x.v_G_I = Eigen::Vector3d(0.5, -0.1, 0.2);
  auto st = std::make_unique<State>(x, so3::ExpQuat(Eigen::Vector3d(1.2, 0.1, -0.3)),
                                    Eigen::Vector3d(0.05, -0.02, 0.1), 0.03, 1000);
  StateHelper::AddToCovariance(st.get(), &st->imu(), Eigen::MatrixXd::Identity(15, 15) * 1e-3);
  StateHelper::AddToCovariance(st.get(), &st->extrinsics(), Eigen::MatrixXd::Identity(6, 6) * 1e-3);
  StateHelper::AddToCovariance(st.get(), &st->td(), Eigen::MatrixXd::Identity(1, 1) * 1e-4);
  // Correlate everything.
  StateHelper::SetInitialCovariance(st.get(), {&st->imu(), &st->extrinsics(), &st->td()},
                                    RandomSpd(22, seed));
  return st;
}

}  // namespace testing
}  // namespace tdvio
