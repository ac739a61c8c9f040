// A start for the gyro bias of TD-ICP's IMU target curve when the recording has no rest
// period: the gyro's mean rate between two source samples against the source's own rate
// over the same interval (Kelly & Sukhatme 2010 sec. 4.2.1 integrate the gyro from a known
// bias; the fit's correction of eq. 19 is first order and cannot reach a bias whose drift
// over the window is radians, e.g. EuRoC's ADIS16448: 0.08 rad/s, 5.8 rad over 72 s).
// Derivation: docs/math/tdicp.md ("Gyro bias").
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/calib/orientation_curve.h"
#include "tdvio/core/types.h"

namespace tdvio {

struct RateBias {
  bool ok = false;
  Eigen::Vector3d bg_rad_s = Eigen::Vector3d::Zero();
  int intervals = 0;  ///< source intervals used
};

/// For each pair of consecutive source samples at most max_gap_s apart and inside the IMU's
/// span (on the target clock, t_s - tau_s), the source body rate Log(R_W_S(k)^T R_W_S(k+1)) / dt
/// rotated into the target frame by R_S_D^T, subtracted from the gyro's mean rate over the
/// same interval (trapezoid, rates linear between samples); the bias is the per-axis median
/// (robust to board-pose outliers). ok = false with fewer than min_intervals usable intervals.
RateBias GyroBiasFromRates(const OrientationCurve& source, const std::vector<ImuSample>& imu,
                           const Eigen::Quaterniond& q_S_D, double tau_s, double max_gap_s = 0.2,
                           int min_intervals = 10);

}  // namespace tdvio
