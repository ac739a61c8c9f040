#include "state/state_helper.h"


#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <gtest/gtest.h>

#include "state/covariance_check.h"

#include "tdvio/core/error.h"
#include "filter/synthetic_motion.h"
#include "math/so3.h"
#include "propagation/propagator.h"
#include "state/state_fixture.h"
#include "test_support/numeric_diff.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

using testing::MakeState;
using testing::RandomSpd;

TEST(Variables, BoxPlusBoxMinusRoundTrip) {
  ImuStateValue a;
  a.q_G_I = so3::ExpQuat(Eigen::Vector3d(0.1, 2.0, -0.5));
  Eigen::Matrix<double, 15, 1> dx;
  for (int i = 0; i < 15; ++i) dx(i) = 0.01 * (i - 7);
  const ImuStateValue b = a.BoxPlus(dx);
  EXPECT_LT((ImuStateValue::BoxMinus(b, a) - dx).norm(), 1e-12);
  // Left perturbation: R_b = Exp(dtheta) R_a.
  const Eigen::Matrix3d Rb = so3::Exp(dx.head<3>()) * a.q_G_I.toRotationMatrix();
  EXPECT_LT((b.q_G_I.toRotationMatrix() - Rb).norm(), 1e-12);
  BoardGravity g(Eigen::Matrix3d::Identity());
  g.BoxPlus(Eigen::Vector2d(0.1, -0.2));
  EXPECT_LT((g.R_G_B() - so3::Exp(Eigen::Vector3d(0.1, -0.2, 0))).norm(), 1e-12);
}

TEST(StateHelper, AddToCovarianceRejectsBadPriorAndDuplicates) {
  State st(ImuStateValue(), Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 0.0, 0);
  EXPECT_THROW(StateHelper::AddToCovariance(&st, &st.td(), -Eigen::MatrixXd::Identity(1, 1)), FilterError);
  StateHelper::AddToCovariance(&st, &st.td(), Eigen::MatrixXd::Identity(1, 1));
  EXPECT_THROW(StateHelper::AddToCovariance(&st, &st.td(), Eigen::MatrixXd::Identity(1, 1)), FilterError);
  EXPECT_EQ(st.td().id(), 0);
  EXPECT_EQ(st.dim(), 1);
}

TEST(State, TdSigmaIsZeroUntilEstimatedThenFromTheCovariance) {
  State st(ImuStateValue(), Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 0.0, 0);
  EXPECT_EQ(st.td_sigma_s(), 0.0);
  StateHelper::AddToCovariance(&st, &st.imu(), Eigen::MatrixXd::Identity(15, 15));
  StateHelper::AddToCovariance(&st, &st.td(), Eigen::MatrixXd::Identity(1, 1) * 4e-6);
  EXPECT_DOUBLE_EQ(st.td_sigma_s(), 2e-3);
}

TEST(StateHelper, EkfUpdateIsJosephAndKeepsPsymmetricPd) {
  auto st = MakeState();
  const Eigen::MatrixXd P0 = st->covariance();
  const ImuStateValue x0 = st->imu().value();
  const double td0 = st->td().td_s();
  // A measurement over [td, imu] (order differs from covariance order on purpose).
  sim::SimRng rng = testing::TestRng(5);
  const int k = 4;
  Eigen::MatrixXd H(k, 16);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < 16; ++j) H(i, j) = rng.Normal();
  Eigen::VectorXd r(k);
  for (int i = 0; i < k; ++i) r(i) = 0.01 * rng.Normal();
  const Eigen::MatrixXd R = 1e-4 * Eigen::MatrixXd::Identity(k, k);
  const UpdateInfo info = StateHelper::EkfUpdate(st.get(), {&st->td(), &st->imu()}, H, r, R);
  EXPECT_EQ(info.rows, k);
  // Reference: full-state H, textbook Joseph form.
  Eigen::MatrixXd Hf = Eigen::MatrixXd::Zero(k, 22);
  Hf.col(st->td().id()) = H.col(0);
  Hf.block(0, st->imu().id(), k, 15) = H.rightCols(15);
  const Eigen::MatrixXd S = Hf * P0 * Hf.transpose() + R;
  const Eigen::MatrixXd K = P0 * Hf.transpose() * S.inverse();
  const Eigen::MatrixXd IKH = Eigen::MatrixXd::Identity(22, 22) - K * Hf;
  const Eigen::MatrixXd Pj = IKH * P0 * IKH.transpose() + K * R * K.transpose();
  EXPECT_LT((st->covariance() - Pj).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((st->covariance() - st->covariance().transpose()).cwiseAbs().maxCoeff(), 1e-18);
  EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(st->covariance()).info(), Eigen::Success);
  // Correction applied with the error convention.
  const Eigen::VectorXd dx = K * r;
  EXPECT_NEAR(st->td().td_s() - td0, dx(st->td().id()), 1e-15);
  const Eigen::Matrix<double, 15, 1> dimu = ImuStateValue::BoxMinus(st->imu().value(), x0);
  EXPECT_LT((dimu - dx.segment(st->imu().id(), 15)).norm(), 1e-12);
  EXPECT_NEAR(info.chi2, r.dot(S.inverse() * r), 1e-9);
}

