// The filter's initial state and covariance from an initial guess (docs/math/error_state.md,
// "Initial covariance of the static (PnP) initialisation"): the IMU prior of the initialiser (init.* sigmas), the priors of
// the extrinsics and td (prior.*), the board tilt (board mode) and, for a guess made from a
// camera pose (map mode's PnP), the errors that pose inherits from the extrinsics, td and
// board tilt, with their correlations: P0 = A diag(priors) A^T.
#pragma once

#include <memory>

#include <Eigen/Core>

#include "tdvio/core/calibration.h"
#include "tdvio/filter/estimator_options.h"
#include "filter/static_init.h"
#include "state/state.h"

namespace tdvio {

/// The state of guess g at its time g.t_ns, with the calibration's extrinsics and td_s, and
/// its covariance (only the variables options estimate). w_I_rad_s: the measured rate at the
/// frame whose PnP pose made the guess (its td column), unused otherwise.
/// full_check_interval: of the state's covariance checks (CovarianceCheckOptions).
std::unique_ptr<State> MakeInitialState(const InitGuess& g, const CameraImuCalibration& calib,
                                        double td_s, const EstimatorOptions& options,
                                        const Eigen::Vector3d& w_I_rad_s,
                                        int full_check_interval);

}  // namespace tdvio
