// IMU preintegration between two node times of the batch calibration (Forster, Carlone,
// Dellaert, Scaramuzza, "On-manifold preintegration for real-time visual-inertial odometry",
// IEEE T-RO 2017): the relative rotation, velocity and position increments in the frame of
// the first node, their first-order Jacobians with respect to the bias linearisation point,
// and the covariance of the increments from the white noise densities.
// Derivation and the notation: docs/math/batch_calibration.md, "IMU preintegration".
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"

namespace tdvio {
namespace calib {

/// The preintegrated increments over [t_i, t_j] (seconds relative to nothing: only dt_s
/// is kept), computed with the bias linearisation point (bg_lin, ba_lin):
///   R_j = R_i dR Exp(dR_dbg dbg),  v_j = v_i + g dt + R_i (dv + dv_dbg dbg + dv_dba dba),
///   p_j = p_i + v_i dt + g dt^2 / 2 + R_i (dp + dp_dbg dbg + dp_dba dba),
/// with dbg = bg_i - bg_lin, dba = ba_i - ba_lin.
struct Preintegrated {
  double dt_s = 0;
  Eigen::Matrix3d dR = Eigen::Matrix3d::Identity();
  Eigen::Vector3d dv = Eigen::Vector3d::Zero();
  Eigen::Vector3d dp = Eigen::Vector3d::Zero();
  Eigen::Matrix3d dR_dbg = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dv_dbg = Eigen::Matrix3d::Zero(), dv_dba = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dp_dbg = Eigen::Matrix3d::Zero(), dp_dba = Eigen::Matrix3d::Zero();
  /// Covariance of the increments' errors, order [dphi (right, in dR's tangent), dv, dp].
  Eigen::Matrix<double, 9, 9> covariance = Eigen::Matrix<double, 9, 9>::Zero();
  Eigen::Vector3d bg_lin = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba_lin = Eigen::Vector3d::Zero();
  int samples = 0;  ///< IMU intervals integrated
};

/// The IMU sample linearly interpolated at t_ns (t_ns within the samples' span).
ImuSample InterpolateImu(const std::vector<ImuSample>& imu, int64_t t_ns);

/// Preintegrates `imu` (sorted by t_ns) from t_i_ns to t_j_ns (t_i < t_j, both inside the
/// samples' span; the ends are interpolated), midpoint rule per interval. `noise` gives the
/// covariance (white noise densities; the random walks are the bias factor's).
/// Throws InputError when the span is not covered by the samples.
Preintegrated Preintegrate(const std::vector<ImuSample>& imu, int64_t t_i_ns, int64_t t_j_ns,
                           const Eigen::Vector3d& bg_lin, const Eigen::Vector3d& ba_lin,
                           const ImuNoise& noise);

}  // namespace calib
}  // namespace tdvio