// The update P - W^T W (W = L^-1 M^T, S = L L^T) against the textbook Joseph form on an
// MSCKF-sized random case (22 + 11 clones = 88 dims, 40 rows): once over the clones only
// (contiguous columns), once over [extrinsics, clones, td] (gathered columns); also right
// after an augmentation (P exactly singular) with the full covariance check on; and with a
// square upper-triangular H over the clones (the compressed form: triangular products).
TEST(StateHelper, EkfUpdateEqualsJosephOnAnMsckfSizedCase) {
  for (const int variant : {0, 1, 2}) {
    const bool gathered = variant == 1, triangular = variant == 2;
    auto st = MakeState(21);
    for (int c = 0; c < 11; ++c) {
      StateHelper::AugmentClone(st.get(), 5000 + c, Eigen::Vector3d(0.2, -0.4, 0.1 * c));
      StateHelper::Propagate(st.get(), {&st->imu()}, Eigen::MatrixXd::Identity(15, 15),
                             RandomSpd(15, 40 + c, 1e-4), 1000 + c);
    }
    // The last clone without a propagation after it: P is singular.
    StateHelper::AugmentClone(st.get(), 6000, Eigen::Vector3d(0.1, 0.1, 0.1));
    StateHelper::Marginalize(st.get(), st->clones().begin()->second.get());
    ASSERT_EQ(st->dim(), 88);
    std::vector<Variable*> vars;
    if (gathered) vars.push_back(&st->extrinsics());
    for (auto& c : st->clones()) vars.push_back(c.second.get());
    if (gathered) vars.push_back(&st->td());
    std::vector<int> cols;
    for (const Variable* v : vars)
      for (int i = 0; i < v->size(); ++i) cols.push_back(v->id() + i);
    const int m = static_cast<int>(cols.size()), k = triangular ? m : 40, n = st->dim();
    sim::SimRng rng = testing::TestRng(8 + variant);
    Eigen::MatrixXd H(k, m);
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < m; ++j) H(i, j) = (triangular && i > j) ? 0.0 : 300.0 * rng.Normal();
    Eigen::VectorXd r(k);
    for (int i = 0; i < k; ++i) r(i) = rng.Normal();
    const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(k, k);
    const Eigen::MatrixXd P0 = st->covariance();
    const PoseVariable* c0 = st->clones().begin()->second.get();
    const Eigen::Vector3d p0 = c0->p_G_I();
    const UpdateInfo info = StateHelper::EkfUpdate(st.get(), vars, H, r, R, true);
    Eigen::MatrixXd Hf = Eigen::MatrixXd::Zero(k, n);
    for (int j = 0; j < m; ++j) Hf.col(cols[j]) = H.col(j);
    const Eigen::MatrixXd S = Hf * P0 * Hf.transpose() + R;
    const Eigen::MatrixXd K = P0 * Hf.transpose() * S.inverse();
    const Eigen::MatrixXd IKH = Eigen::MatrixXd::Identity(n, n) - K * Hf;
    const Eigen::MatrixXd Pj = IKH * P0 * IKH.transpose() + K * R * K.transpose();
    const double scale = P0.cwiseAbs().maxCoeff();
    EXPECT_LT((st->covariance() - Pj).cwiseAbs().maxCoeff(), 1e-12 * scale) << "variant " << variant;
    EXPECT_EQ((st->covariance() - st->covariance().transpose()).cwiseAbs().maxCoeff(), 0.0);
    const Eigen::VectorXd dx = K * r;
    EXPECT_LT((c0->p_G_I() - p0 - dx.segment(c0->id() + 3, 3)).norm(), 1e-12 * (1 + dx.norm()));
    EXPECT_NEAR(info.chi2, r.dot(S.ldlt().solve(r)), 1e-9 * info.chi2);
    // The singular direction survives the update and the full check accepts it.
    EXPECT_TRUE(StateHelper::TestCovariance(*st).ok);
  }
}

