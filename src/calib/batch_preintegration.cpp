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

ImuSample ImuReadingAt(const std::vector<ImuSample>& imu, int64_t t_ns,
                       const ImuInterpolation& interp) {
  if (!interp.cubic) return InterpolateImu(imu, t_ns);
  auto it = std::upper_bound(imu.begin(), imu.end(), t_ns,
                             [](int64_t t, const ImuSample& x) { return t < x.t_ns; });
  const size_t b = static_cast<size_t>(it - imu.begin());
  if (b == 0 || b >= imu.size()) return InterpolateImu(imu, t_ns);  // at or past the ends
  const size_t a = b - 1;
  // The point value of sample i: the sample itself, or its box average undone.
  auto point = [&](size_t i, Eigen::Vector3d* w, Eigen::Vector3d* f) {
    *w = imu[i].w_I_rad_s;
    *f = imu[i].a_I_mps2;
    if (!interp.box_averaged) return;
    const size_t l = i == 0 ? i : i - 1, r = i + 1 < imu.size() ? i + 1 : i;
    *w -= (imu[l].w_I_rad_s - 2.0 * imu[i].w_I_rad_s + imu[r].w_I_rad_s) / 24.0;
    *f -= (imu[l].a_I_mps2 - 2.0 * imu[i].a_I_mps2 + imu[r].a_I_mps2) / 24.0;
  };
  const size_t idx[4] = {a == 0 ? a : a - 1, a, b, b + 1 < imu.size() ? b + 1 : b};
  const double u = DtSeconds(t_ns, imu[a].t_ns) / DtSeconds(imu[b].t_ns, imu[a].t_ns);
  const double u2 = u * u, u3 = u2 * u;
  // Catmull-Rom weights of the four samples (uniform spacing).
  const double c[4] = {-0.5 * u3 + u2 - 0.5 * u, 1.5 * u3 - 2.5 * u2 + 1.0,
                       -1.5 * u3 + 2.0 * u2 + 0.5 * u, 0.5 * u3 - 0.5 * u2};
  ImuSample x;
  x.t_ns = t_ns;
  for (int k = 0; k < 4; ++k) {
    Eigen::Vector3d w, f;
    point(idx[k], &w, &f);
    x.w_I_rad_s += c[k] * w;
    x.a_I_mps2 += c[k] * f;
  }
  return x;
}

