// SLAM landmarks in the state: the delayed initialisation (StateHelper::InitializeLandmark)
// gives the covariance of the linear-Gaussian model it claims, marginalising the landmark
// restores the covariance before it exactly, and a landmark's gauge rows are translation and
// yaw at its first estimate.
#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "state/gauge.h"
#include "state/landmark_variable.h"
#include "state/state_fixture.h"

namespace tdvio {
namespace {

TEST(Landmark, DelayedInitialisationCovarianceIsTheLinearModels) {
  std::unique_ptr<State> st = testing::MakeState(5);
  const Eigen::MatrixXd P0 = st->covariance();
  const int n = st->dim();
  // r1 = H_x1 dx + H_f1 df + n1 over [imu, extrinsics] (21 columns), H_f1 upper triangular.
  sim::SimRng rng = testing::TestRng(9);
  Eigen::MatrixXd H_x1(3, 21);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 21; ++j) H_x1(i, j) = rng.Normal();
  Eigen::Matrix3d H_f1;
  H_f1 << 2.0, 0.3, -0.4, 0.0, 1.5, 0.2, 0.0, 0.0, 0.8;
  const Eigen::Vector3d r1(0.1, -0.2, 0.05), p(1.0, 2.0, 3.0);
  const double sigma2 = 0.04;
  LandmarkVariable* lm = StateHelper::InitializeLandmark(
      st.get(), 42, p, {&st->imu(), &st->extrinsics()}, H_x1, H_f1, r1, sigma2);
  ASSERT_EQ(st->landmark(42), lm);
  ASSERT_EQ(st->dim(), n + 3);
  EXPECT_EQ(lm->id(), n);
  // df = H_f1^-1 (r1 - H_x1 dx - n1): the estimate takes r1, the error is linear in dx, n1.
  const Eigen::Matrix3d Hinv = H_f1.inverse();
  EXPECT_LT((lm->p_G_f() - (p + Hinv * r1)).norm(), 1e-12);
  EXPECT_LT((lm->p_G_f_fej() - p).norm(), 0.0 + 1e-15);
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(n + 3, n);
  L.topRows(n).setIdentity();
  L.bottomLeftCorner(3, 21) = -Hinv * H_x1;  // imu and extrinsics are the first 21 columns
  Eigen::MatrixXd expected = L * P0 * L.transpose();
  expected.bottomRightCorner<3, 3>() += sigma2 * Hinv * Hinv.transpose();
  EXPECT_LT((st->covariance() - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_THROW(StateHelper::InitializeLandmark(st.get(), 42, p, {&st->imu(), &st->extrinsics()},
                                               H_x1, H_f1, r1, sigma2),
               FilterError);  // the id exists
  Eigen::Matrix3d singular = H_f1;
  singular.row(2).setZero();
  EXPECT_THROW(StateHelper::InitializeLandmark(st.get(), 43, p, {&st->imu(), &st->extrinsics()},
                                               H_x1, singular, r1, sigma2),
               FilterError);
  // Marginalising the landmark removes it and leaves the covariance as before.
  StateHelper::Marginalize(st.get(), lm);
  EXPECT_EQ(st->landmark(42), nullptr);
  EXPECT_EQ(st->dim(), n);
  EXPECT_LT((st->covariance() - P0).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Landmark, GaugeRowsAreTranslationAndYawAtTheFirstEstimate) {
  std::unique_ptr<State> st = testing::MakeState(6);
  LandmarkVariable* lm = StateHelper::InitializeLandmark(
      st.get(), 7, Eigen::Vector3d(2.0, -1.0, 0.5), {&st->td()}, Eigen::MatrixXd::Zero(3, 1),
      Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.3, 0.0, 0.0), 1e-2);
  const Eigen::MatrixXd N = GaugeAtFirstEstimates({lm}, &st->imu());
  ASSERT_EQ(N.rows(), 3);
  EXPECT_LT((N.leftCols<3>() - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  // e_z x p_fej, not the current value (which moved by r1).
  EXPECT_LT((N.col(3) - Eigen::Vector3d(1.0, 2.0, 0.0)).norm(), 1e-15);
  EXPECT_LT((LandmarkGaugeRows(lm->p_G_f_fej()) - N).norm(), 1e-15);
}

}  // namespace
}  // namespace tdvio
