#include "calib/gyro_bias_from_rates.h"

#include <algorithm>
#include <cmath>

#include "math/mrp.h"
#include "math/so3.h"

namespace tdvio {
namespace {

// The rate at t [s] (linear between samples; t inside the samples' span).
Eigen::Vector3d RateAt(const std::vector<ImuSample>& imu, size_t k, double t) {
  const double ta = 1e-9 * static_cast<double>(imu[k].t_ns);
  const double tb = 1e-9 * static_cast<double>(imu[k + 1].t_ns);
  const double f = (t - ta) / (tb - ta);
  return (1.0 - f) * imu[k].w_I_rad_s + f * imu[k + 1].w_I_rad_s;
}

// The integral of the rate over [t0, t1] (both inside the samples' span), trapezoid on the
// piecewise-linear rate; *k is the sample at or before t0 and moves forward.
Eigen::Vector3d IntegralOfRate(const std::vector<ImuSample>& imu, size_t* k, double t0, double t1) {
  auto t_of = [&](size_t i) { return 1e-9 * static_cast<double>(imu[i].t_ns); };
  while (*k + 2 < imu.size() && t_of(*k + 1) <= t0) ++*k;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double a = t0;
  Eigen::Vector3d w_a = RateAt(imu, *k, a);
  for (size_t i = *k; i + 1 < imu.size(); ++i) {
    const double b = std::min(t1, t_of(i + 1));
    const Eigen::Vector3d w_b = RateAt(imu, i, b);
    sum += 0.5 * (b - a) * (w_a + w_b);
    if (b >= t1) break;
    a = b;
    w_a = w_b;
  }
  return sum;
}

double Median(std::vector<double> v) {
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}

}  // namespace

RateBias GyroBiasFromRates(const OrientationCurve& source, const std::vector<ImuSample>& imu,
                           const Eigen::Quaterniond& q_S_D, double tau_s, double max_gap_s,
                           int min_intervals) {
  RateBias out;
  if (source.size() < 2 || imu.size() < 2) return out;
  const Eigen::Matrix3d R_D_S = q_S_D.toRotationMatrix().transpose();
  const double imu_lo = 1e-9 * static_cast<double>(imu.front().t_ns);
  const double imu_hi = 1e-9 * static_cast<double>(imu.back().t_ns);
  std::vector<double> diff[3];
  size_t k = 0;
  for (size_t i = 0; i + 1 < source.size(); ++i) {
    const double dt = 1e-9 * static_cast<double>(source[i + 1].t_ns - source[i].t_ns);
    if (!(dt > 0) || dt > max_gap_s) continue;
    // The same instants on the target's clock (eq. 8: the target stamp is t_s - tau).
    const double t0 = 1e-9 * static_cast<double>(source[i].t_ns) - tau_s;
    const double t1 = t0 + dt;
    if (t0 < imu_lo || t1 > imu_hi) continue;
    const Eigen::Quaterniond q0 = mrp::ToQuaternion(source[i].rho);
    const Eigen::Quaterniond q1 = mrp::ToQuaternion(source[i + 1].rho);
    const Eigen::Vector3d w_S = so3::LogQuat(q0.conjugate() * q1) / dt;  // body rate, in S
    const Eigen::Vector3d w_gyro = IntegralOfRate(imu, &k, t0, t1) / dt;
    const Eigen::Vector3d d = w_gyro - R_D_S * w_S;
    for (int a = 0; a < 3; ++a) diff[a].push_back(d[a]);
  }
  out.intervals = static_cast<int>(diff[0].size());
  if (out.intervals < min_intervals) return out;
  for (int a = 0; a < 3; ++a) out.bg_rad_s[a] = Median(diff[a]);
  out.ok = true;
  return out;
}

}  // namespace tdvio
