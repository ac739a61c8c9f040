#include "propagation/imu_integrator.h"

#include "tdvio/core/time.h"
#include "math/so3.h"
#include "state/gauge.h"

namespace tdvio {

namespace {

// d/dt q = 1/2 q (x) [0, w] (Hamilton, body rate), as a 4-vector (w, x, y, z).
Eigen::Vector4d QDot(const Eigen::Vector4d& q, const Eigen::Vector3d& w) {
  const Eigen::Quaterniond qq(q(0), q(1), q(2), q(3));
  const Eigen::Quaterniond d = qq * Eigen::Quaterniond(0.0, w.x(), w.y(), w.z());
  return 0.5 * Eigen::Vector4d(d.w(), d.x(), d.y(), d.z());
}

}  // namespace

Eigen::Quaterniond IntegrateRotation(const Eigen::Vector3d& w0, const Eigen::Vector3d& w1,
                                     double dt_s) {
  // RK4 of eq. 14 with w(t) linear between w0 and w1.
  const Eigen::Vector3d wm = 0.5 * (w0 + w1);
  const Eigen::Vector4d q0(1.0, 0.0, 0.0, 0.0);
  const Eigen::Vector4d k1 = QDot(q0, w0);
  const Eigen::Vector4d k2 = QDot(q0 + 0.5 * dt_s * k1, wm);
  const Eigen::Vector4d k3 = QDot(q0 + 0.5 * dt_s * k2, wm);
  const Eigen::Vector4d k4 = QDot(q0 + dt_s * k3, w1);
  const Eigen::Vector4d q = q0 + dt_s / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  return Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized();
}

void ApplyFirstEstimates(const ImuStateValue& x0_fej, const ImuStateValue& x1, double T_s,
                         const Eigen::Vector3d& g_G, Matrix15d* Phi, bool observability_constrained) {
  using so3::Skew;
  if (observability_constrained) {
    // Hesch et al.'s minimal (Frobenius) change of the current-estimate Phi with
    // Phi* N(x0_fej) = N(x1) (docs/math/msckf.md, "Observability-constrained propagation"):
    // the translation columns of N are mapped exactly already (Phi_pp = I, nothing else
    // depends on p), so the correction is the yaw column's mismatch u = Phi n0 - n1 times
    // the yaw row of N0's pseudo-inverse, n0_perp^T / |n0_perp|^2 (n0 without its
    // position part, which the translations span).
    const Eigen::Matrix<double, 15, 1> n0 = ImuGaugeRows(x0_fej.p_G_I, x0_fej.v_G_I).col(3);
    const Eigen::Matrix<double, 15, 1> n1 = ImuGaugeRows(x1.p_G_I, x1.v_G_I).col(3);
    Eigen::Matrix<double, 15, 1> n0_perp = n0;
    n0_perp.segment<3>(ImuState::kP).setZero();
    const Eigen::Matrix<double, 15, 1> u = (*Phi) * n0 - n1;
    *Phi -= u * n0_perp.transpose() / n0_perp.squaredNorm();
    return;
  }
  const Eigen::Vector3d dp = x1.p_G_I - x0_fej.p_G_I - x0_fej.v_G_I * T_s - 0.5 * g_G * T_s * T_s;
  const Eigen::Vector3d dv = x1.v_G_I - x0_fej.v_G_I - g_G * T_s;
  Phi->block<3, 3>(ImuState::kP, ImuState::kTheta) = -Skew(dp);
  Phi->block<3, 3>(ImuState::kV, ImuState::kTheta) = -Skew(dv);
}

void PropagateImuStep(const ImuStateValue& x0, const ImuSample& s0, const ImuSample& s1,
                      const ImuNoise& noise, const Eigen::Vector3d& g_G, ImuStateValue* x1,
                      Matrix15d* Phi, Matrix15d* Qd) {
  using so3::Skew;
  const double dt = DtSeconds(s1.t_ns, s0.t_ns);
  const double h = 0.5 * dt;
  const Eigen::Vector3d w0 = s0.w_I_rad_s - x0.bg_rad_s;
  const Eigen::Vector3d w1 = s1.w_I_rad_s - x0.bg_rad_s;
  const Eigen::Vector3d wm = 0.5 * (w0 + w1);
  const Eigen::Vector3d a0 = s0.a_I_mps2 - x0.ba_mps2;
  const Eigen::Vector3d a1 = s1.a_I_mps2 - x0.ba_mps2;
  const Eigen::Vector3d am = 0.5 * (a0 + a1);

  // Orientation (eq. 14) at the middle and the end of the step.
  const Eigen::Quaterniond dq_m = IntegrateRotation(w0, wm, h);
  const Eigen::Quaterniond dq_1 = (dq_m * IntegrateRotation(wm, w1, h)).normalized();
  const Eigen::Matrix3d A0 = x0.q_G_I.toRotationMatrix();
  const Eigen::Matrix3d Am = A0 * dq_m.toRotationMatrix();
  const Eigen::Matrix3d A1 = A0 * dq_1.toRotationMatrix();

  // Specific force in G at 0, dt/2, dt; eq. 17-18 (rotated to G) by Simpson's rule
  // (exact for the cubic integrand (dt - tau) f(tau) of y).
  const Eigen::Vector3d f0 = A0 * a0, fm = Am * am, f1 = A1 * a1;
  const Eigen::Vector3d s = dt / 6.0 * (f0 + 4.0 * fm + f1);
  const Eigen::Vector3d y = dt * dt / 6.0 * (f0 + 2.0 * fm);

  ImuStateValue out = x0;
  out.q_G_I = (x0.q_G_I * dq_1).normalized();
  out.v_G_I = x0.v_G_I + s + g_G * dt;                                 // eq. 15
  out.p_G_I = x0.p_G_I + x0.v_G_I * dt + y + 0.5 * g_G * dt * dt;      // eq. 16
  *x1 = out;

  if (Phi == nullptr && Qd == nullptr) return;

  // Error-state transition (docs/math/propagation.md), G-frame orientation error.
  const Eigen::Matrix3d I3 = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d J1 = dt / 6.0 * (A0 + 4.0 * Am + A1);          // int_0^dt A
  const Eigen::Matrix3d Bm = dt / 24.0 * (5.0 * A0 + 8.0 * Am - A1);   // int_0^{dt/2} A
  Matrix15d F = Matrix15d::Identity();
  F.block<3, 3>(ImuState::kTheta, ImuState::kBg) = -J1;
  F.block<3, 3>(ImuState::kV, ImuState::kTheta) = -Skew(s);
  F.block<3, 3>(ImuState::kV, ImuState::kBg) = dt / 6.0 * (4.0 * Skew(fm) * Bm + Skew(f1) * J1);
  F.block<3, 3>(ImuState::kV, ImuState::kBa) = -J1;
  F.block<3, 3>(ImuState::kP, ImuState::kTheta) = -Skew(y);
  F.block<3, 3>(ImuState::kP, ImuState::kV) = dt * I3;
  F.block<3, 3>(ImuState::kP, ImuState::kBg) = dt * dt / 3.0 * Skew(fm) * Bm;
  F.block<3, 3>(ImuState::kP, ImuState::kBa) = -dt * dt / 6.0 * (A0 + 2.0 * Am);
  if (Phi != nullptr) *Phi = F;

  if (Qd != nullptr) {
    // Noise [n_g, n_a, n_wg, n_wa] enters as G(tau) (G_theta = -A, G_v = -A, G_b = I);
    // trapezoid over the step: Qd ~= dt/2 (Phi G0 Qc G0^T Phi^T + G1 Qc G1^T). Qc is
    // isotropic per block and A A^T = I, so G Qc G^T = D = diag(qg, 0, qa, qwg, qwa) (x I3)
    // at both ends and Qd = dt/2 (F D F^T + D), evaluated block by block over the nonzero
    // blocks of F (docs/math/propagation.md, "Discrete noise").
    const double qg = noise.gyro_noise_density * noise.gyro_noise_density;
    const double qa = noise.accel_noise_density * noise.accel_noise_density;
    const double qwg = noise.gyro_random_walk * noise.gyro_random_walk;
    const double qwa = noise.accel_random_walk * noise.accel_random_walk;
    const Matrix15d& Fc = F;
    const Eigen::Matrix3d Tg = Fc.block<3, 3>(ImuState::kTheta, ImuState::kBg);  // -J1
    const Eigen::Matrix3d Pth = Fc.block<3, 3>(ImuState::kP, ImuState::kTheta);
    const Eigen::Matrix3d Pg = Fc.block<3, 3>(ImuState::kP, ImuState::kBg);
    const Eigen::Matrix3d Pa = Fc.block<3, 3>(ImuState::kP, ImuState::kBa);
    const Eigen::Matrix3d Vth = Fc.block<3, 3>(ImuState::kV, ImuState::kTheta);
    const Eigen::Matrix3d Vg = Fc.block<3, 3>(ImuState::kV, ImuState::kBg);
    const Eigen::Matrix3d Va = Fc.block<3, 3>(ImuState::kV, ImuState::kBa);
    const double c = 0.5 * dt;
    Matrix15d& Q = *Qd;
    Q.setZero();
    auto set = [&Q](int r, int col, const Eigen::Matrix3d& B) {
      Q.block<3, 3>(r, col) = B;
      if (r != col) Q.block<3, 3>(col, r) = B.transpose();
    };
    constexpr int kT = ImuState::kTheta, kP = ImuState::kP, kV = ImuState::kV;
    constexpr int kG = ImuState::kBg, kA = ImuState::kBa;
    // (F D F^T)_XY = sum_c F_Xc D_c F_Yc^T; + D on the diagonal blocks.
    set(kT, kT, c * ((2.0 * qg) * I3 + qwg * Tg * Tg.transpose()));
    set(kT, kP, c * (qg * Pth.transpose() + qwg * Tg * Pg.transpose()));
    set(kT, kV, c * (qg * Vth.transpose() + qwg * Tg * Vg.transpose()));
    set(kT, kG, (c * qwg) * Tg);
    set(kP, kP, c * (qg * Pth * Pth.transpose() + (qa * dt * dt) * I3 + qwg * Pg * Pg.transpose() +
                     qwa * Pa * Pa.transpose()));
    set(kP, kV, c * (qg * Pth * Vth.transpose() + (qa * dt) * I3 + qwg * Pg * Vg.transpose() +
                     qwa * Pa * Va.transpose()));
    set(kP, kG, (c * qwg) * Pg);
    set(kP, kA, (c * qwa) * Pa);
    set(kV, kV, c * (qg * Vth * Vth.transpose() + (2.0 * qa) * I3 + qwg * Vg * Vg.transpose() +
                     qwa * Va * Va.transpose()));
    set(kV, kG, (c * qwg) * Vg);
    set(kV, kA, (c * qwa) * Va);
    set(kG, kG, (2.0 * c * qwg) * I3);
    set(kA, kA, (2.0 * c * qwa) * I3);
    // Symmetrise the diagonal blocks exactly (the off-diagonal ones are mirrored above).
    for (int b = 0; b < 15; b += 3) {
      const Eigen::Matrix3d B = Q.block<3, 3>(b, b);
      Q.block<3, 3>(b, b) = 0.5 * (B + B.transpose());
    }
  }
}

}  // namespace tdvio
