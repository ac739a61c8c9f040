// Synthetic orientation curves for the TD-ICP tests: a smooth rotation R_W_D(t), the target
// curve R_D0_D sampled at the target rate, the source curve R_W_S = R_W_D R_D_S at the source
// rate, stamped t_capture + tau (Kelly's tau: source stamp - target stamp of one instant),
// with optional isotropic noise.
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/calib/orientation_curve.h"
#include "math/mrp.h"
#include "math/so3.h"
#include "sim/random.h"

namespace tdvio {
namespace testing {

inline Eigen::Matrix3d SyntheticR_W_D(double t) {
  const Eigen::Vector3d a(0.6 * std::sin(1.3 * t) + 0.2 * std::sin(3.1 * t),
                          0.5 * std::sin(0.9 * t + 1.0), 0.7 * std::sin(1.1 * t + 0.5));
  return so3::Exp(a);
}

inline int64_t ToNs(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e9)); }

/// Target samples over [0, duration_s] at rate_hz (exact, covariance sigma_rad^2 I).
inline OrientationCurve SyntheticTarget(double duration_s, double rate_hz, double sigma_rad) {
  OrientationCurve c;
  const Eigen::Matrix3d R_W_D0 = SyntheticR_W_D(0.0);
  for (int k = 0; k <= static_cast<int>(duration_s * rate_hz); ++k) {
    const double t = k / rate_hz;
    OrientationSample s;
    s.t_ns = ToNs(t);
    s.rho = mrp::FromRotationMatrix(R_W_D0.transpose() * SyntheticR_W_D(t));
    s.cov_rad2 = sigma_rad * sigma_rad * Eigen::Matrix3d::Identity();
    c.push_back(s);
  }
  return c;
}

/// Source points captured over [t0_s, t1_s] at rate_hz, stamped capture + tau_s, noise
/// sigma_rad per axis (right perturbation) when rng is given.
inline OrientationCurve SyntheticSource(double t0_s, double t1_s, double rate_hz, double tau_s,
                                        const Eigen::Matrix3d& R_D_S, double sigma_rad,
                                        sim::SimRng* rng) {
  OrientationCurve c;
  for (int k = 0;; ++k) {
    const double t = t0_s + k / rate_hz;
    if (t > t1_s) break;
    Eigen::Matrix3d R = SyntheticR_W_D(t) * R_D_S;
    if (rng != nullptr) {
      Eigen::Vector3d n;
      for (int i = 0; i < 3; ++i) n(i) = sigma_rad * rng->Normal();
      R = R * so3::Exp(n);
    }
    OrientationSample s;
    s.t_ns = ToNs(t + tau_s);
    s.rho = mrp::FromRotationMatrix(R);
    s.cov_rad2 = std::max(sigma_rad * sigma_rad, 1e-12) * Eigen::Matrix3d::Identity();
    c.push_back(s);
  }
  return c;
}

}  // namespace testing
}  // namespace tdvio
