// Gauge of VIO (state/gauge.h) and the gauge-keeping re-anchoring of the first estimates
// (StateHelper::ReanchorFirstEstimates; docs/math/msckf.md "Re-anchoring the first estimates").
#include "state/gauge.h"

#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "math/so3.h"
#include "state_fixture.h"

namespace tdvio {
namespace {

using testing::MakeState;
using testing::RandomSpd;

// A state with three clones whose first estimates (taken at augmentation) differ from
// their values, as after an EKF update, and a full SPD covariance.
std::unique_ptr<State> MakeStateWithMovedClones() {
  auto st = MakeState(5);
  ImuStateValue x = st->imu().value();
  for (int k = 0; k < 3; ++k) {
    x.p_G_I += Eigen::Vector3d(1.5, -0.7 + 0.4 * k, 0.2);
    x.q_G_I = so3::ExpQuat(Eigen::Vector3d(0.05, -0.1, 0.4)) * x.q_G_I;
    st->imu().set_value(x);
    st->imu().SaveFirstEstimate();
    StateHelper::AugmentClone(st.get(), 100 + k, Eigen::Vector3d(0.1, 0.2, -0.3));
  }
  // "Updated" values: clones and IMU moved away from their first estimates.
  int k = 0;
  for (auto& kv : st->clones()) {
    PoseVariable* c = kv.second.get();
    c->set(so3::ExpQuat(Eigen::Vector3d(0.01, -0.02, 0.03 * (k + 1))) * c->q_G_I(),
           c->p_G_I() + Eigen::Vector3d(0.3 * (k + 1), -0.2, 0.1 * k));
    ++k;
  }
  ImuStateValue moved = st->imu().value();
  moved.p_G_I += Eigen::Vector3d(-0.4, 0.6, 0.05);
  moved.v_G_I += Eigen::Vector3d(0.2, -0.3, 0.0);
  st->imu().set_value(moved);
  StateHelper::SetInitialCovariance(st.get(), st->estimated_variables(),
                                    RandomSpd(st->dim(), 11, 1.0));
  return st;
}

std::vector<Variable*> ImuAndClones(State* st) {
  std::vector<Variable*> v{&st->imu()};
  for (auto& kv : st->clones()) v.push_back(kv.second.get());
  return v;
}

// The gauge embedded in the full error state (zero rows for extrinsics and td).
Eigen::MatrixXd FullGauge(State* st) {
  const std::vector<Variable*> vars = ImuAndClones(st);
  const Eigen::MatrixXd N = GaugeAtFirstEstimates(vars, &st->imu());
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(st->dim(), 4);
  int row = 0;
  for (const Variable* v : vars) {
    F.middleRows(v->id(), v->size()) = N.middleRows(row, v->size());
    row += v->size();
  }
  return F;
}

TEST(Gauge, BasisLeavesImagesUnchangedInTheErrorConvention) {
  // A yaw ε about G's z moves an IMU/clone position p to Exp(ε e_z) p ~ p + ε e_z x p and
  // its attitude by the left perturbation ε e_z; a translation t adds t to positions only.
  auto st = MakeStateWithMovedClones();
  const std::vector<Variable*> vars = ImuAndClones(st.get());
  const Eigen::MatrixXd N = GaugeAtFirstEstimates(vars, &st->imu());
  ASSERT_EQ(N.rows(), 15 + 3 * 6);
  const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
  EXPECT_TRUE((N.block<3, 3>(ImuState::kP, 0).isIdentity()));
  EXPECT_TRUE((N.block<3, 3>(ImuState::kTheta, 0).isZero()));
  EXPECT_TRUE((N.block<3, 1>(ImuState::kTheta, 3).isApprox(ez)));
  EXPECT_TRUE((N.block<3, 1>(ImuState::kV, 3).isApprox(ez.cross(st->imu().fej().v_G_I))));
  EXPECT_TRUE((N.block<6, 1>(ImuState::kBg, 3).isZero()));
  int row = 15;
  for (const auto& kv : st->clones()) {
    EXPECT_TRUE((N.block<3, 3>(row + 3, 0).isIdentity()));
    EXPECT_TRUE((N.block<3, 1>(row + 3, 3).isApprox(ez.cross(kv.second->p_G_I_fej()))));
    // At the first estimate, not the moved value.
    EXPECT_FALSE((N.block<3, 1>(row + 3, 3).isApprox(ez.cross(kv.second->p_G_I()))));
    row += 6;
  }
  // Other variables contribute zero rows.
  const Eigen::MatrixXd Ne = GaugeAtFirstEstimates({&st->extrinsics(), &st->td()}, &st->imu());
  EXPECT_EQ(Ne.rows(), 7);
  EXPECT_TRUE(Ne.isZero());
}

TEST(Gauge, TransportMapsN0OntoN1AndIsIdentityWhenEqual) {
  auto st = MakeStateWithMovedClones();
  const std::vector<Variable*> vars = ImuAndClones(st.get());
  const Eigen::MatrixXd N0 = GaugeAtFirstEstimates(vars, &st->imu());
  for (Variable* v : vars) v->SaveFirstEstimate();
  const Eigen::MatrixXd N1 = GaugeAtFirstEstimates(vars, &st->imu());
  ASSERT_GT((N1 - N0).norm(), 0.1);
  const Eigen::MatrixXd T = GaugeTransport(N0, N1);
  EXPECT_LT((T * N0 - N1).norm(), 1e-12 * N1.norm());
  EXPECT_LT((GaugeTransport(N0, N0) - Eigen::MatrixXd::Identity(N0.rows(), N0.rows())).norm(),
            1e-12);
  EXPECT_THROW(GaugeTransport(N0, N1.topRows(10)), InputError);
  EXPECT_THROW(GaugeTransport(Eigen::MatrixXd::Zero(8, 4), Eigen::MatrixXd::Zero(8, 4)),
               InputError);
}

// An update that gains no information along the gauge at the old first estimates (H N0 = 0):
// after re-anchoring with keep_gauge, the information gained (relative to the prior carried
// along the same way) annihilates the NEW gauge; without it, it does not, i.e. the state
// would "know" something about global yaw at the new linearisation point.
TEST(Gauge, ReanchoringKeepsTheGainedInformationOffTheGauge) {
  Eigen::MatrixXd info_keep, info_plain, N1_keep, N1_plain;
  for (bool keep : {true, false}) {
    auto st = MakeStateWithMovedClones();
    const Eigen::MatrixXd P0 = st->covariance();
    const Eigen::MatrixXd N0 = FullGauge(st.get());
    // Random H over the whole state, projected onto the complement of N0.
    const Eigen::MatrixXd A = RandomSpd(st->dim(), 21, 1.0).topRows(12);
    const Eigen::MatrixXd H =
        A - A * N0 * (N0.transpose() * N0).ldlt().solve(N0.transpose());
    const Eigen::VectorXd r = Eigen::VectorXd::Zero(12);
    StateHelper::EkfUpdate(st.get(), st->estimated_variables(), H, r,
                           1e-2 * Eigen::MatrixXd::Identity(12, 12));
    const Eigen::MatrixXd P1 = st->covariance();
    // Sanity: the update itself gains nothing along N0.
    const Eigen::MatrixXd gained0 = P1.inverse() - P0.inverse();
    ASSERT_LT((gained0 * N0).norm(), 1e-8 * gained0.norm() * N0.norm());

    const Eigen::MatrixXd ex_before = st->Covariance(st->extrinsics());
    StateHelper::ReanchorFirstEstimates(st.get(), true, true, keep);
    // First estimates now at the values.
    EXPECT_TRUE(st->imu().fej().p_G_I.isApprox(st->imu().value().p_G_I));
    for (const auto& kv : st->clones()) {
      EXPECT_TRUE(kv.second->p_G_I_fej().isApprox(kv.second->p_G_I()));
    }
    // Variables outside the gauge keep their covariance.
    EXPECT_TRUE(st->Covariance(st->extrinsics()).isApprox(ex_before, 1e-12));
    const Eigen::MatrixXd N1 = FullGauge(st.get());
    // The prior transported the same way as the posterior.
    const std::vector<Variable*> vars = ImuAndClones(st.get());
    Eigen::MatrixXd T = Eigen::MatrixXd::Identity(st->dim(), st->dim());
    if (keep) T = GaugeTransport(N0, N1);
    const Eigen::MatrixXd gained = st->covariance().inverse() - (T * P0 * T.transpose()).inverse();
    (keep ? info_keep : info_plain) = gained;
    (keep ? N1_keep : N1_plain) = N1;
  }
  EXPECT_LT((info_keep * N1_keep).norm(), 1e-7 * info_keep.norm() * N1_keep.norm());
  EXPECT_GT((info_plain * N1_plain).norm(), 1e-3 * info_plain.norm() * N1_plain.norm());
}

}  // namespace
}  // namespace tdvio
