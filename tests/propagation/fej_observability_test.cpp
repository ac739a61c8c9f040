// First-estimate Jacobians in propagation (PropagatorOptions::use_fej): on a short simulated
// MSCKF VIO window (seeded qs-vio scene; propagate to t_cam + td_hat, augment a clone,
// update with ended tracks, marginalise beyond the window), the 4-dof gauge (global
// translation + yaw about g, from the first estimates at the start) stays in the null space
// of the stacked observability matrix O = [H_k T_k] (T_k maps the initial error to the
// error at frame k through every Phi, augmentation and marginalisation) with FEJ, and
// leaves it without. The same holds with the observability-constrained update Jacobians
// (msckf jacobians: oc, linearised at the current clones and projected onto the
// first-estimate gauge's complement), and fails with plain current-estimate ones; and with
// either FEJ Phi (full blocks, or the observability-constrained Phi: PropagatorOptions::
// oc_phi). Also: ApplyFirstEstimates at x0_fej = x0 is the composed Phi, and
// the Propagator applies exactly that Phi.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <Eigen/SVD>
#include <gtest/gtest.h>

#include "tdvio/core/time.h"
#include "math/so3.h"
#include "propagation/imu_buffer.h"
#include "propagation/propagator.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"
#include "state/state_helper.h"
#include "update/msckf_updater.h"
#include "update/nullspace.h"

