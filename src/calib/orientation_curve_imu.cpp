#include "calib/orientation_curve_imu.h"

#include <cmath>

#include "tdvio/core/error.h"
#include "core/option_check.h"
#include "math/mrp.h"
#include "math/so3.h"

namespace tdvio {

std::string ImuCurveOptions::validate() const {
  if (!(gyro_noise_density > 0) || !std::isfinite(gyro_noise_density)) {
    return "gyro_noise_density must be finite and > 0";
  }
  return CheckOptions(rest, "imu");
}

bool RestBias(const std::vector<ImuSample>& imu, const ImuCurveOptions& options,
              Eigen::Vector3d* bg_rad_s, double* rest_duration_s) {
  if (imu.size() < 2) return false;
  const int64_t end_ns = imu.front().t_ns + static_cast<int64_t>(options.rest.rest_window_s * 1e9);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
  int n = 0;
  for (const ImuSample& s : imu) {
    if (s.t_ns > end_ns) break;
    sum += s.w_I_rad_s;
    sum2 += s.w_I_rad_s.cwiseAbs2();
    ++n;
  }
  if (n < 10 || imu[n - 1].t_ns - imu.front().t_ns < 0.9 * options.rest.rest_window_s * 1e9) {
    return false;
  }
  const Eigen::Vector3d mean = sum / n;
  const Eigen::Vector3d var = (sum2 / n - mean.cwiseAbs2()).cwiseMax(0.0);
  if (mean.norm() > options.rest.rest_max_rate_rad_s) return false;
  if (var.cwiseSqrt().maxCoeff() > options.rest.rest_max_std_rad_s) return false;
  *bg_rad_s = mean;
  *rest_duration_s = 1e-9 * static_cast<double>(imu[n - 1].t_ns - imu.front().t_ns);
  return true;
}

ImuCurve IntegrateImuCurve(const std::vector<ImuSample>& imu, const ImuCurveOptions& options) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("IMU curve options: " + why);
  if (imu.size() < 2) throw InputError("IMU curve: need at least 2 IMU samples");
  ImuCurve out;
  double rest_s = 0;
  if (options.use_given_bias) {
    out.bg_rad_s = options.given_bg_rad_s;
  } else {
    out.bias_from_rest = RestBias(imu, options, &out.bg_rad_s, &rest_s);
  }
  // Variance of the rest bias: the mean of rest_s of white rate noise.
  const double bias_var = out.bias_from_rest
                              ? options.gyro_noise_density * options.gyro_noise_density / rest_s
                              : 0.0;
  const double q = options.gyro_noise_density * options.gyro_noise_density;
  out.curve.reserve(imu.size());
  Eigen::Vector3d rho = Eigen::Vector3d::Zero();
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();      // noise part of the right perturbation
  Eigen::Matrix3d J_bg = Eigen::Matrix3d::Zero();   // d delta / d bg
  auto emit = [&](int64_t t_ns) {
    OrientationSample s;
    s.t_ns = t_ns;
    s.rho = rho;
    s.cov_rad2 = P + bias_var * J_bg * J_bg.transpose() + 1e-12 * Eigen::Matrix3d::Identity();
    s.d_delta_d_bg = J_bg;
    out.curve.push_back(s);
  };
  emit(imu.front().t_ns);
  for (size_t k = 0; k + 1 < imu.size(); ++k) {
    const ImuSample& a = imu[k];
    const ImuSample& b = imu[k + 1];
    if (b.t_ns <= a.t_ns) {
      throw InputError("IMU curve: stamps not strictly increasing at sample " +
                       std::to_string(k + 1) + " (t_ns " + std::to_string(b.t_ns) + ")");
    }
    if (!b.w_I_rad_s.allFinite()) {
      throw InputError("IMU curve: non-finite rate at sample " + std::to_string(k + 1));
    }
    const double dt = 1e-9 * static_cast<double>(b.t_ns - a.t_ns);
    const Eigen::Vector3d w0 = a.w_I_rad_s - out.bg_rad_s;
    const Eigen::Vector3d w1 = b.w_I_rad_s - out.bg_rad_s;
    const Eigen::Vector3d wm = 0.5 * (w0 + w1);
    // RK4 on eq. 11 with w linear over the step.
    const Eigen::Vector3d k1 = mrp::Rate(rho, w0);
    const Eigen::Vector3d k2 = mrp::Rate(rho + 0.5 * dt * k1, wm);
    const Eigen::Vector3d k3 = mrp::Rate(rho + 0.5 * dt * k2, wm);
    const Eigen::Vector3d k4 = mrp::Rate(rho + dt * k3, w1);
    const Eigen::Vector3d rho_next = mrp::Canonical(rho + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4));
    // Right perturbation: R_{k+1} = R_k dR, delta_{k+1} = dR^T delta_k - Jr(w dt) dt (n + dbg).
    const Eigen::Matrix3d dR =
        mrp::ToRotationMatrix(rho).transpose() * mrp::ToRotationMatrix(rho_next);
    const Eigen::Matrix3d Jr = so3::RightJacobian(so3::Log(dR));
    P = dR.transpose() * P * dR + q * dt * Jr * Jr.transpose();
    J_bg = dR.transpose() * J_bg - Jr * dt;
    rho = rho_next;
    emit(b.t_ns);
  }
  return out;
}

}  // namespace tdvio
