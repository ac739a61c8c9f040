// Tolerant covariance test (covariance_check.h): a just-augmented (exactly singular)
// covariance passes, also through an EKF update with the full check; a genuinely indefinite
// one (smallest eigenvalue -1e-3 of the largest) stops with a reason; the full-check
// interval counts updates.
#include "state/covariance_check.h"

#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "math/so3.h"
#include "state/state_fixture.h"
#include "state/state_helper.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

using testing::MakeState;
using testing::RandomSpd;

double RelativeMinEigenvalue(const Eigen::MatrixXd& P) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(P, Eigen::EigenvaluesOnly);
  return es.eigenvalues()(0) / es.eigenvalues()(P.rows() - 1);
}

// Q diag(lambda) Q^T with a random orthogonal Q (every diagonal entry and 2x2 minor is then
// a mixture of all eigenvalues).
Eigen::MatrixXd WithEigenvalues(const Eigen::VectorXd& lambda, uint64_t seed) {
  const int n = static_cast<int>(lambda.size());
  sim::SimRng rng = testing::TestRng(seed);
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = rng.Normal();
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(A).householderQ();
  const Eigen::MatrixXd P = Q * lambda.asDiagonal() * Q.transpose();
  return 0.5 * (P + Eigen::MatrixXd(P.transpose()));
}

TEST(CovarianceCheck, OptionsValidate) {
  CovarianceCheckOptions o;
  EXPECT_EQ(o.validate(), "");
  o.full_check_interval = 0;
  EXPECT_NE(o.validate().find("full_check_interval"), std::string::npos);
  o = CovarianceCheckOptions();
  o.relative_tolerance = -1.0;
  EXPECT_NE(o.validate().find("relative_tolerance"), std::string::npos);
  State st(ImuStateValue(), Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 0.0, 0);
  EXPECT_THROW(st.set_covariance_check(o), InputError);
}

TEST(CovarianceCheck, JustAugmentedCovariancePassesAlsoThroughAFullCheckedUpdate) {
  auto st = MakeState();
  for (int k = 0; k < 4; ++k) {
    StateHelper::AugmentClone(st.get(), 1000 + k, Eigen::Vector3d(0.3, -0.2, 0.1 * k));
  }
  // Exactly singular: 4 clones, each a linear function of the IMU pose and td.
  EXPECT_LT(std::abs(RelativeMinEigenvalue(st->covariance())), 1e-12);
  EXPECT_NO_THROW(StateHelper::CheckCovariance(*st, "test"));
  const CovarianceCheckResult r = StateHelper::TestCovariance(*st);
  EXPECT_TRUE(r.ok) << r.reason;
  EXPECT_TRUE(r.full);
  // Accepted by the shifted Cholesky alone, without the eigen-decomposition.
  EXPECT_FALSE(r.used_eigen);

  // An update over the clones right after the augmentation, with the full check on (what
  // threw "not positive definite" on every MSCKF update with the strict Cholesky check).
  sim::SimRng rng = testing::TestRng(4);
  std::vector<Variable*> vars;
  for (auto& c : st->clones()) vars.push_back(c.second.get());
  vars.push_back(&st->extrinsics());
  const int m = 6 * 4 + 6;
  for (int it = 0; it < 20; ++it) {
    Eigen::MatrixXd H(5, m);
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < m; ++j) H(i, j) = rng.Normal() * 300.0;
    EXPECT_NO_THROW(StateHelper::EkfUpdate(st.get(), vars, H, Eigen::VectorXd::Zero(5),
                                           Eigen::MatrixXd::Identity(5, 5), true))
        << "update " << it;
  }
  // Still singular (the update keeps the linear dependence) and still accepted, without
  // eigenvalues.
  EXPECT_LT(RelativeMinEigenvalue(st->covariance()), 1e-12);
  EXPECT_NO_THROW(StateHelper::CheckCovariance(*st, "test"));
  EXPECT_FALSE(StateHelper::TestCovariance(*st).used_eigen);
}

