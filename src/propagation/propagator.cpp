#include "propagation/propagator.h"

#include <cmath>
#include <sstream>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "core/option_check.h"
#include "state/state_helper.h"

namespace tdvio {

namespace {

// F X for the per-step transition F of PropagateImuStep, using its block structure
// (identity diagonal; theta row: bg; p row: theta, v = dt I, bg, ba; v row: theta, bg, ba;
// docs/math/propagation.md): 9 3x3-by-3x15 products instead of a dense 15x15 product.
Matrix15d LeftMultiplyStepPhi(const Matrix15d& F, const Matrix15d& X) {
  constexpr int kT = ImuState::kTheta, kP = ImuState::kP, kV = ImuState::kV;
  constexpr int kG = ImuState::kBg, kA = ImuState::kBa;
  Matrix15d Y = X;
  const auto Xt = X.middleRows<3>(kT);
  const auto Xv = X.middleRows<3>(kV);
  const auto Xg = X.middleRows<3>(kG);
  const auto Xa = X.middleRows<3>(kA);
  Y.middleRows<3>(kT).noalias() += F.block<3, 3>(kT, kG) * Xg;
  Y.middleRows<3>(kP) += F(kP, kV) * Xv;
  Y.middleRows<3>(kP).noalias() += F.block<3, 3>(kP, kT) * Xt;
  Y.middleRows<3>(kP).noalias() += F.block<3, 3>(kP, kG) * Xg;
  Y.middleRows<3>(kP).noalias() += F.block<3, 3>(kP, kA) * Xa;
  Y.middleRows<3>(kV).noalias() += F.block<3, 3>(kV, kT) * Xt;
  Y.middleRows<3>(kV).noalias() += F.block<3, 3>(kV, kG) * Xg;
  Y.middleRows<3>(kV).noalias() += F.block<3, 3>(kV, kA) * Xa;
  return Y;
}

}  // namespace

std::string PropagatorOptions::validate() const { return CheckOptions(*this); }

Propagator::Propagator(const PropagatorOptions& options, const ImuNoise& noise)
    : options_(options), noise_(noise) {
  const std::string why = options_.validate();
  if (!why.empty()) throw InputError("PropagatorOptions: " + why);
  // The white-noise densities times imu_noise_scale (not the bias random walks).
  noise_.gyro_noise_density *= options_.imu_noise_scale;
  noise_.accel_noise_density *= options_.imu_noise_scale;
}

PropagationResult Propagator::PredictValue(const ImuBuffer& buffer, const ImuStateValue& x0,
                                           int64_t t0_ns, int64_t t1_ns, ImuStateValue* x1,
                                           Matrix15d* Phi, Matrix15d* Qd) const {
  PropagationResult res;
  res.t_ns = t0_ns;
  if (t1_ns < t0_ns) {
    std::ostringstream os;
    os << "target t=" << t1_ns << " ns is before the state time " << t0_ns << " ns";
    res.message = os.str();
    return res;
  }
  if (!buffer.Covers(t0_ns) || !buffer.Covers(t1_ns)) {
    std::ostringstream os;
    os << "IMU buffer ";
    if (buffer.empty()) {
      os << "is empty";
    } else {
      os << "[" << buffer.oldest_t_ns() << ", " << buffer.newest_t_ns() << "] ns";
    }
    os << " does not cover [" << t0_ns << ", " << t1_ns << "] ns";
    res.message = os.str();
    return res;
  }
  Matrix15d Phi_total = Matrix15d::Identity();
  Matrix15d Q_total = Matrix15d::Zero();
  ImuStateValue x = x0;
  const ImuSample end = buffer.Interpolate(t1_ns);
  if (t1_ns > t0_ns) {
    const std::vector<ImuSample> s = buffer.Between(t0_ns, t1_ns);
    const Eigen::Vector3d g = gravity_G();
    const bool need_cov = (Phi != nullptr || Qd != nullptr);
    for (size_t i = 0; i + 1 < s.size(); ++i) {
      const double dt = DtSeconds(s[i + 1].t_ns, s[i].t_ns);
      if (dt <= 0) continue;
      if (dt > options_.max_imu_gap_s) ++res.gaps;
      res.max_step_s = std::max(res.max_step_s, dt);
      ImuStateValue xn;
      if (need_cov) {
        Matrix15d F, Q;
        PropagateImuStep(x, s[i], s[i + 1], noise_, g, &xn, &F, &Q);
        Phi_total = LeftMultiplyStepPhi(F, Phi_total);
        // F Q F^T = F (F Q)^T for a symmetric Q.
        const Matrix15d FQ = LeftMultiplyStepPhi(F, Q_total);
        Q_total = LeftMultiplyStepPhi(F, FQ.transpose()) + Q;
      } else {
        PropagateImuStep(x, s[i], s[i + 1], noise_, g, &xn);
      }
      x = xn;
      ++res.steps;
    }
  }
  if (!x.q_G_I.coeffs().allFinite() || !x.p_G_I.allFinite() || !x.v_G_I.allFinite() ||
      !Phi_total.allFinite() || !Q_total.allFinite()) {
    res.message = "propagation produced a non-finite state";
    return res;
  }
  if (res.gaps > 0) {
    std::ostringstream os;
    os << res.gaps << " IMU gap(s) over " << options_.max_imu_gap_s << " s (longest "
       << res.max_step_s << " s) in [" << t0_ns << ", " << t1_ns << "] ns";
    res.message = os.str();
  }
  res.ok = true;
  res.t_ns = t1_ns;
  res.w_I_rad_s = end.w_I_rad_s - x.bg_rad_s;
  res.a_I_mps2 = end.a_I_mps2 - x.ba_mps2;
  *x1 = x;
  if (Phi != nullptr) *Phi = Phi_total;
  if (Qd != nullptr) *Qd = Q_total;
  return res;
}

PropagationResult Propagator::ShiftValue(const ImuBuffer& buffer, const ImuStateValue& x0,
                                          int64_t t0_ns, int64_t t1_ns, ImuStateValue* x1,
                                          Matrix15d* Phi) const {
  if (t1_ns >= t0_ns) return PredictValue(buffer, x0, t0_ns, t1_ns, x1, Phi);
  PropagationResult res;
  res.t_ns = t0_ns;
  if (!buffer.Covers(t0_ns) || !buffer.Covers(t1_ns)) {
    res.message = "IMU buffer does not cover the shift from " + std::to_string(t0_ns) +
                  " to " + std::to_string(t1_ns) + " ns";
    return res;
  }
  // Backward: the forward step formulas with the samples swapped (dt < 0), last first.
  const std::vector<ImuSample> s = buffer.Between(t1_ns, t0_ns);
  const Eigen::Vector3d g = gravity_G();
  Matrix15d Phi_total = Matrix15d::Identity();
  ImuStateValue x = x0;
  for (size_t i = s.size() - 1; i > 0; --i) {
    if (s[i].t_ns <= s[i - 1].t_ns) continue;
    ImuStateValue xn;
    if (Phi != nullptr) {
      Matrix15d F;
      PropagateImuStep(x, s[i], s[i - 1], noise_, g, &xn, &F);
      Phi_total = LeftMultiplyStepPhi(F, Phi_total);
    } else {
      PropagateImuStep(x, s[i], s[i - 1], noise_, g, &xn);
    }
    x = xn;
    ++res.steps;
  }
  if (!x.q_G_I.coeffs().allFinite() || !x.p_G_I.allFinite() || !x.v_G_I.allFinite() ||
      !Phi_total.allFinite()) {
    res.message = "backward prediction produced a non-finite state";
    return res;
  }
  const ImuSample end = buffer.Interpolate(t1_ns);
  res.ok = true;
  res.t_ns = t1_ns;
  res.w_I_rad_s = end.w_I_rad_s - x.bg_rad_s;
  res.a_I_mps2 = end.a_I_mps2 - x.ba_mps2;
  *x1 = x;
  if (Phi != nullptr) *Phi = Phi_total;
  return res;
}

PropagationResult Propagator::Propagate(const ImuBuffer& buffer, int64_t t_ns,
                                        State* state) const {
  ImuStateValue x1;
  Matrix15d Phi, Qd;
  const int64_t t0 = state->t_ns();
  PropagationResult res = PredictValue(buffer, state->imu().value(), t0, t_ns, &x1, &Phi, &Qd);
  if (!res.ok) return res;
  if (state->imu().estimated()) {
    if (options_.use_fej) {
      ApplyFirstEstimates(state->imu().fej(), x1, DtSeconds(t_ns, t0), gravity_G(), &Phi,
                          options_.oc_phi);
    }
    StateHelper::Propagate(state, {&state->imu()}, Phi, Qd, t_ns);
  }
  if (options_.td_model == TdModel::kRandomWalk && state->td().estimated() && t_ns > t0) {
    const double q = options_.td_random_walk_sigma * options_.td_random_walk_sigma *
                     DtSeconds(t_ns, t0);
    StateHelper::Propagate(state, {&state->td()}, Eigen::MatrixXd::Identity(1, 1),
                           Eigen::MatrixXd::Constant(1, 1, q), t_ns);
  }
  state->imu().set_value(x1);
  if (options_.use_fej) state->imu().SaveFirstEstimate();
  if (!state->imu().estimated()) {
    // Keep the state's clock consistent even without a covariance.
    StateHelper::Propagate(state, {}, Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 0), t_ns);
  }
  return res;
}

}  // namespace tdvio