// PrepareUpdate leaves the state alone; ApplyUpdate of its terms is EkfUpdate bit for bit;
// terms for another dimension are refused.
TEST(StateHelper, PrepareThenApplyIsEkfUpdate) {
  auto a = MakeState(12);
  auto b = MakeState(12);
  sim::SimRng rng = testing::TestRng(13);
  Eigen::MatrixXd H(3, 7);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 7; ++j) H(i, j) = rng.Normal();
  const Eigen::VectorXd r = Eigen::Vector3d(0.01, -0.02, 0.005);
  const Eigen::MatrixXd R = 1e-3 * Eigen::MatrixXd::Identity(3, 3);
  const Eigen::MatrixXd P0 = b->covariance();
  const UpdateInfo ia = StateHelper::EkfUpdate(a.get(), {&a->extrinsics(), &a->td()}, H, r, R);
  const EkfUpdateTerms t = StateHelper::PrepareUpdate(*b, {&b->extrinsics(), &b->td()}, H, r, R);
  EXPECT_EQ(b->covariance(), P0);
  EXPECT_EQ(t.rows, 3);
  EXPECT_EQ(t.dim, 22);
  const UpdateInfo ib = StateHelper::ApplyUpdate(b.get(), t);
  EXPECT_EQ(a->covariance(), b->covariance());
  EXPECT_EQ(a->extrinsics().p_C_I(), b->extrinsics().p_C_I());
  EXPECT_EQ(a->td().td_s(), b->td().td_s());
  EXPECT_EQ(ia.chi2, ib.chi2);
  EXPECT_GT(ia.chi2, 0.0);
  StateHelper::AugmentClone(b.get(), 99, Eigen::Vector3d::Zero());
  EXPECT_THROW(StateHelper::ApplyUpdate(b.get(), t), FilterError);
}

TEST(StateHelper, ManyTightUpdatesStayPd) {
  auto st = MakeState(9);
  sim::SimRng rng = testing::TestRng(11);
  for (int it = 0; it < 300; ++it) {
    Eigen::MatrixXd H(2, 22);
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 22; ++j) H(i, j) = rng.Normal() * (j % 5 == 0 ? 1e3 : 1.0);
    StateHelper::EkfUpdate(st.get(), {&st->imu(), &st->extrinsics(), &st->td()}, H,
                           Eigen::Vector2d::Zero(), 1e-8 * Eigen::Matrix2d::Identity());
    const Eigen::MatrixXd Phi = Eigen::MatrixXd::Identity(15, 15) + 0.01 * RandomSpd(15, it, 1.0);
    StateHelper::Propagate(st.get(), {&st->imu()}, Phi, RandomSpd(15, it + 1, 1e-6), it);
  }
  EXPECT_NO_THROW(StateHelper::CheckCovariance(*st, "test"));
  // Exactly symmetric (an aliased `P = (P + P^T) / 2` in Eigen drifts off symmetry).
  const Eigen::MatrixXd& P = st->covariance();
  EXPECT_EQ((P - P.transpose()).cwiseAbs().maxCoeff(), 0.0);
}

TEST(StateHelper, EkfUpdateThrowsOnNonPdInnovation) {
  auto st = MakeState();
  const Eigen::MatrixXd P0 = st->covariance();
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(1, 1);
  // Rejected (the filter counts it and goes on), not a stop: UpdateRejected.
  EXPECT_THROW(StateHelper::EkfUpdate(st.get(), {&st->td()}, H, Eigen::VectorXd::Zero(1),
                                      -Eigen::MatrixXd::Identity(1, 1)),
               UpdateRejected);
  EXPECT_EQ(st->covariance(), P0);  // unchanged
  EXPECT_THROW(StateHelper::EkfUpdate(st.get(), {&st->td()}, Eigen::MatrixXd::Ones(1, 1),
                                      Eigen::VectorXd::Constant(1, std::nan("")),
                                      Eigen::MatrixXd::Identity(1, 1)),
               UpdateRejected);
  EXPECT_EQ(st->covariance(), P0);
}