namespace tdvio {
namespace {

const GroundTruthSample& TruthAtOrBefore(const std::vector<GroundTruthSample>& gt, int64_t t_ns) {
  auto it = std::upper_bound(gt.begin(), gt.end(), t_ns,
                             [](int64_t t, const GroundTruthSample& s) { return t < s.t_ns; });
  return it == gt.begin() ? *it : *(it - 1);
}

// Gauge directions of the IMU error [dθ, dp, dv, bg, ba] at x: 3 translations, yaw about z.
Eigen::Matrix<double, 15, 4> ImuGauge(const ImuStateValue& x) {
  Eigen::Matrix<double, 15, 4> N = Eigen::Matrix<double, 15, 4>::Zero();
  const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
  N.block<3, 3>(ImuState::kP, 0).setIdentity();
  N.block<3, 1>(ImuState::kTheta, 3) = ez;
  N.block<3, 1>(ImuState::kP, 3) = ez.cross(x.p_G_I);
  N.block<3, 1>(ImuState::kV, 3) = ez.cross(x.v_G_I);
  return N;
}

// The same over the whole state, at the first estimates (extrinsics and td: zero).
Eigen::MatrixXd StateGauge(const State& st) {
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(st.dim(), 4);
  N.middleRows<15>(st.imu().id()) = ImuGauge(st.imu().fej());
  for (const auto& kv : st.clones()) {
    const PoseVariable& c = *kv.second;
    N.block<3, 3>(c.id() + 3, 0).setIdentity();
    N.block<3, 1>(c.id(), 3) = Eigen::Vector3d::UnitZ();
    N.block<3, 1>(c.id() + 3, 3) = Eigen::Vector3d::UnitZ().cross(c.p_G_I_fej());
  }
  return N;
}

struct Observability {
  double o_null = 0.0;       ///< |O N0| / (|O| |N0|) of the stacked O
  double worst_block = 0.0;  ///< the same, worst over single features
  double gauge_drift = 0.0;  ///< max |T_k N0 - N(fej_k)| / |N(fej_k)|
  double max_prop_diff = 0.0;  ///< Propagator covariance vs Phi P Phi^T + Q with our Phi
  int rows = 0, updates = 0, frames = 0;
};

Observability RunWindow(bool propagation_fej, MsckfJacobians jacobians = MsckfJacobians::kFej,
                        bool oc_phi = true) {
  const sim::SimulatedRun run = sim::Simulate(sim::ScenarioConfig("qs-vio"), 7);
  const Dataset& ds = run.dataset;
  const sim::SimTruth& truth = run.truth;
  ImuBuffer buffer;
  for (const ImuSample& s : ds.imu) buffer.Add(s);
  PropagatorOptions popt;
  popt.use_fej = propagation_fej;
  popt.oc_phi = oc_phi;
  const Propagator prop(popt, truth.noise);

  // Start from a perturbed truth at the first frame so that the updates move the estimate
  // away from the first estimates.
  const int64_t t_start = ds.frames.front().t_ns;
  const GroundTruthSample& g0 = TruthAtOrBefore(ds.groundtruth, t_start + SecondsToNs(truth.calib.td_s));
  ImuStateValue x0;
  x0.q_G_I = Eigen::Quaterniond(so3::Exp(Eigen::Vector3d(0.01, -0.01, 0.02)) *
                                g0.q_G_I.normalized().toRotationMatrix());
  x0.p_G_I = g0.p_G_I + Eigen::Vector3d(0.05, -0.03, 0.02);
  x0.v_G_I = g0.v_G_I + Eigen::Vector3d(0.05, 0.05, -0.03);
  x0.bg_rad_s = g0.bg_rad_s;
  x0.ba_mps2 = g0.ba_mps2;
  State st(x0, truth.calib.q_C_I, truth.calib.p_C_I, truth.calib.td_s + 0.002, g0.t_ns);
  Eigen::Matrix<double, 15, 1> sig;
  sig << Eigen::Vector3d::Constant(0.02), Eigen::Vector3d::Constant(0.1),
      Eigen::Vector3d::Constant(0.1), Eigen::Vector3d::Constant(2e-3), Eigen::Vector3d::Constant(0.05);
  StateHelper::AddToCovariance(&st, &st.imu(), sig.array().square().matrix().asDiagonal());
  StateHelper::AddToCovariance(&st, &st.extrinsics(), Eigen::MatrixXd::Identity(6, 6) * 1e-4);
  StateHelper::AddToCovariance(&st, &st.td(), Eigen::MatrixXd::Constant(1, 1, 1e-5));

  MsckfOptions mo;
  mo.pixel_sigma_px = truth.pixel_noise_px;
  mo.jacobians = jacobians;
  mo.check_covariance_pd = true;  // the tolerant full test, after every augmentation
  MsckfUpdater updater(mo, truth.calib.intrinsics);
  MsckfTrackCollector tracks(6);

  const Eigen::MatrixXd N0 = StateGauge(st);
  Eigen::MatrixXd T = Eigen::MatrixXd::Identity(st.dim(), st.dim());
  Eigen::MatrixXd O(0, st.dim());
  Observability out;
  for (const CameraFrame& frame : ds.frames) {
    if (frame.t_ns > t_start + SecondsToNs(3.0)) break;
    const int64_t t_imu = frame.t_ns + SecondsToNs(st.td().td_s());
    if (t_imu <= st.t_ns() || !buffer.Covers(t_imu)) continue;
    // The Phi the propagator must use, and the covariance it must produce.
    ImuStateValue x1;
    Matrix15d Phi, Qd;
    EXPECT_TRUE(prop.PredictValue(buffer, st.imu().value(), st.t_ns(), t_imu, &x1, &Phi, &Qd).ok);
    if (propagation_fej) {
      ApplyFirstEstimates(st.imu().fej(), x1, DtSeconds(t_imu, st.t_ns()), prop.gravity_G(), &Phi,
                          oc_phi);
    }
    const int n = st.dim(), i0 = st.imu().id();
    Eigen::MatrixXd Phi_full = Eigen::MatrixXd::Identity(n, n);
    Phi_full.block<15, 15>(i0, i0) = Phi;
    Eigen::MatrixXd P_ref = Phi_full * st.covariance() * Phi_full.transpose();
    P_ref.block<15, 15>(i0, i0) += Qd;
    const PropagationResult pr = prop.Propagate(buffer, t_imu, &st);
    EXPECT_TRUE(pr.ok) << pr.message;
    if (!pr.ok) break;
    out.max_prop_diff = std::max(out.max_prop_diff, (st.covariance() - P_ref).norm() / P_ref.norm());
    T = Phi_full * T;

    // Augmentation: the new rows are J T.
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, n);
    J.block<6, 6>(0, i0).setIdentity();
    J.col(st.td().id()) = StateHelper::CloneTdJacobian(st.imu().value(), pr.w_I_rad_s);
    StateHelper::AugmentClone(&st, frame.t_ns, pr.w_I_rad_s);
    Eigen::MatrixXd Ta(n + 6, T.cols());
    Ta << T, J * T;
    T = Ta;
    ++out.frames;

    const Eigen::MatrixXd N_fej = StateGauge(st);
    out.gauge_drift = std::max(out.gauge_drift, (T * N0 - N_fej).norm() / N_fej.norm());

    const std::vector<MsckfTrack> ended = tracks.AddFrame(frame.t_ns, frame.features);
    for (const MsckfTrack& tr : ended) {
      MsckfFeatureSystem sys;
      if (updater.Linearize(st, tr, &sys) != MsckfTrackStatus::kUsed) continue;
      NullspaceProjectInPlace(&sys.H_f, &sys.H_x, &sys.r);
      Eigen::MatrixXd H = Eigen::MatrixXd::Zero(sys.H_x.rows(), st.dim());
      int col = 0;
      for (int64_t key : sys.clone_keys) {
        H.middleCols<6>(st.clone(key)->id()) = sys.H_x.middleCols<6>(col);
        col += 6;
      }
      if (sys.with_extrinsics) H.middleCols<6>(st.extrinsics().id()) = sys.H_x.middleCols<6>(col);
      const Eigen::MatrixXd OH = H * T;
      out.worst_block = std::max(out.worst_block, (OH * N0).norm() / (OH.norm() * N0.norm()));
      Eigen::MatrixXd On(O.rows() + OH.rows(), O.cols());
      On << O, OH;
      O = On;
    }
    if (!ended.empty()) {
      const MsckfUpdateResult res = updater.Update(&st, ended);  // throws on a covariance failure
      if (res.updated) ++out.updates;
    }
    while (st.clones().size() > 6) {
      const int64_t oldest = st.clones().begin()->first;
      const int id = st.clone(oldest)->id();
      StateHelper::Marginalize(&st, st.clone(oldest));
      tracks.RemoveFrame(oldest);
      Eigen::MatrixXd Tm(T.rows() - 6, T.cols());
      Tm << T.topRows(id), T.bottomRows(T.rows() - id - 6);
      T = Tm;
    }
  }
  out.rows = static_cast<int>(O.rows());
  out.o_null = O.rows() > 0 ? (O * N0).norm() / (O.norm() * N0.norm()) : 0.0;
  return out;
}

TEST(FirstEstimateJacobians, KeepGaugeInTheNullSpaceOfTheStackedObservabilityMatrix) {
  const Observability fej_full = RunWindow(true, MsckfJacobians::kFej, false);
  EXPECT_LT(fej_full.o_null, 1e-9);
  EXPECT_LT(fej_full.gauge_drift, 1e-9);
  EXPECT_LT(fej_full.max_prop_diff, 1e-12);
  const Observability fej = RunWindow(true);
  const Observability std_ekf = RunWindow(false);
  std::printf("FEJ: |O N0|/(|O||N0|) = %.3g (worst feature %.3g), gauge drift %.3g, %d rows, "
              "%d updates, %d frames\nno FEJ: %.3g (worst feature %.3g), gauge drift %.3g, %d rows\n",
              fej.o_null, fej.worst_block, fej.gauge_drift, fej.rows, fej.updates, fej.frames,
              std_ekf.o_null, std_ekf.worst_block, std_ekf.gauge_drift, std_ekf.rows);
  ASSERT_GT(fej.updates, 10);
  ASSERT_GT(fej.rows, 100);
  EXPECT_LT(fej.max_prop_diff, 1e-12);
  EXPECT_LT(std_ekf.max_prop_diff, 1e-12);
  EXPECT_LT(fej.o_null, 1e-9);
  EXPECT_LT(fej.worst_block, 1e-9);
  EXPECT_LT(fej.gauge_drift, 1e-9);
  // Without FEJ in the propagation the updates' corrections enter Phi: the gauge leaks.
  EXPECT_GT(std_ekf.o_null, 1e-6);
  EXPECT_GT(std_ekf.gauge_drift, 1e-4);
}

// msckf jacobians: oc. The update Jacobians are taken at the current clones (they move
// away from their first estimates with every update here: no warm-up refresh), then made
// to annihilate the first-estimate gauge; with the FEJ Phi chain the stacked O keeps the
// 4-dof gauge in its null space. Plain current-estimate Jacobians do not.
TEST(FirstEstimateJacobians, ObservabilityConstrainedUpdateKeepsGaugeInTheNullSpace) {
  const Observability oc = RunWindow(true, MsckfJacobians::kOc);
  const Observability cur = RunWindow(true, MsckfJacobians::kCurrent);
  std::printf("OC: |O N0|/(|O||N0|) = %.3g (worst feature %.3g), %d rows, %d updates\n"
              "current: %.3g (worst feature %.3g), %d rows\n",
              oc.o_null, oc.worst_block, oc.rows, oc.updates, cur.o_null, cur.worst_block,
              cur.rows);
  ASSERT_GT(oc.updates, 10);
  ASSERT_GT(oc.rows, 100);
  EXPECT_LT(oc.o_null, 1e-9);
  EXPECT_LT(oc.worst_block, 1e-9);
  EXPECT_LT(oc.gauge_drift, 1e-9);
  EXPECT_GT(cur.o_null, 1e-6);
  EXPECT_GT(cur.worst_block, 1e-5);
}

TEST(FirstEstimateJacobians, AtTheCurrentEstimateTheyAreTheComposedPhi) {
  const sim::SimulatedRun run = sim::Simulate(sim::ScenarioConfig("qs-vio"), 3);
  ImuBuffer buffer;
  for (const ImuSample& s : run.dataset.imu) buffer.Add(s);
  const Propagator prop(PropagatorOptions(), run.truth.noise);
  const GroundTruthSample& g = run.dataset.groundtruth[run.dataset.groundtruth.size() / 3];
  ImuStateValue x0;
  x0.q_G_I = g.q_G_I.normalized();
  x0.p_G_I = g.p_G_I;
  x0.v_G_I = g.v_G_I;
  for (double T_s : {0.0013, 0.05, 0.4}) {
    ImuStateValue x1;
    Matrix15d Phi;
    ASSERT_TRUE(prop.PredictValue(buffer, x0, g.t_ns, g.t_ns + SecondsToNs(T_s), &x1, &Phi).ok);
    Matrix15d Phi_fej = Phi;
    ApplyFirstEstimates(x0, x1, T_s, prop.gravity_G(), &Phi_fej);
    EXPECT_LT((Phi_fej - Phi).norm() / Phi.norm(), 1e-12) << T_s;
    // And Phi maps the gauge at x0 onto the gauge at x1.
    EXPECT_LT((Phi * ImuGauge(x0) - ImuGauge(x1)).norm() / ImuGauge(x1).norm(), 1e-12) << T_s;
    // A first estimate away from x0: only FEJ Phi maps its gauge onto x1's.
    ImuStateValue xf = x0;
    xf.p_G_I += Eigen::Vector3d(0.1, -0.2, 0.05);
    xf.v_G_I += Eigen::Vector3d(0.03, 0.02, -0.01);
    Matrix15d Phi_f = Phi;
    ApplyFirstEstimates(xf, x1, T_s, prop.gravity_G(), &Phi_f);
    EXPECT_LT((Phi_f * ImuGauge(xf) - ImuGauge(x1)).norm() / ImuGauge(x1).norm(), 1e-12) << T_s;
    EXPECT_GT((Phi * ImuGauge(xf) - ImuGauge(x1)).norm() / ImuGauge(x1).norm(), 1e-3) << T_s;
    // The observability-constrained Phi: the same gauge map, translations still exact, and
    // the smallest change of the current Phi that does it (smaller than replacing the yaw
    // columns of the theta blocks, another admissible change).
    Matrix15d Phi_oc = Phi;
    ApplyFirstEstimates(xf, x1, T_s, prop.gravity_G(), &Phi_oc, true);
    const Eigen::Matrix<double, 15, 4> N_f = ImuGauge(xf), N_1 = ImuGauge(x1);
    EXPECT_LT((Phi_oc * N_f - N_1).norm() / N_1.norm(), 1e-12) << T_s;
    const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d dp = x1.p_G_I - xf.p_G_I - xf.v_G_I * T_s - 0.5 * prop.gravity_G() * T_s * T_s;
    const Eigen::Vector3d dv = x1.v_G_I - xf.v_G_I - prop.gravity_G() * T_s;
    Matrix15d Phi_y = Phi;
    Phi_y.block<3, 1>(ImuState::kP, ImuState::kTheta + 2) = ez.cross(dp);
    Phi_y.block<3, 1>(ImuState::kV, ImuState::kTheta + 2) = ez.cross(dv);
    EXPECT_LT((Phi_y * N_f - N_1).norm() / N_1.norm(), 1e-12) << T_s;
    EXPECT_GT((Phi_oc - Phi).norm(), 1e-4 * T_s) << T_s;
    EXPECT_LT((Phi_oc - Phi).norm(), (Phi_y - Phi).norm()) << T_s;
    // Rank one: the change leaves every direction orthogonal to the gauge's yaw (without
    // its position part) untouched, e.g. all position columns.
    EXPECT_EQ((Phi_oc - Phi).middleCols<3>(ImuState::kP).norm(), 0.0) << T_s;
    Eigen::JacobiSVD<Matrix15d> svd(Phi_oc - Phi);
    EXPECT_LT(svd.singularValues()(1), 1e-12 * svd.singularValues()(0)) << T_s;
  }
}

}  // namespace
}  // namespace tdvio
