// The IMU target curve of TD-ICP (Kelly & Sukhatme 2010, sec. 4.2.1): gyro rates integrated
// with the MRP kinematics of eq. 11 from the first sample (D0), the bias taken from an
// initial rest period when there is one (else started from the rates, gyro_bias_from_rates.h,
// and refined by the fit), the covariance propagated.
// Derivation: docs/math/tdicp.md ("IMU target curve").
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tdvio/calib/orientation_curve.h"
#include "tdvio/calib/tdicp_calibration.h"
#include "tdvio/core/types.h"

namespace tdvio {

struct ImuCurveOptions {
  double gyro_noise_density = 1.7e-4;  ///< [rad/s/sqrt(Hz)] (Kalibr imu.yaml)
  TdIcpImuCurveOptions rest;           ///< the rest-period test
  /// Integrate with this bias instead (no rest test): the re-integration after the fit
  /// found a bias correction (docs/math/tdicp.md, "Gyro bias").
  bool use_given_bias = false;
  Eigen::Vector3d given_bg_rad_s = Eigen::Vector3d::Zero();
  std::string validate() const;
};

struct ImuCurve {
  OrientationCurve curve;                 ///< rho of R_D0_D per sample
  Eigen::Vector3d bg_rad_s = Eigen::Vector3d::Zero();  ///< bias used in the integration
  bool bias_from_rest = false;
};

/// Integrates imu (strictly increasing stamps, at least 2 samples) by RK4 on eq. 11 with
/// the rate linear between samples, switching to the shadow set when |rho| > 1. The
/// covariance adds gyro_noise_density^2 dt per step, rotated into the current frame; a rest
/// bias adds its own uncertainty through d_delta_d_bg. Throws InputError on bad input.
ImuCurve IntegrateImuCurve(const std::vector<ImuSample>& imu, const ImuCurveOptions& options);

/// The rest-period bias test above on the first rest_window_s of imu; false when not at rest.
bool RestBias(const std::vector<ImuSample>& imu, const ImuCurveOptions& options,
              Eigen::Vector3d* bg_rad_s, double* rest_duration_s);

}  // namespace tdvio