Preintegrated Preintegrate(const std::vector<ImuSample>& imu, int64_t t_i_ns, int64_t t_j_ns,
                           const Eigen::Vector3d& bg_lin, const Eigen::Vector3d& ba_lin,
                           const ImuNoise& noise, const ImuIntrinsicsVector& intrinsics,
                           const ImuInterpolation& interp) {
  if (!(t_j_ns > t_i_ns)) {
    throw InputError("preintegration: end time " + std::to_string(t_j_ns) +
                     " ns is not after start " + std::to_string(t_i_ns) + " ns");
  }
  // The times of the interval: its ends, the samples between, each sample interval split
  // into interp.substeps; the readings there reconstructed by `interp`.
  InterpolateImu(imu, t_i_ns);  // throws InputError when the samples do not cover the ends
  InterpolateImu(imu, t_j_ns);
  std::vector<int64_t> grid = {t_i_ns};
  auto it = std::upper_bound(imu.begin(), imu.end(), t_i_ns,
                             [](int64_t t, const ImuSample& x) { return t < x.t_ns; });
  for (; it != imu.end() && it->t_ns < t_j_ns; ++it) grid.push_back(it->t_ns);
  grid.push_back(t_j_ns);
  const int n_sub = std::max(1, interp.substeps);
  std::vector<ImuSample> s;
  s.reserve(grid.size() * static_cast<size_t>(n_sub));
  for (size_t g = 0; g + 1 < grid.size(); ++g) {
    for (int q = 0; q < n_sub; ++q) {
      const int64_t t = grid[g] + (grid[g + 1] - grid[g]) * q / n_sub;
      if (s.empty() || t > s.back().t_ns) s.push_back(ImuReadingAt(imu, t, interp));
    }
  }
  s.push_back(ImuReadingAt(imu, t_j_ns, interp));

  Preintegrated pre;
  pre.bg_lin = bg_lin;
  pre.ba_lin = ba_lin;
  pre.intrinsics_lin = intrinsics;
  // The corrections of the readings (batch_preintegration.h).
  Eigen::Matrix3d S_g, S_a = Eigen::Matrix3d::Zero();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) S_g(r, c) = intrinsics[3 * r + c];
  }
  S_a(0, 0) = intrinsics[9];
  S_a(0, 1) = intrinsics[10];
  S_a(0, 2) = intrinsics[11];
  S_a(1, 1) = intrinsics[12];
  S_a(1, 2) = intrinsics[13];
  S_a(2, 2) = intrinsics[14];
  const Eigen::Vector3d r_y = intrinsics.segment<3>(kSizeEffectOffset);
  const Eigen::Vector3d r_z = intrinsics.segment<3>(kSizeEffectOffset + 3);
  const double sg2 = noise.gyro_noise_density * noise.gyro_noise_density;
  const double sa2 = noise.accel_noise_density * noise.accel_noise_density;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  for (size_t k = 0; k + 1 < s.size(); ++k) {
    const double dt = DtSeconds(s[k + 1].t_ns, s[k].t_ns);
    if (dt <= 0) continue;
    // Midpoint rule: the corrected mean rate and specific force of the interval.
    const Eigen::Vector3d w_m = 0.5 * (s[k].w_I_rad_s + s[k + 1].w_I_rad_s);
    const Eigen::Vector3d a_m = 0.5 * (s[k].a_I_mps2 + s[k + 1].a_I_mps2);
    const Eigen::Vector3d w = w_m + S_g * w_m - bg_lin;
    const Eigen::Vector3d w_dot = (I + S_g) * (s[k + 1].w_I_rad_s - s[k].w_I_rad_s) / dt;
    // Size effect: an accelerometer at r from the origin also senses w_dot x r + w x (w x r).
    const Eigen::Matrix3d K = so3::Skew(w_dot) + so3::Skew(w) * so3::Skew(w);
    Eigen::Vector3d size = Eigen::Vector3d::Zero();
    size.y() = K.row(1).dot(r_y);
    size.z() = K.row(2).dot(r_z);
    const Eigen::Vector3d a = a_m + S_a * a_m - ba_lin - size;
    // d w / d x and d a / d x at the linearisation point, x = [bg, ba, intrinsics].
    const Eigen::Vector3d dw_m_dt = (s[k + 1].w_I_rad_s - s[k].w_I_rad_s) / dt;
    Eigen::Matrix<double, 3, kPreintCols> Gw = Eigen::Matrix<double, 3, kPreintCols>::Zero();
    Eigen::Matrix<double, 3, kPreintCols> Gw_dot = Eigen::Matrix<double, 3, kPreintCols>::Zero();
    Eigen::Matrix<double, 3, kPreintCols> Ga = Eigen::Matrix<double, 3, kPreintCols>::Zero();
    Gw.leftCols<3>() = -I;
    Ga.middleCols<3>(3) = -I;
    for (int r = 0; r < 3; ++r) {
      Gw.block<1, 3>(r, 6 + 3 * r) = w_m.transpose();
      Gw_dot.block<1, 3>(r, 6 + 3 * r) = dw_m_dt.transpose();
    }
    Ga.block<1, 3>(0, 6 + 9) = a_m.transpose();
    Ga.block<1, 2>(1, 6 + 12) = a_m.tail<2>().transpose();
    Ga(2, 6 + 14) = a_m.z();
    Ga.block<1, 3>(1, 6 + kSizeEffectOffset) = -K.row(1);
    Ga.block<1, 3>(2, 6 + kSizeEffectOffset + 3) = -K.row(2);
    // The size effect moves with w and dw/dt: d (w x (w x r)) / d w = (w.r) I + w r^T - 2 r w^T,
    // d (dw/dt x r) / d (dw/dt) = -[r]x.
    for (int i = 1; i < 3; ++i) {
      const Eigen::Vector3d& r = i == 1 ? r_y : r_z;
      const Eigen::Matrix3d d_s_d_w =
          w.dot(r) * I + w * r.transpose() - 2.0 * r * w.transpose();
      Ga.row(i) -= d_s_d_w.row(i) * Gw - so3::Skew(r).row(i) * Gw_dot;
    }

    const Eigen::Vector3d phi = w * dt;
    const Eigen::Matrix3d dRk = so3::Exp(phi);
    const Eigen::Matrix3d Jr = so3::RightJacobian(phi);
    // The specific force of the interval is rotated by the interval's midpoint rotation
    // R_m = dR Exp(phi / 2): with dR (the start's) the velocity lags the rotation by half
    // an IMU period, a first-order error that biases td (docs/math/batch_calibration.md).
    const Eigen::Matrix3d Exp_half_T = so3::Exp(0.5 * phi).transpose();
    const Eigen::Matrix3d Rm = pre.dR * Exp_half_T.transpose();
    const Eigen::Matrix3d Rma_x = Rm * so3::Skew(a);
    // d Log(R_m) / d x (right tangent), through dR and through phi / 2.
    const PreintJacobian D =
        Exp_half_T * pre.dR_dx + 0.5 * so3::RightJacobian(0.5 * phi) * dt * Gw;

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

    // Jacobians in x (Forster et al. 2017, appendix B, generalised to d w / d x and
    // d a / d x, with R_m), p before v before R.
    const PreintJacobian M = Rm * Ga - Rma_x * D;
    pre.dp_dx += pre.dv_dx * dt + 0.5 * M * dt * dt;
    pre.dv_dx += M * dt;
    pre.dR_dx = dRk.transpose() * pre.dR_dx + Jr * dt * Gw;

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