// A measurement far tighter than the prior: P - W^T W cancels to (rounding of) zero on the
// measured direction, which the covariance test refuses; the Joseph form keeps it positive.
TEST(StateHelper, NearExactMeasurementFallsBackToTheJosephForm) {
  auto st = MakeState(21);
  const double R = 1e-40;
  const int i = st->td().id();
  {
    // The premise: the short form P - P h h^T P / (h^T P h + R) fails the covariance test
    // here (rounding leaves the td row's 2x2 minors negative).
    const Eigen::MatrixXd& P = st->covariance();
    const Eigen::VectorXd c = P.col(i);
    const Eigen::MatrixXd short_form = P - c * c.transpose() / (P(i, i) + R);
    ASSERT_FALSE(CheckCovarianceCheap(short_form, st->covariance_check().relative_tolerance).ok);
  }
  EXPECT_NO_THROW(StateHelper::EkfUpdate(st.get(), {&st->td()}, Eigen::MatrixXd::Ones(1, 1),
                                         Eigen::VectorXd::Constant(1, 1e-4),
                                         Eigen::MatrixXd::Constant(1, 1, R)));
  EXPECT_GT(st->covariance()(i, i), 0.0);
  EXPECT_LT(st->covariance()(i, i), 1e-30);
  EXPECT_NO_THROW(StateHelper::CheckCovariance(*st, "after the near-exact update"));
}