TEST(CovarianceCheck, IndefiniteMatrixFailsTheFullTestWithItsEigenvalue) {
  Eigen::VectorXd lambda(30);
  for (int i = 0; i < 30; ++i) lambda(i) = std::pow(10.0, -0.2 * i);  // 1 .. 1.6e-6
  lambda(29) = -1e-3;
  const Eigen::MatrixXd P = WithEigenvalues(lambda, 8);
  // The O(n^2) necessary test cannot see it (positive diagonal, 2x2 minors fine) ...
  const CovarianceCheckResult cheap = CheckCovarianceCheap(P, 1e-9);
  EXPECT_TRUE(cheap.ok) << cheap.reason;
  // ... the full test does, and says why.
  const CovarianceCheckResult full = CheckCovarianceFull(P, 1e-9);
  EXPECT_FALSE(full.ok);
  EXPECT_TRUE(full.used_eigen);
  EXPECT_NEAR(full.min_eigenvalue, -1e-3, 1e-12);
  EXPECT_NEAR(full.max_eigenvalue, 1.0, 1e-12);
  EXPECT_EQ(full.reason.rfind("covariance not positive semi-definite: smallest eigenvalue", 0), 0u)
      << full.reason;
  EXPECT_NE(full.reason.find("relative -0.001"), std::string::npos) << full.reason;
  // A rounding-size negative eigenvalue is accepted, a slightly larger one is not.
  lambda(29) = -1e-13;
  EXPECT_TRUE(CheckCovarianceFull(WithEigenvalues(lambda, 8), 1e-9).ok);
  lambda(29) = -1e-8;
  EXPECT_FALSE(CheckCovarianceFull(WithEigenvalues(lambda, 8), 1e-9).ok);
  // Cheap failures: non-positive diagonal, |correlation| > 1, asymmetry, NaN.
  Eigen::MatrixXd B = Eigen::MatrixXd::Identity(3, 3);
  B(1, 1) = 0.0;
  EXPECT_NE(CheckCovarianceCheap(B, 1e-9).reason.find("diagonal 1 is not positive"), std::string::npos);
  B = Eigen::MatrixXd::Identity(3, 3);
  B(0, 2) = B(2, 0) = 1.01;
  EXPECT_NE(CheckCovarianceCheap(B, 1e-9).reason.find("2x2 principal minor (2, 0)"), std::string::npos);
  B(0, 2) = 0.5;
  EXPECT_NE(CheckCovarianceCheap(B, 1e-9).reason.find("not symmetric"), std::string::npos);
  B(0, 2) = B(2, 0) = std::nan("");
  EXPECT_NE(CheckCovarianceCheap(B, 1e-9).reason.find("non-finite"), std::string::npos);
}

TEST(CovarianceCheck, UpdateMakingPIndefiniteStopsCleanly) {
  // P+ = P - u u^T / s with u = P h, s = h^T P h + r. A negative r (a broken noise model)
  // with s > max_i u_i^2 / P_ii keeps S and the diagonal positive but P+ indefinite.
  auto st = MakeState(5);
  const std::vector<Variable*> vars = {&st->imu(), &st->extrinsics(), &st->td()};
  const Eigen::MatrixXd P0 = st->covariance();
  const ImuStateValue x0 = st->imu().value();
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(1, 22);
  H(0, 0) = 1.0;
  H(0, 4) = -0.5;
  H(0, 21) = 2.0;
  const Eigen::VectorXd u = P0 * H.transpose();
  const double hPh = (H * u)(0);
  double ratio = 0.0;
  for (int i = 0; i < 22; ++i) ratio = std::max(ratio, u(i) * u(i) / P0(i, i));
  ASSERT_LT(ratio, hPh);
  const double s = ratio + 0.5 * (hPh - ratio);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, s - hPh);
  try {
    StateHelper::EkfUpdate(st.get(), vars, H, Eigen::VectorXd::Constant(1, 0.01), R, true);
    FAIL() << "no FilterError";
  } catch (const FilterError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("StateHelper::EkfUpdate: covariance not positive semi-definite"),
              std::string::npos) << what;
    EXPECT_NE(what.find("state unchanged"), std::string::npos) << what;
  }
  EXPECT_EQ(st->covariance(), P0);
  EXPECT_EQ(st->imu().value().p_G_I, x0.p_G_I);
}

TEST(CovarianceCheck, FullCheckIntervalCountsUpdates) {
  auto st = MakeState(6);
  CovarianceCheckOptions o;
  o.full_check_interval = 3;
  st->set_covariance_check(o);
  const std::vector<Variable*> vars = {&st->td()};
  const Eigen::MatrixXd H = Eigen::MatrixXd::Ones(1, 1);
  const Eigen::VectorXd r = Eigen::VectorXd::Zero(1);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(1, 1);
  std::vector<int> counts;
  for (int i = 0; i < 4; ++i) {
    StateHelper::EkfUpdate(st.get(), vars, H, r, R, true);
    counts.push_back(st->updates_since_full_check());
  }
  EXPECT_EQ(counts, (std::vector<int>{1, 2, 0, 1}));
  // Updates without the full check do not count.
  StateHelper::EkfUpdate(st.get(), vars, H, r, R, false);
  EXPECT_EQ(st->updates_since_full_check(), 1);
}

}  // namespace
}  // namespace tdvio
