#include "calib/gyro_bias_from_rates.h"

#include <algorithm>
#include <cmath>

#include "tdvio/core/time.h"
#include "math/mrp.h"
#include "propagation/imu_buffer.h"
#include "math/so3.h"

namespace tdvio {
namespace {

// The integral of the rate over [t0_ns, t1_ns] (both inside the samples' span) [rad],
// trapezoid on the rate linear between samples; *k is the sample at or before t0_ns and
// moves forward.
Eigen::Vector3d IntegralOfRate(const std::vector<ImuSample>& imu, size_t* k, int64_t t0_ns,
                               int64_t t1_ns) {
  while (*k + 2 < imu.size() && imu[*k + 1].t_ns <= t0_ns) ++*k;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  ImuSample a = InterpolateImu(imu[*k], imu[*k + 1], t0_ns);
  for (size_t i = *k; i + 1 < imu.size(); ++i) {
    const ImuSample b = InterpolateImu(imu[i], imu[i + 1], std::min(t1_ns, imu[i + 1].t_ns));
    sum += 0.5 * DtSeconds(b.t_ns, a.t_ns) * (a.w_I_rad_s + b.w_I_rad_s);
    if (b.t_ns >= t1_ns) break;
    a = b;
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
  const int64_t tau_ns = SecondsToNs(tau_s);
  std::vector<double> diff[3];
  size_t k = 0;
  for (size_t i = 0; i + 1 < source.size(); ++i) {
    const double dt = DtSeconds(source[i + 1].t_ns, source[i].t_ns);
    if (!(dt > 0) || dt > max_gap_s) continue;
    // The same instants on the target's clock (eq. 8: the target stamp is t_s - tau).
    const int64_t t0_ns = source[i].t_ns - tau_ns;
    const int64_t t1_ns = source[i + 1].t_ns - tau_ns;
    if (t0_ns < imu.front().t_ns || t1_ns > imu.back().t_ns) continue;
    const Eigen::Quaterniond q0 = mrp::ToQuaternion(source[i].rho);
    const Eigen::Quaterniond q1 = mrp::ToQuaternion(source[i + 1].rho);
    const Eigen::Vector3d w_S = so3::LogQuat(q0.conjugate() * q1) / dt;  // body rate, in S
    const Eigen::Vector3d w_gyro = IntegralOfRate(imu, &k, t0_ns, t1_ns) / dt;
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