// Holding td (State::set_hold_td) is the Schmidt-Kalman update: the Joseph form with the
// optimal gain's td row set to zero. td's value and variance stay; the rest is updated with
// its correlations to td as they must be.
TEST(StateHelper, HeldTdIsTheSchmidtUpdate) {
  auto st = MakeState(31);
  sim::SimRng rng = testing::TestRng(32);
  Eigen::MatrixXd H(4, 22);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 22; ++j) H(i, j) = rng.Normal();
  const Eigen::Vector4d r(0.01, -0.02, 0.005, 0.03);
  const Eigen::MatrixXd R = 1e-3 * Eigen::MatrixXd::Identity(4, 4);
  const Eigen::MatrixXd P = st->covariance();
  const double td0 = st->td().td_s();
  const int c = st->td().id();
  // The expected result, by the definition.
  const Eigen::MatrixXd S = H * P * H.transpose() + R;
  Eigen::MatrixXd K = P * H.transpose() * S.inverse();
  const Eigen::VectorXd dx_full = K * r;
  K.row(c).setZero();
  const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(22, 22) - K * H;
  const Eigen::MatrixXd P_expected = A * P * A.transpose() + K * R * K.transpose();

  st->set_hold_td(true);
  StateHelper::EkfUpdate(st.get(), {&st->imu(), &st->extrinsics(), &st->td()}, H, r, R);
  EXPECT_EQ(st->td().td_s(), td0);
  EXPECT_EQ(st->covariance()(c, c), P(c, c));
  EXPECT_LT((st->covariance() - P_expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(std::abs(dx_full(c)), 1e-6) << "the test would not see a moved td";
  EXPECT_NO_THROW(StateHelper::CheckCovariance(*st, "after the held update"));
  // Released, the next update moves td again.
  st->set_hold_td(false);
  StateHelper::EkfUpdate(st.get(), {&st->imu(), &st->extrinsics(), &st->td()}, H, r, R);
  EXPECT_NE(st->td().td_s(), td0);
}

TEST(StateHelper, PropagateMatchesFullPhi) {
  auto st = MakeState();
  const Eigen::MatrixXd P0 = st->covariance();
  const Eigen::MatrixXd Phi = Eigen::MatrixXd::Identity(15, 15) + 0.1 * RandomSpd(15, 2, 1.0);
  const Eigen::MatrixXd Q = RandomSpd(15, 4, 1e-5);
  StateHelper::Propagate(st.get(), {&st->imu()}, Phi, Q, 2000);
  Eigen::MatrixXd Pf = Eigen::MatrixXd::Identity(22, 22);
  Pf.block(st->imu().id(), st->imu().id(), 15, 15) = Phi;
  Eigen::MatrixXd Qf = Eigen::MatrixXd::Zero(22, 22);
  Qf.block(st->imu().id(), st->imu().id(), 15, 15) = Q;
  EXPECT_LT((st->covariance() - (Pf * P0 * Pf.transpose() + Qf)).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_EQ(st->t_ns(), 2000);
}

TEST(StateHelper, AugmentCloneCovarianceAndMarginalize) {
  auto st = MakeState();
  const Eigen::MatrixXd P0 = st->covariance();
  const Eigen::Vector3d w(0.3, -1.0, 0.5);
  PoseVariable* c = StateHelper::AugmentClone(st.get(), 777, w);
  ASSERT_EQ(st->dim(), 28);
  EXPECT_EQ(c->id(), 22);
  EXPECT_EQ(st->clone(777), c);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, 22);
  J.block<6, 6>(0, st->imu().id()).setIdentity();
  J.col(st->td().id()) = StateHelper::CloneTdJacobian(st->imu().value(), w);
  EXPECT_LT((st->covariance().block(22, 22, 6, 6) - J * P0 * J.transpose()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((st->covariance().block(22, 0, 6, 22) - J * P0).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_THROW(StateHelper::AugmentClone(st.get(), 777, w), FilterError);
  // A second clone, then marginalise the first: ids shift, covariance is the sub-block.
  PoseVariable* c2 = StateHelper::AugmentClone(st.get(), 888, w);
  const Eigen::MatrixXd P2 = st->covariance();
  StateHelper::Marginalize(st.get(), c);
  EXPECT_EQ(st->dim(), 28);
  EXPECT_EQ(c2->id(), 22);
  EXPECT_EQ(st->clone(777), nullptr);
  EXPECT_LT((st->covariance().block(22, 22, 6, 6) - P2.block(28, 28, 6, 6)).cwiseAbs().maxCoeff(), 1e-18);
  EXPECT_LT((st->covariance().topLeftCorner(22, 22) - P0).cwiseAbs().maxCoeff(), 1e-18);
  EXPECT_THROW(StateHelper::Marginalize(st.get(), &st->imu()), FilterError);
}

// The clone's td Jacobian against central differences of the true dependence: the IMU pose
// propagated to t_cam + td (Li & Mourikis eq. 37; OpenVINS augment_clone).
TEST(StateHelper, CloneTdJacobianMatchesPropagatedPose) {
  const testing_motion::Motion m;
  ImuBuffer b;
  for (const ImuSample& s : testing_motion::MakeImu(m, 0, SecondsToNs(3.0), 5000000)) b.Add(s);
  ImuNoise n;
  n.gyro_noise_density = n.gyro_random_walk = n.accel_noise_density = n.accel_random_walk = 1e-3;
  n.rate_hz = 200;
  Propagator prop(PropagatorOptions(), n);
  const int64_t t_state = SecondsToNs(1.0), t_cam = SecondsToNs(1.4) + 1234;
  const double td = 0.0213;
  ImuStateValue x0 = m.State(t_state);
  x0.bg_rad_s = Eigen::Vector3d(0.01, 0.0, -0.02);
  ImuStateValue xc;
  const PropagationResult r = prop.PredictValue(b, x0, t_state, t_cam + SecondsToNs(td), &xc);
  ASSERT_TRUE(r.ok);
  const Eigen::Matrix<double, 6, 1> J = StateHelper::CloneTdJacobian(xc, r.w_I_rad_s);
  // The pose at t_cam + td' as (rotation error in G from xc, position), differentiated at td.
  auto pose_at = [&](double tdv) {
    ImuStateValue x;
    EXPECT_TRUE(prop.PredictValue(b, x0, t_state, t_cam + SecondsToNs(tdv), &x).ok);
    Eigen::Matrix<double, 6, 1> y;
    y << so3::LogQuat(x.q_G_I * xc.q_G_I.conjugate()), x.p_G_I;
    return y;
  };
  const Eigen::Matrix<double, 6, 1> num = testing::NumericDerivative(pose_at, td, 1e-4);
  EXPECT_LT((J - num).norm(), 1e-5 * (1 + num.norm())) << J.transpose() << "\n" << num.transpose();
}

}  // namespace
}  // namespace tdvio
