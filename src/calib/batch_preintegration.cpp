#include "calib/batch_preintegration.h"

#include <algorithm>
#include <string>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "math/so3.h"

namespace tdvio {
namespace calib {

ImuSample InterpolateImu(const std::vector<ImuSample>& imu, int64_t t_ns) {
  auto it = std::lower_bound(imu.begin(), imu.end(), t_ns,
                             [](const ImuSample& s, int64_t t) { return s.t_ns < t; });
  if (it == imu.end() || (it == imu.begin() && it->t_ns != t_ns)) {
    throw InputError("IMU samples do not cover time " + std::to_string(t_ns) + " ns");
  }
  if (it->t_ns == t_ns) return *it;
  const ImuSample& b = *it;
  const ImuSample& a = *(it - 1);
  const double s = DtSeconds(t_ns, a.t_ns) / DtSeconds(b.t_ns, a.t_ns);
  ImuSample out;
  out.t_ns = t_ns;
  out.w_I_rad_s = (1.0 - s) * a.w_I_rad_s + s * b.w_I_rad_s;
  out.a_I_mps2 = (1.0 - s) * a.a_I_mps2 + s * b.a_I_mps2;
  return out;
}

Preintegrated Preintegrate(const std::vector<ImuSample>& imu, int64_t t_i_ns, int64_t t_j_ns,
                           const Eigen::Vector3d& bg_lin, const Eigen::Vector3d& ba_lin,
                           const ImuNoise& noise) {
  if (!(t_j_ns > t_i_ns)) {
    throw InputError("preintegration: end time " + std::to_string(t_j_ns) +
                     " ns is not after start " + std::to_string(t_i_ns) + " ns");
  }
  // The samples of the interval, its ends interpolated.
  std::vector<ImuSample> s;
  s.push_back(InterpolateImu(imu, t_i_ns));
  auto it = std::upper_bound(imu.begin(), imu.end(), t_i_ns,
                             [](int64_t t, const ImuSample& x) { return t < x.t_ns; });
  for (; it != imu.end() && it->t_ns < t_j_ns; ++it) s.push_back(*it);
  s.push_back(InterpolateImu(imu, t_j_ns));

  Preintegrated pre;
  pre.bg_lin = bg_lin;
  pre.ba_lin = ba_lin;
  const double sg2 = noise.gyro_noise_density * noise.gyro_noise_density;
  const double sa2 = noise.accel_noise_density * noise.accel_noise_density;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  for (size_t k = 0; k + 1 < s.size(); ++k) {
    const double dt = DtSeconds(s[k + 1].t_ns, s[k].t_ns);
    if (dt <= 0) continue;
    // Midpoint rule: the bias-corrected mean rate and specific force of the interval.
    const Eigen::Vector3d w = 0.5 * (s[k].w_I_rad_s + s[k + 1].w_I_rad_s) - bg_lin;
    const Eigen::Vector3d a = 0.5 * (s[k].a_I_mps2 + s[k + 1].a_I_mps2) - ba_lin;
    const Eigen::Vector3d phi = w * dt;
    const Eigen::Matrix3d dRk = so3::Exp(phi);
    const Eigen::Matrix3d Jr = so3::RightJacobian(phi);
    // The specific force of the interval is rotated by the interval's midpoint rotation
    // R_m = dR Exp(phi / 2): with dR (the start's) the velocity lags the rotation by half
    // an IMU period, a first-order error that biases td (docs/math/batch_calibration.md).
    const Eigen::Matrix3d Exp_half_T = so3::Exp(0.5 * phi).transpose();
    const Eigen::Matrix3d Rm = pre.dR * Exp_half_T.transpose();
    const Eigen::Matrix3d Rma_x = Rm * so3::Skew(a);
    // d Log(R_m) / d bg (right tangent), from dR's and from phi / 2.
    const Eigen::Matrix3d D = Exp_half_T * pre.dR_dbg - 0.5 * so3::RightJacobian(0.5 * phi) * dt;

    // Noise propagation (Forster et al. 2017, eq. 62-63, with R_m), order [dphi, dv, dp].
    Eigen::Matrix<double, 9, 9> A = Eigen::Matrix<double, 9, 9>::Identity();
    A.block<3, 3>(0, 0) = dRk.transpose();
    A.block<3, 3>(3, 0) = -Rma_x * Exp_half_T * dt;
    A.block<3, 3>(6, 0) = -0.5 * Rma_x * Exp_half_T * dt * dt;
    A.block<3, 3>(6, 3) = I * dt;
    Eigen::Matrix<double, 9, 3> Bg = Eigen::Matrix<double, 9, 3>::Zero();
    Eigen::Matrix<double, 9, 3> Ba = Eigen::Matrix<double, 9, 3>::Zero();
    Bg.block<3, 3>(0, 0) = Jr * dt;
    Ba.block<3, 3>(3, 0) = Rm * dt;
    Ba.block<3, 3>(6, 0) = 0.5 * Rm * dt * dt;
    // Discrete white noise of a sample: density^2 / dt.
    pre.covariance = A * pre.covariance * A.transpose() + (sg2 / dt) * Bg * Bg.transpose() +
                     (sa2 / dt) * Ba * Ba.transpose();

    // Bias Jacobians (Forster et al. 2017, appendix B, with R_m), p before v before R.
    pre.dp_dba += pre.dv_dba * dt - 0.5 * Rm * dt * dt;
    pre.dp_dbg += pre.dv_dbg * dt - 0.5 * Rma_x * D * dt * dt;
    pre.dv_dba -= Rm * dt;
    pre.dv_dbg -= Rma_x * D * dt;
    pre.dR_dbg = dRk.transpose() * pre.dR_dbg - Jr * dt;

    // Increments (eq. 33 with R_m), p before v before R.
    pre.dp += pre.dv * dt + 0.5 * Rm * a * dt * dt;
    pre.dv += Rm * a * dt;
    pre.dR = so3::Orthonormalize(pre.dR * dRk);
    pre.dt_s += dt;
    ++pre.samples;
  }
  return pre;
}

}  // namespace calib
}  // namespace tdvio
