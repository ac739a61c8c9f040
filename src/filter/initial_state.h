// The filter's initial state and covariance from an initial guess (docs/math/error_state.md,
// "Initial covariance of the static (PnP) initialisation"): the IMU prior of the initialiser (init.* sigmas), the priors of
// the extrinsics and td (prior.*), the board tilt (board mode) and, for a guess made from a
// camera pose (map mode's PnP), the errors that pose inherits from the extrinsics, td and
// board tilt, with their correlations: P0 = A diag(priors) A^T.
#pragma once

#include <memory>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/core/calibration.h"
#include "tdvio/filter/estimator_options.h"
#include "filter/static_init.h"
#include "state/state.h"

namespace tdvio {

/// The calibration a state starts from: its values and, on a re-initialisation after a
/// loss, the covariance learned so far over the estimated calibration variables in the order
/// [extrinsics (6), td (1), board tilt (2)] (those estimated; cross terms included). Without
/// it, the priors of options.prior and options.init.sigma_board_gravity_rad.
struct CalibrationPrior {
  Eigen::Quaterniond q_C_I = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_C_I = Eigen::Vector3d::Zero();
  double td_s = 0.0;
  bool has_covariance = false;
  Eigen::MatrixXd covariance;
};

/// The calibration a state has learned: its values and the marginal covariance of its
/// estimated calibration variables (for a re-initialisation that keeps them).
CalibrationPrior CalibrationPriorOf(const State& state);

/// The state of guess g at its time g.t_ns, with the calibration prior's values, and its
/// covariance (only the variables options estimate). w_I_rad_s: the measured rate at the
/// frame whose PnP pose made the guess (its td column), unused otherwise.
/// full_check_interval: of the state's covariance checks (CovarianceCheckOptions).
std::unique_ptr<State> MakeInitialState(const InitGuess& g, const CalibrationPrior& calib,
                                        const EstimatorOptions& options,
                                        const Eigen::Vector3d& w_I_rad_s,
                                        int full_check_interval);

}  // namespace tdvio
