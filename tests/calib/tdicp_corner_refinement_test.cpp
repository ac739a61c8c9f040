// The corner refinement of TD-ICP's board answer (src/calib/tdicp_corner_refinement.h): the
// corner residual's Jacobians against central differences, and on simulated board runs
// (Kelly & Sukhatme's Table 1 conditions) an answer near the truth, with a stated sigma that
// covers its error.
#include "calib/tdicp_corner_refinement.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tdvio/calib/tdicp_calibration.h"
#include "tdvio/core/constants.h"
#include "eval/tdicp_monte_carlo.h"
#include "math/so3.h"
#include "sim/simulator.h"

namespace tdvio {
namespace {

TEST(CornerRefinementResidual, JacobiansMatchCentralDifferences) {
  const CameraModel camera(PaperBoardConfig(1).camera.intrinsics);
  const Eigen::Matrix3d R0 = so3::Exp(Eigen::Vector3d(0.2, -0.3, 0.1));
  const Eigen::Matrix3d R_C_I = so3::Exp(Eigen::Vector3d(-1.2, 0.4, 0.7));
  const Eigen::Vector3d p_B(0.15, -0.05, 0.0);
  const Eigen::Vector3d phi(0.01, -0.02, 0.015), eps(-0.01, 0.005, 0.02);
  // The camera 0.6 m in front of the board's point: p_C = R0 (p_B - p_B_C).
  const Eigen::Vector3d p_B_C = p_B - R0.transpose() * Eigen::Vector3d(0.05, -0.03, 0.6);
  const Eigen::Vector2d uv(330.0, 250.0);
  Eigen::Vector2d r;
  Eigen::Matrix<double, 2, 3> J_phi, J_eps, J_p;
  ASSERT_TRUE(CornerRefinementResidual(camera, R0, R_C_I, p_B, uv, phi, eps, p_B_C, &r, &J_phi,
                                       &J_eps, &J_p));
  const double h = 1e-6;
  auto residual = [&](const Eigen::Vector3d& ph, const Eigen::Vector3d& ep, const Eigen::Vector3d& p) {
    Eigen::Vector2d out;
    EXPECT_TRUE(CornerRefinementResidual(camera, R0, R_C_I, p_B, uv, ph, ep, p, &out));
    return out;
  };
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(k);
    const Eigen::Vector2d d_phi = (residual(phi + e, eps, p_B_C) - residual(phi - e, eps, p_B_C)) / (2 * h);
    const Eigen::Vector2d d_eps = (residual(phi, eps + e, p_B_C) - residual(phi, eps - e, p_B_C)) / (2 * h);
    const Eigen::Vector2d d_p = (residual(phi, eps, p_B_C + e) - residual(phi, eps, p_B_C - e)) / (2 * h);
    EXPECT_LT((J_phi.col(k) - d_phi).norm(), 1e-5 * (1.0 + d_phi.norm())) << "phi " << k;
    EXPECT_LT((J_eps.col(k) - d_eps).norm(), 1e-5 * (1.0 + d_eps.norm())) << "eps " << k;
    EXPECT_LT((J_p.col(k) - d_p).norm(), 1e-5 * (1.0 + d_p.norm())) << "p " << k;
  }
  // The Jacobians are not zero (the test can fail).
  EXPECT_GT(J_phi.norm(), 1.0);
  EXPECT_GT(J_eps.norm(), 1.0);
  EXPECT_GT(J_p.norm(), 1.0);
}

// Table 1 conditions on the three boards, two trials each: the refined td is within 0.5 ms
// and 4 of its sigmas of the truth, the rotation within 0.2 deg, the mean error under
// 0.25 ms (300 trials: 0.10 ms against TD-ICP's 0.15 ms; docs/RESULTS.md §10; six trials
// are too few to rank the two), and with the option off the answer is TD-ICP's.
TEST(TdIcpCornerRefinement, RefinesTdIcpsAnswerOnSimulatedBoards) {
  double sum_refined = 0;
  int n = 0;
  for (int board = 1; board <= 3; ++board) {
    for (uint64_t seed : {11u, 12u}) {
      sim::SimulationConfig cfg = PaperBoardConfig(board);
      const double td = 0.012 * (seed == 11u ? 1.0 : -1.0);
      cfg.time_offset.td0_s = td;
      const sim::SimulatedRun run = sim::Simulate(cfg, seed);
      CameraImuCalibration guess = run.truth.calib;
      guess.td_s = 0;
      guess.q_C_I = run.truth.calib.q_C_I * so3::ExpQuat(Eigen::Vector3d(5, -4, 3) * kDegToRad);
      TdIcpCalibrationOptions o;
      o.board.pixel_sigma_px = run.truth.pixel_noise_px;
      const TdIcpCalibration c =
          CalibrateTdIcp(run.dataset, guess, run.truth.noise.gyro_noise_density, o);
      ASSERT_TRUE(c.ok) << c.message;
      ASSERT_TRUE(c.refinement.ran);
      ASSERT_TRUE(c.refinement.ok) << c.refinement.message;
      EXPECT_EQ(c.calib.td_s, c.refinement.td_s);
      EXPECT_EQ(c.td_sigma_s, c.refinement.td_sigma_s);
      const double err = c.calib.td_s - td;
      EXPECT_LT(std::abs(err), 0.5e-3) << "board " << board << " seed " << seed;
      EXPECT_LT(std::abs(err), 4.0 * c.td_sigma_s + 1e-5) << "board " << board << " seed " << seed;
      EXPECT_LT(so3::LogQuat(c.calib.q_C_I.conjugate() * run.truth.calib.q_C_I).norm() * kRadToDeg,
                0.2);
      sum_refined += std::abs(err);
      ++n;
      // Off: TD-ICP's answer, untouched.
      o.board.refine_corners = false;
      const TdIcpCalibration plain =
          CalibrateTdIcp(run.dataset, guess, run.truth.noise.gyro_noise_density, o);
      EXPECT_FALSE(plain.refinement.ran);
      EXPECT_EQ(plain.calib.td_s, plain.result.td_s);
      EXPECT_EQ(plain.calib.td_s, c.result.td_s);
    }
  }
  EXPECT_LT(sum_refined / n, 0.25e-3);
}

}  // namespace
}  // namespace tdvio
