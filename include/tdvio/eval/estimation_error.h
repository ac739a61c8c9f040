// The error of an estimate against the truth, in the filter's error convention (truth [-]
// estimate; tdvio/filter/estimator.h), with the estimate's covariance blocks: what NEES is
// computed from.
#pragma once

#include <Eigen/Core>

#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"
#include "tdvio/filter/estimator.h"

namespace tdvio {

/// Order of imu: [dtheta_G, dp_G_I, dv_G_I, dbg, dba]; extrinsics: [dphi_C, dp_C_I].
struct EstimationError {
  Eigen::Matrix<double, 15, 1> imu = Eigen::Matrix<double, 15, 1>::Zero();
  Eigen::Matrix<double, 15, 15> P_imu = Eigen::Matrix<double, 15, 15>::Zero();
  bool has_velocity = false;  ///< truth had a velocity (else imu.segment<3>(6) is 0)
  bool has_biases = false;    ///< truth had biases (else imu.tail<6>() is 0)
  Eigen::Matrix<double, 6, 1> extrinsics = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> P_extrinsics = Eigen::Matrix<double, 6, 6>::Zero();
  bool extrinsics_estimated = false;
  double td_s = 0.0;
  double P_td = 0.0;  ///< [s^2]
  bool td_estimated = false;
};

/// Error of `estimate` against the truth at its time (interpolate the truth at
/// estimate.t_ns) and the true calibration. Components the truth lacks (velocity, biases)
/// have zero error.
EstimationError ErrorAgainst(const EstimateSnapshot& estimate, const GroundTruthSample& truth,
                             const CameraImuCalibration& true_calibration);

}  // namespace tdvio
